"""The contact physics, made once: materials, Hertz-Mindlin functors, time step.

Every YADE scene of the project (deposits and impact benchmarks) takes its contact model from
here, so what the validation measures is what the deposits run. Runs inside YADE (Debian's
python3); imports only the standard library and YADE.

Choices made against YADE's defaults (each measured in the validation report):
- Walls and facets are infinite bodies: ``hertzian=True`` on their Ig2 functors gives R* = R of
  the sphere, as the model states (YADE's default is R*=R/2 for walls, 2R/3 for facets).
- The smooth tube (a GridConnection, targets.smooth_cylinder) meets a sphere as a sphere of the
  tube's radius Rt would: R* = r Rt / (r + Rt), the curvature across the axis counted, the
  straight one along it not. Hertz for a sphere on a cylinder is elliptical, with an equivalent
  radius close to sqrt(r * r Rt / (r + Rt)) (Johnson 1985, ch. 4): the flat R* = r and this one
  lie on either side of it by the same factor, sqrt(1 + r/Rt) in R* (+-2.4 % in stiffness at
  r/Rt = 0.1). Either is an approximation; this one comes with a single contact per particle.
- Damping is given to YADE as ``betan``/``betas``, never as ``en``/``es``: the model's normal
  damping ``eta_n = 2 beta sqrt(m* k)`` is read with the secant Hertz stiffness
  ``k = kn sqrt(delta)`` (Fn = kn delta^1.5 = k delta), while YADE's betan multiplies
  ``2 sqrt(m* k_t)`` with the tangent stiffness ``k_t = 1.5 kn sqrt(delta)``; so in the
  continuous equations ``betan = beta / sqrt(1.5)``. A restitution coefficient is turned into
  beta by solving the model's own dimensionless impact equation (``beta_for_restitution``).
- YADE integrates that impact with its leapfrog, the dashpot acting on the velocity of the
  previous half step, which dissipates more than the ODE: about -4.2/(steps per contact) of e at
  e = 0.1. betan is therefore solved for the model's restitution under YADE's own discrete
  scheme (``leapfrog_restitution``) at the run's step and the design impact (a mean particle at
  the inlet speed, one value for particle pairs, one for the target), not for the ODE.
- The model has no tangential dashpot: ``betas = 0``.
- The tangential stiffness is YADE's Mindlin form ks = 8 G* sqrt(R* delta) with Mindlin's
  G* = [(2 - nu1)/G1 + (2 - nu2)/G2]^-1 (measured on YADE 2023.02a: no averaged G or nu; see
  docs/contact-validation.md, pinned by tests/test_contact_yade.py).
"""

import math

from yade import (O, FrictMat, Vector3, Ig2_Facet_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom,
                  Ig2_Sphere_GridConnection_ScGridCoGeom, Ig2_Wall_Sphere_ScGeom,
                  Ip2_FrictMat_FrictMat_MindlinPhys,
                  Law2_ScGeom_MindlinPhys_Mindlin, MatchMaker)

# Tangent-to-secant stiffness ratio of the Hertz force kn*delta^1.5.
TANGENT_OVER_SECANT = 1.5
# Largest growth of a twisting moment past its cap within one check, as a fraction of the cap:
# the cut between checks then raises the mean twisting moment by about half of it.
TWIST_OVERSHOOT = 0.05
# A twisting contact slides only if the cap's torque alone would take this many checks to stop
# its spin: it cannot reverse before the next check, where its softened spring would let go.
TWIST_SLIDE_CHECKS = 2.0
# Steps between moment caps on the contacts of a particle that has just entered: a Hertz impact
# lasts ~100-200 steps at the default time step.
WATCH_STEPS = 8
# Checks after a particle enters during which it is watched so: it enters a few chord sags
# (about one check of flight) before its first possible contact.
FRESH_CHECKS = 3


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
    scale = params["stiffness_scale"]
    e_target = 1.0 / ((1.0 - params["poisson"] ** 2) / (params["young"] * scale)
                      + (1.0 - params["target_poisson"] ** 2) / (params["target_young"] * scale))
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


