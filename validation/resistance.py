"""Theory of the rolling and twisting resistance of a sphere resting on a flat wall.

A sphere of mass m and radius r presses on a wall with the Hertz load F (gravity plus adhesion).
With the rolling moment capped at M_r = eta r F (the wall's R* is r), rolling without slip
decelerates uniformly: (I + m r^2) dw/dt = -M_r with I = 2/5 m r^2, so dv/dt = -5 M_r / (7 m r).
With the twisting moment capped at M_t = eta_t r F, a spin about the wall normal decays
uniformly: dw/dt = -M_t / I.
"""

def rolling_deceleration(mass_kg, radius_m, rolling_resistance, load_n):
    """Deceleration (m/s^2) of a sphere rolling without slip on a wall, rolling cap eta r F."""
    return 5.0 * rolling_resistance * radius_m * load_n / (7.0 * mass_kg * radius_m)


def twisting_deceleration(mass_kg, radius_m, twisting_resistance, load_n):
    """Angular deceleration (rad/s^2) of a sphere spinning about the wall normal, twisting cap
    eta_t r F."""
    return twisting_resistance * radius_m * load_n / (0.4 * mass_kg * radius_m ** 2)
