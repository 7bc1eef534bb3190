"""Refuse deposit settings outside the measured stable, accurate region of the contact physics.

Standard library only (the YADE scripts import it). The limits come from the stability map of
benchmarks/stability.py (docs/performance.md, docs/results/performance/stability.json): two-body impacts
run through the deposits' physics with the time-step fraction, damping, speed, stiffness, size
ratio and friction pushed far from the defaults. Two things went wrong there, and only these:

1. The overlap. A soft contact hit fast overlaps by a large fraction of the radius, where Hertz
   theory (a small-strain result) no longer describes the contact; at 1/1000 stiffness and
   100 m/s the sphere sank 45 % of its radius into the wall.
2. The time step of a strongly damped contact. The dashpot shortens the critical step of the
   contact oscillator by sqrt(1 + z^2) - z (z = YADE's damping ratio beta / sqrt(1.5)), and the
   contact stiffness at the peak overlap sets the undamped step, which in P-wave steps scales as
   (overlap / R)^(-1/4). Near that step the restitution comes out several times too large, and
   beyond it the energy grows: 1.24 to 4.3 times the impact's energy at 100 m/s, beta >= 7.7,
   dt_fraction >= 0.9. The rule is dt_fraction <= SAFETY * ONSET * (sqrt(1+z^2) - z) /
   (overlap/R)^(1/4), with the overlap of the hardest impact (``worst_elastic_overlap_ratio``).

Undamped contacts never failed: dt_fraction up to 0.99 (the schema's cap, ``dt_fraction < 1``)
kept the energy of an elastic impact within 0.3 % at 2 and 100 m/s; size ratios up to 20
(200 um on 10 um) and friction 0-1 in 45-degree impacts failed nowhere either. Multi-contact
stiffening in a dense deposit was not measured (SAFETY covers two simultaneous contacts).
"""

import math

from core.contact import TANGENT_OVER_SECANT, hertz_impact, pair_modulus
from core.schema import ParamError

# Largest peak overlap, as a fraction of the radius, accepted. The map's impacts beyond it were
# still numerically stable, but at delta = 0.1 R the contact radius sqrt(R delta) is 0.32 R,
# where the half-space assumption of Hertz theory is gone, and overlapping spheres of a packing
# then change its porosity themselves (benchmarks/stability.py classes by the same limit).
OVERLAP_LIMIT = 0.1
# The measured onset of wrong restitution (|e - e_model| > 0.02) or instability, in units of
# dt_fraction (overlap/R)^(1/4) / (sqrt(1+z^2) - z): the smallest value over the failing cases
# of the map (docs/results/performance/stability.json "rule").
ONSET = 0.9736740067024215  # e = 0.2 at 100 m/s and dt_fraction 0.99: e 0.179 instead of 0.200
# (the largest good value below it is 0.935, beta 5.4 at 100 m/s and dt_fraction 0.2; good cases
# also lie above it, to 3.34: the two lowest failures (e = 0.2 and 0.1, 100 m/s, dt 0.99) are
# the step's first-order error; the others, from 3.22 up, the damped critical step)
# The rule keeps this fraction of the measured onset. Not measured: a particle held by two equal
# contacts at once has sqrt(2) times the contact frequency, so 1/sqrt(2) ~ 0.7 covers that case.
SAFETY = 0.7
# Damping rows of the map (docs/results/performance/stability.json "damping_rows"), least damped first:
# (restitution, model beta from validation.integrator, measured peak overlap / elastic Hertz
# overlap). Between rows the time-step rule takes the more damped row and the overlap rule the
# less damped one (the harder case of each); the map measured up to beta = 10, the schema's cap.
DAMPING_ROWS = (
    (1.0, 0.0, 1.0000026215141076),
    (0.9, 0.03830966297855853, 0.9586415080947044),
    (0.5, 0.2854068394644892, 0.7572773677992449),
    (0.2, 0.8175589185888785, 0.5240597121591017),
    (0.1, 1.3899262720179777, 0.396488019654403),
    (0.05, 2.174963154256594, 0.2998200714164541),
    (0.02, 3.692780180653735, 0.20700739032705037),
    (0.01, 5.374324316520465, 0.1562587041494702),
    (0.005, 7.7291079169609285, 0.1178079720288352),
    (0.003032416598105011, 10.0, 0.09599396729739627),
)


