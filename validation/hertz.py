"""Hertz theory of the elastic normal impact of two spheres or a sphere and a half-space.

Pure functions of floats (SI units). A sphere against an infinite plane is the limit
``radius2 = inf``, ``mass2 = inf``; the plane's material still enters E*.

The impact obeys m* d''= -kn d^1.5 with kn = 4/3 E* sqrt(R*) (d the overlap), whose solution
gives (Johnson, Contact Mechanics, 1985, section 11.4)::

    d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)
    F_max = kn d_max^1.5
    t_c   = 2 (d_max / v) int_0^1 dx / sqrt(1 - x^(5/2)) = (4/5) B(2/5, 1/2) d_max / v
          = 2.9432 d_max / v
"""

import math

from scipy.special import beta as beta_function

# t_c v / d_max: twice the time to the maximum overlap, in units of d_max / v (see module doc).
CONTACT_TIME_FACTOR = 0.8 * beta_function(0.4, 0.5)


def effective_modulus(young1, poisson1, young2, poisson2):
    """E* = [(1 - nu1^2)/E1 + (1 - nu2^2)/E2]^-1 in Pa."""
    return 1.0 / ((1.0 - poisson1 ** 2) / young1 + (1.0 - poisson2 ** 2) / young2)


def effective_shear_modulus(young1, poisson1, young2, poisson2):
    """Mindlin's G* = [(2 - nu1)/G1 + (2 - nu2)/G2]^-1 in Pa, G = E / (2 (1 + nu))."""
    g1 = young1 / (2.0 * (1.0 + poisson1))
    g2 = young2 / (2.0 * (1.0 + poisson2))
    return 1.0 / ((2.0 - poisson1) / g1 + (2.0 - poisson2) / g2)


def effective(a, b):
    """Reduced value a b / (a + b) (radius or mass); ``b = inf`` gives ``a``."""
    return a if math.isinf(b) else a * b / (a + b)


def sphere_mass(radius_m, density):
    """Mass (kg) of a sphere of radius ``radius_m`` (m) and density (kg/m^3)."""
    return 4.0 / 3.0 * math.pi * radius_m ** 3 * density


def normal_stiffness(e_star, r_star):
    """Hertz coefficient kn = 4/3 E* sqrt(R*) (N/m^1.5): F = kn d^1.5."""
    return 4.0 / 3.0 * e_star * math.sqrt(r_star)


def impact(speed, e_star, r_star, m_star):
    """Elastic normal Hertz impact.

    Parameters
    ----------
    speed : float
        Normal approach speed (m/s), relative.
    e_star, r_star, m_star : float
        Effective modulus (Pa), radius (m) and mass (kg).

    Returns
    -------
    dict
        ``max_overlap`` (m), ``max_force`` (N), ``contact_time`` (s), ``restitution`` (1).
    """
    kn = normal_stiffness(e_star, r_star)
    max_overlap = (1.25 * m_star * speed ** 2 / kn) ** 0.4
    return {"max_overlap": max_overlap, "max_force": kn * max_overlap ** 1.5,
            "contact_time": CONTACT_TIME_FACTOR * max_overlap / speed, "restitution": 1.0}