def make_materials(params):
    """Particle and target materials (FrictMat), stiffness scaled by ``stiffness_scale``.

    Returns
    -------
    (FrictMat, FrictMat)
        particle material, target (tube/plate) material.
    """
    scale = params["stiffness_scale"]
    particle = FrictMat(young=params["young"] * scale, poisson=params["poisson"],
                        density=params["density"], frictionAngle=math.atan(params["friction"]),
                        label="particle")
    target = FrictMat(young=params["target_young"] * scale, poisson=params["target_poisson"],
                      density=7850.0, frictionAngle=math.atan(params["target_friction"]),
                      label="target")
    return particle, target


def contact_functors(params, particle_mat, target_mat, impacts=None, dt=None):
    """Ig2 list, Ip2 list and Law2 list for an InteractionLoop, from params.

    Only the geometry functors a scene needs are worth listing, but the three here are cheap to
    hold: the dispatcher picks by shape pair. ``impacts`` and ``dt`` (see ``yade_betan``) are
    for scenes whose impacts are known exactly (the contact benchmarks); a deposit leaves them.
    """
    betan = yade_betan(params, impacts, dt)
    pid, tid = particle_mat.id, target_mat.id
    friction_angles = MatchMaker(matches=((pid, pid, math.atan(params["friction"])),
                                          (pid, tid, math.atan(params["target_friction"]))))
    ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(
        betan=MatchMaker(matches=((pid, pid, betan["particle"]), (pid, tid, betan["target"]))),
        betas=MatchMaker(algo="val", val=0.0),
        frictAngle=friction_angles,
        gamma=params["surface_energy"],
        eta=params["rolling_resistance"],
        krot=rolling_stiffness(params) if params["rolling_resistance"] > 0 else 0.0,
        ktwist=rolling_stiffness(params) if params["twisting_resistance"] > 0 else 0.0,
        label="ip2")
    law2 = Law2_ScGeom_MindlinPhys_Mindlin(
        includeAdhesion=params["surface_energy"] > 0,
        includeMoment=params["rolling_resistance"] > 0 or params["twisting_resistance"] > 0,
        label="law2")
    ig2 = [Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(hertzian=True),
           Ig2_Wall_Sphere_ScGeom(hertzian=True), Ig2_Sphere_GridConnection_ScGridCoGeom()]
    return ig2, [ip2], [law2]


def reduced(a, b):
    """a b / (a + b), the reduced radius, mass or inertia of two bodies; an infinite one gives the
    other exactly."""
    if math.isinf(b):
        return a
    if math.isinf(a):
        return b
    return a * b / (a + b)


