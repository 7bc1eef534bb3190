"""The contact model's numbers, YADE-free: damping, Hertz impact estimates, time step, check steps.

Standard library only. ``yade_scripts/physics.py`` gives these numbers to YADE's functors, and
``core.stability`` judges settings with the same formulas, so each is defined once, here.

- The model's normal damping ``eta_n = 2 beta sqrt(m* k)`` is read with the secant Hertz
  stiffness ``k = kn sqrt(delta)`` (Fn = kn delta^1.5 = k delta), while YADE's betan multiplies
  ``2 sqrt(m* k_t)`` with the tangent stiffness ``k_t = 1.5 kn sqrt(delta)``
  (TANGENT_OVER_SECANT); so in the continuous equations ``betan = beta / sqrt(1.5)``. A
  restitution coefficient is turned into beta by solving the model's own dimensionless impact
  equation (``beta_for_restitution``).
- YADE integrates that impact with its leapfrog, the dashpot acting on the velocity of the
  previous half step, which dissipates more than the ODE: about -4.2/(steps per contact) of e at
  e = 0.1. betan is therefore solved for the model's restitution under YADE's own discrete
  scheme (``leapfrog_restitution``) at the run's step and the design impact (a mean particle at
  the inlet speed, one value for particle pairs, one for the target), not for the ODE.

Impacts are tuples (R* m, E* Pa, m* kg, normal speed m/s); ``params`` a resolved deposit
parameter set (``core.schema.resolve``).
"""

import math


# Tangent-to-secant stiffness ratio of the Hertz force kn*delta^1.5.
TANGENT_OVER_SECANT = 1.5


def _dimensionless_restitution(beta_tangent, step=1e-3):
    """Restitution of a Hertz impact with YADE's normal dashpot, in dimensionless form.

    Solves X'' = -max(0, X^1.5 + 2 b sqrt(1.5) X^0.25 X'), X(0)=0, X'(0)=1 (overlap scaled
    by (m v0^2/kn)^0.4, time by that over v0), with ``b`` YADE's betan; the force is clipped at
    zero as YADE clips it (no attraction). Returns -X' when the overlap closes. RK4 with a step
    1e-3 of a contact time ~3.2 (the independent integrator in validation/ checks it).
    """
    c = 2.0 * beta_tangent * math.sqrt(TANGENT_OVER_SECANT)

    def acc(x, v):
        if x <= 0.0:
            return 0.0
        return -max(0.0, x ** 1.5 + c * x ** 0.25 * v)

    x, v = 0.0, 1.0
    while True:
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + 0.5 * step * k1v, acc(x + 0.5 * step * k1x, v + 0.5 * step * k1v)
        k3x, k3v = v + 0.5 * step * k2v, acc(x + 0.5 * step * k2x, v + 0.5 * step * k2v)
        k4x, k4v = v + step * k3v, acc(x + step * k3x, v + step * k3v)
        x_new = x + step / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v_new = v + step / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if x_new < 0.0 and v_new < 0.0:
            return -v_new
        x, v = x_new, v_new
        if v >= 0.0 and x <= 0.0:  # over-damped: the overlap never closes with a rebound
            return 0.0


def beta_for_restitution(restitution):
    """Model damping ratio beta (secant form) giving the normal restitution ``restitution``.

    Bisection on the dimensionless impact; e(beta) is monotonic and velocity-independent for this
    dashpot. Returns 0 for e = 1.
    """
    if restitution >= 1.0:
        return 0.0
    lo, hi = 0.0, 0.1
    while _dimensionless_restitution(hi / math.sqrt(TANGENT_OVER_SECANT)) > restitution:
        lo, hi = hi, 2.0 * hi
        if hi > 100.0:
            raise ValueError("restitution %g is below what a finite damping ratio gives"
                             % restitution)
    for _ in range(32):  # bracket width 2^-32 of beta: far below any measurable change of e
        mid = 0.5 * (lo + hi)
        if _dimensionless_restitution(mid / math.sqrt(TANGENT_OVER_SECANT)) > restitution:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def model_beta(params):
    """The model's damping ratio beta from params (``beta`` given, or from ``restitution``)."""
    if params["beta"] is not None:
        return params["beta"]
    return beta_for_restitution(params["restitution"])


def model_restitution(params):
    """The model's normal restitution (``restitution`` given, or that of ``beta``)."""
    if params["restitution"] is not None:
        return params["restitution"]
    return _dimensionless_restitution(params["beta"] / math.sqrt(TANGENT_OVER_SECANT))