def elastic_overlap_ratio(speed_m_s, e_star_pa, density_kg_m3, mass_factor=1.0,
                          radius_factor=1.0):
    """Peak overlap / radius of an elastic Hertz impact of a sphere of radius r.

    delta = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) with m* = mass_factor * (4/3) pi r^3 rho and
    R* = radius_factor * r; r cancels from delta / r.

    Parameters
    ----------
    speed_m_s : float
        Normal impact speed (m/s).
    e_star_pa : float
        Effective modulus E* (Pa).
    density_kg_m3 : float
        Sphere density (kg/m^3).
    mass_factor, radius_factor : float
        m* / m and R* / r (1 and 1 for a sphere against a wall or a far larger sphere).
    """
    # the overlap in metres of a sphere of radius 1 m is the ratio
    mass_over_r3 = mass_factor * 4.0 / 3.0 * math.pi * density_kg_m3
    return hertz_impact((radius_factor, e_star_pa, mass_over_r3, speed_m_s))[0]


def critical_factor(beta):
    """sqrt(1 + z^2) - z with z = beta / sqrt(1.5): the damped contact's critical step over
    the undamped one (central differences), for the model's damping ratio beta."""
    z = beta / math.sqrt(TANGENT_OVER_SECANT)
    return math.sqrt(1.0 + z * z) - z


def damping_bracket(params):
    """The map's damping rows just less and just more damped than the settings (or equal).

    Returns (less_damped_row, more_damped_row), rows of DAMPING_ROWS. Raises ParamError for a
    restitution below the last row (more damping than the map measured).
    """
    if params.get("beta") is not None:
        key, value, more = 1, params["beta"], lambda row_value, v: row_value >= v
    else:
        key, value, more = 0, params["restitution"], lambda row_value, v: row_value <= v
    less_damped = [row for row in DAMPING_ROWS if not more(row[key], value) or row[key] == value]
    more_damped = [row for row in DAMPING_ROWS if more(row[key], value)]
    if not more_damped:
        raise ParamError("restitution=%g: the stability map measured restitution >= %.3g "
                         "(beta <= %g); allowed restitution in [%.3g, 1]"
                         % (value, DAMPING_ROWS[-1][0], DAMPING_ROWS[-1][1], DAMPING_ROWS[-1][0]))
    return less_damped[-1], more_damped[0]


def damping_beta(params):
    """beta for the time-step rule: ``beta`` if given, else the more damped row's beta."""
    if params.get("beta") is not None:
        return params["beta"]
    return damping_bracket(params)[1][1]


def worst_elastic_overlap_ratio(params):
    """Elastic peak overlap / radius of the hardest impact of a deposit: a particle hitting a far
    larger particle at the inlet speed (particle-particle E*, m* = m, R* = r; equal particles and
    the stiffer steel target overlap less)."""
    return elastic_overlap_ratio(params["inlet_speed"], pair_modulus(params), params["density"])


def worst_overlap_ratio(params):
    """Peak overlap / radius of that impact with the settings' damping: the elastic estimate
    times the map's measured damped-to-elastic ratio of the less damped bracketing row."""
    return damping_bracket(params)[0][2] * worst_elastic_overlap_ratio(params)


def max_dt_fraction(params):
    """Largest dt_fraction the rule accepts for these settings (see the module docstring); the
    contact stiffness is taken at the elastic overlap (the larger, so the stricter)."""
    eps = worst_elastic_overlap_ratio(params)
    return SAFETY * ONSET * critical_factor(damping_beta(params)) / eps ** 0.25


def check_stability(params):
    """Raise ParamError (one line) for settings outside the measured stable, accurate region.

    Parameters
    ----------
    params : dict
        A resolved deposit parameter set (``core.schema.resolve``).
    """
    eps = worst_overlap_ratio(params)
    if eps > OVERLAP_LIMIT:
        # the overlap scales as stiffness^(-2/5) and speed^(4/5)
        scale_min = params["stiffness_scale"] * (eps / OVERLAP_LIMIT) ** 2.5
        speed_max = params["inlet_speed"] * (OVERLAP_LIMIT / eps) ** 1.25
        raise ParamError("inlet_speed=%g m/s with stiffness_scale=%g overlaps %.0f%% of a "
                         "particle's radius on impact, above the %g%% where Hertz contacts hold: "
                         "allowed stiffness_scale >= %.3g or inlet_speed <= %.3g m/s"
                         % (params["inlet_speed"], params["stiffness_scale"], 100 * eps,
                            100 * OVERLAP_LIMIT, scale_min, speed_max))
    limit = max_dt_fraction(params)
    if params["dt_fraction"] > limit:
        raise ParamError("dt_fraction=%g is too large for this damping (beta %.3g) at "
                         "inlet_speed=%g m/s: allowed dt_fraction <= %.3g (stability map: "
                         "docs/performance.md)"
                         % (params["dt_fraction"], damping_beta(params), params["inlet_speed"],
                            limit))