def cap_contact_moments(params, interactions, bodies, check_time_s):
    """Give every contact the model's rolling and twisting resistance, from its current forces.

    Rolling: YADE's Mindlin law caps the rolling moment at maxBendPl |Fn| with maxBendPl = eta
    (refR1 + refR2)/2 and Fn the NET normal force. Two things break the model there: with
    ``hertzian=True`` a facet's reference radius is huge, so on the target the cap never acts,
    and with adhesion the net force of a resting contact is near zero, so neither does the cap
    (measured: adhesive particles kept rolling round the tube). Coulomb slip in the same law uses
    |Fn| + F_adhesion (Thornton 1991); the cap is made to do the same, eta R* (|Fn| + F_ad), by
    rescaling maxBendPl.

    Twisting (``twisting_resistance`` eta_t): YADE's twisting spring is elastic, with one
    stiffness for all contacts and no limit, so a contact never dissipates spin about its normal;
    an adhesive particle held by one contact then twirls round it (measured: doublets on the
    tube orbiting at 1.2 m/s for milliseconds; with Lubkin's friction torque over the Hertz
    contact circle, 3 pi/16 mu a F with a ~ 0.03 R*, pairs were still twirling 0.1 ms on). The
    twisting moment is capped like the rolling one, at eta_t R* (|Fn| + F_ad), the form of
    YADE's CohFrictMat etaTwist, standing for the particles' irregular shape. The cap is applied
    between checks (``check_time_s`` apart). A contact whose spin the cap could not stop within
    TWIST_SLIDE_CHECKS checks slides: its moment is set to the cap against the spin, on a spring
    softened so that it grows at most TWIST_OVERSHOOT of the cap before the next check. Any
    other contact has the stiff spring (the rolling stiffness), its moment cut back to the cap.
    So a softened spring is never let go, which would return far more than it stored.

    Call it between runs of the engines: the caps lag the forces by at most one check.
    """
    eta, eta_twist = params["rolling_resistance"], params["twisting_resistance"]
    if eta == 0.0 and eta_twist == 0.0:
        return
    adhesive = params["surface_energy"] > 0.0
    twist_stiffness = rolling_stiffness(params)
    no_spin = Vector3(0.0, 0.0, 0.0)
    # per body, looked up once per call: (radius m, moment of inertia kg m^2, angular velocity
    # rad/s); a body is in 2-3 contacts and each lookup crosses into C++. The target never
    # turns: infinite inertia, and a facet or wall is flat: infinite radius. The cylinder's
    # radius enters as in YADE's Hertz stiffness for it (R* = r R / (r + R)).
    looked_up = {}

    def body_constants(body_id):
        if body_id not in looked_up:
            body = bodies[body_id]
            kind = type(body.shape).__name__
            if kind == "Sphere":
                looked_up[body_id] = (body.shape.radius, body.state.inertia[0], body.state.angVel)
            else:
                radius = body.shape.radius if kind == "GridConnection" else math.inf
                looked_up[body_id] = (radius, math.inf, no_spin)
        return looked_up[body_id]

    for i in interactions:
        if not i.isReal:
            continue
        phys = i.phys
        s1, s2 = body_constants(i.id1), body_constants(i.id2)
        r_star = reduced(s1[0], s2[0])
        net = phys.normalForce.norm()
        load = net + (phys.adhesionForce if adhesive else 0.0)
        if eta > 0.0:
            # YADE multiplies maxBendPl by the net force, which on a resting adhesive contact is
            # a tiny remainder (~weight, 1e-6 of F_ad) that changes within a check. Dividing by
            # the net force as it is now, floored far below any weight, errs on the safe side:
            # if the net force grows before the next check the cap is too high for one check
            # (the moment is cut back then); a high floor (1e-3 F_ad) made it 300x too low.
            phys.maxBendPl = eta * r_star * load / max(net, 1e-9 * (load - net), 1e-300)
        if eta_twist > 0.0:
            cap = eta_twist * r_star * load
            normal = i.geom.normal
            # YADE adds -ktw * spin * dt to the moment on id2 (spin of id2 relative to id1)
            spin = (s2[2] - s1[2]).dot(normal)
            i_star = reduced(s1[1], s2[1])
            twist = phys.momentTwist.dot(normal)
            # Sliding: the cap alone cannot reverse the spin before the next check, and the
            # stiff spring would pass the cap within it. A softened spring must never unload:
            # loaded to the cap and let go, it returns cap^2 / (2 ktw), up to 1e4 x what the
            # stiff one holds (before this rule: tube deposits stopped as unstable, and the spin
            # of test_a_stopped_spin_never_comes_back came back to 1.6 x its elastic bound).
            sliding = (abs(spin) * i_star > TWIST_SLIDE_CHECKS * cap * check_time_s
                       and abs(spin) * check_time_s * twist_stiffness > TWIST_OVERSHOOT * cap)
            if sliding:
                phys.ktw = TWIST_OVERSHOOT * cap / (abs(spin) * check_time_s)
                twist = -math.copysign(cap, spin)
            else:
                phys.ktw = twist_stiffness
                twist = math.copysign(min(abs(twist), cap), twist)
            phys.momentTwist = normal * twist


def run_check(params, steps, fresh_ids=()):
    """Run ``steps`` time steps, then give every contact its moment caps (cap_contact_moments).

    The caps follow the forces only between runs of the engines; until then a new contact has
    YADE's own caps, which on the target are unbounded. The contacts of the bodies in
    ``fresh_ids`` (particles that have just entered and are about to make their first impact)
    are therefore capped every WATCH_STEPS steps as well.
    """
    check_time = steps * O.dt
    for k in range(1, steps + 1):
        O.step()  # O.run(n, True) would poll with ~40 ms sleeps
        if fresh_ids and k % WATCH_STEPS == 0:
            contacts = [i for b in fresh_ids for i in O.bodies[b].intrs()]
            cap_contact_moments(params, contacts, O.bodies, check_time)
    cap_contact_moments(params, O.interactions, O.bodies, check_time)


def mean_pair(params):
    """Two mean-size particles meeting head-on: (radius m, R* m, E* Pa, m* kg)."""
    r = 0.25 * (params["d_min"] + params["d_max"])
    e_star = params["young"] * params["stiffness_scale"] / (2.0 * (1.0 - params["poisson"] ** 2))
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