def leapfrog_restitution(betan, step, phase):
    """Restitution of a damped Hertz impact as YADE 2023.02a integrates it, dimensionless.

    NewtonIntegrator is a leapfrog (velocity at half steps) and the Mindlin law reads the
    dashpot's velocity from the previous half step::

        V(k+1/2) = V(k-1/2) - h max(0, X(k)^1.5 + 2 b sqrt(1.5) X(k)^0.25 V(k-1/2))
        X(k+1)   = X(k) + h V(k+1/2)

    in the units of ``_dimensionless_restitution`` (overlap over (m* v^2/kn)^0.4, time over
    that / v). The first step in contact has X = ``phase`` h (0 < phase <= 1), V = 1.

    Parameters
    ----------
    betan : float
        YADE's betan (tangent-stiffness form).
    step : float
        h, the time step in units of (m* v^2/kn)^0.4 / v (``design_step``).
    phase : float
        Overlap at the first step in contact, in steps of free travel.

    Returns
    -------
    float
        -V at the first step out of contact. The impact always ends: where the dashpot would
        pull, the force is clipped at zero and the overlap closes at constant speed.
    """
    c = 2.0 * betan * math.sqrt(TANGENT_OVER_SECANT)
    x, v = phase * step, 1.0
    while x > 0.0:
        v -= step * max(0.0, x ** 1.5 + c * x ** 0.25 * v)
        x += step * v
    return -v


# Phases of the first contact step averaged over: a deposit's impacts start at any phase within
# a step. e varies with it by about +-1 % at e = 0.1 and 100 steps per contact; the mean over
# 16 midpoints is within 1e-5 of the mean over 256 (checked at e 0.05-0.9).
PHASES = 16


def discrete_betan(restitution, step):
    """YADE's betan that gives ``restitution`` under its leapfrog at dimensionless step ``step``,
    averaged over the phase of the first contact step (``leapfrog_restitution``).

    The mean e(betan) is smooth and decreasing: bracketed by doubling, then regula falsi with
    the Illinois rule (a few tens of impacts instead of bisection's hundreds).
    """
    if restitution >= 1.0:
        return 0.0

    def excess(b):
        return sum(leapfrog_restitution(b, step, (k + 0.5) / PHASES)
                   for k in range(PHASES)) / PHASES - restitution

    lo, hi = 0.0, 0.1
    f_lo, f_hi = excess(lo), excess(hi)
    if f_lo <= 0.0:  # e within the scheme's elastic error of 1 (~1e-5): no damping
        return 0.0
    while f_hi > 0.0:
        lo, f_lo, hi = hi, f_hi, 2.0 * hi
        if hi > 100.0:
            raise ValueError("restitution %g is below what a finite damping ratio gives at a "
                             "time step of %g contact units" % (restitution, step))
        f_hi = excess(hi)
    side = 0
    # stop at 1e-12 of betan (e changes by less than 1e-11 there): measured 7-15 phase-means in
    # all for e 0.999-0.05; the cap only guards against a stall in rounding
    for _ in range(200):
        if hi - lo <= 1e-12 * hi:
            break
        mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        f_mid = excess(mid)
        if f_mid == 0.0:
            return mid
        if f_mid > 0.0:
            lo, f_lo = mid, f_mid
            if side == 1:
                f_hi *= 0.5
            side = 1
        else:
            hi, f_hi = mid, f_mid
            if side == -1:
                f_lo *= 0.5
            side = -1
    return 0.5 * (lo + hi)


def hertz_coefficient(r_star, e_star):
    """YADE's kno (N/m^1.5): the Hertz force kno delta^1.5 with kno = 4/3 E* sqrt(R*), R* in m,
    E* in Pa."""
    return 4.0 / 3.0 * e_star * math.sqrt(r_star)


def design_step(impact, dt):
    """Time step ``dt`` (s) in the units of ``leapfrog_restitution`` for ``impact`` = (R* m,
    E* Pa, m* kg, normal speed m/s): dt v / (m* v^2 / kn)^0.4, kn = 4/3 E* sqrt(R*)."""
    r_star, e_star, m_star, speed = impact
    return dt * speed / (m_star * speed ** 2 / hertz_coefficient(r_star, e_star)) ** 0.4


def design_impacts(params):
    """The impacts a deposit's damping is solved for: a mean-size particle at the inlet speed on
    another (``"particle"``) and on the target (``"target"``), each (R* m, E* Pa, m* kg, speed
    m/s)."""
    r, r_star, e_star, m_star = mean_pair(params)
    e_target = target_modulus(params)
    speed = params["inlet_speed"]
    # the target is flat here (R* = r) for the smooth tube too: its R* = r Rt/(r + Rt) would
    # move betan by 1.4e-5 (defaults, measured), and the design impact stays the validation
    # suite's sphere-wall case
    return {"particle": (r_star, e_star, m_star, speed),
            "target": (r, e_target, 2.0 * m_star, speed)}


def yade_betan(params, impacts=None, dt=None):
    """YADE's betan per pair kind ({"particle": , "target": }) for the model's restitution.

    ``impacts`` (``design_impacts`` form) and ``dt`` (s) default to a deposit's: its design
    impacts and its time step from the smallest particle (``time_step``).
    """
    impacts = impacts or design_impacts(params)
    dt = dt or time_step(params, 0.5 * params["d_min"])
    e = model_restitution(params)
    steps = {kind: design_step(impact, dt) for kind, impact in impacts.items()}
    solved = {h: discrete_betan(e, h) for h in set(steps.values())}  # equal impacts: one solve
    return {kind: solved[h] for kind, h in steps.items()}


def reduced(a, b):
    """a b / (a + b), the reduced radius, mass or inertia of two bodies; an infinite one gives the
    other exactly."""
    if math.isinf(b):
        return a
    if math.isinf(a):
        return b
    return a * b / (a + b)


def effective_modulus(young1_pa, poisson1, young2_pa, poisson2):
    """Hertz effective modulus E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2) (Pa) of two bodies."""
    return 1.0 / ((1.0 - poisson1 ** 2) / young1_pa + (1.0 - poisson2 ** 2) / young2_pa)


def pair_modulus(params):
    """Effective modulus E* (Pa) of two particles, stiffness scaled: E / (2 (1 - nu^2)), the
    equal-material case of ``effective_modulus`` (written so, as the deposits have always
    computed it: the two forms can differ in the last bit)."""
    return params["young"] * params["stiffness_scale"] / (2.0 * (1.0 - params["poisson"] ** 2))


def target_modulus(params):
    """Effective modulus E* (Pa) of a particle on the target, stiffness scaled."""
    scale = params["stiffness_scale"]
    return effective_modulus(params["young"] * scale, params["poisson"],
                             params["target_young"] * scale, params["target_poisson"])


def mean_pair(params):
    """Two mean-size particles meeting head-on: (radius m, R* m, E* Pa, m* kg)."""
    r = 0.25 * (params["d_min"] + params["d_max"])
    e_star = pair_modulus(params)
    m_star = 0.5 * params["density"] * 4.0 / 3.0 * math.pi * r ** 3
    return r, 0.5 * r, e_star, m_star


# Hertz contact time over (peak overlap / impact speed): (4/5) B(2/5, 1/2), as validation/hertz.py.
HERTZ_TIME_FACTOR = 2.9432


def hertz_impact(impact):
    """Elastic Hertz impact ``impact`` = (R* m, E* Pa, m* kg, normal speed m/s): (peak overlap m,
    contact time s). Peak overlap (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)."""
    r_star, e_star, m_star, speed = impact
    overlap = (1.25 * m_star * speed ** 2 / hertz_coefficient(r_star, e_star)) ** 0.4
    return overlap, HERTZ_TIME_FACTOR * overlap / speed


def rolling_stiffness(params):
    """Rolling stiffness krot (N m/rad) for the elastic part of rolling resistance.

    YADE's Mindlin law takes one constant krot for all contacts; it is set to k_t * r_mean^2 with
    k_t the tangent Hertz stiffness of two mean particles at the overlap of a head-on impact at
    the inlet speed, so the rolling moment reaches its cap after a rotation of order mu_r.
    """
    r, r_star, e_star, m_star = mean_pair(params)
    overlap, _ = hertz_impact((r_star, e_star, m_star, params["inlet_speed"]))
    return TANGENT_OVER_SECANT * hertz_coefficient(r_star, e_star) * math.sqrt(overlap) * r ** 2


def hertz_contact_time(params):
    """Elastic Hertz contact time (s) of two mean-size particles meeting at the inlet speed."""
    _, r_star, e_star, m_star = mean_pair(params)
    return hertz_impact((r_star, e_star, m_star, params["inlet_speed"]))[1]


def check_steps(params, r_min):
    """Steps run between two Python checks of a deposit (feed, removal, rest, moment caps).

    At most one feed interval, the time a particle needs to fly one smallest radius ``r_min``
    (m), and ``check_contact_times`` Hertz contact times of a mean particle, so a check follows
    each impact closely.
    """
    check_time = min(1.0 / params["feed_rate"], r_min / params["inlet_speed"],
                     params["check_contact_times"] * hertz_contact_time(params))
    return max(1, int(round(check_time / time_step(params, r_min))))


def p_wave_time_step(radius_m, young_pa, density):
    """P-wave time step r / sqrt(E / rho) in seconds."""
    return radius_m / math.sqrt(young_pa / density)


def time_step(params, r_min):
    """The run's fixed time step: dt_fraction of the P-wave step of the smallest particle."""
    return params["dt_fraction"] * p_wave_time_step(
        r_min, params["young"] * params["stiffness_scale"], params["density"])
