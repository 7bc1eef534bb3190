"""The contact physics, made once: materials, Hertz-Mindlin functors, moment caps.

Every YADE scene of the project (deposits and impact benchmarks) takes its contact model from
here, so what the validation measures is what the deposits run. Runs inside YADE (Debian's
python3); imports only the standard library, YADE and ``core.contact``.

Choices made against YADE's defaults (each measured in the validation report):
- Walls and facets are infinite bodies: ``hertzian=True`` on their Ig2 functors gives R* = R of
  the sphere, as the model states (YADE's default is R*=R/2 for walls, 2R/3 for facets).
- The smooth tube (a GridConnection, targets.smooth_cylinder) meets a sphere as a sphere of the
  tube's radius Rt would: R* = r Rt / (r + Rt), the curvature across the axis counted, the
  straight one along it not. Hertz for a sphere on a cylinder is elliptical, with an equivalent
  radius close to sqrt(r * r Rt / (r + Rt)) (Johnson 1985, ch. 4): the flat R* = r and this one
  lie on either side of it by the same factor, sqrt(1 + r/Rt) in R* (+-2.4 % in stiffness at
  r/Rt = 0.1). Either is an approximation; this one comes with a single contact per particle.
- Damping is given to YADE as ``betan``/``betas``, never as ``en``/``es``: betan is solved for
  the model's restitution under YADE's own leapfrog (``core.contact.yade_betan``, where the
  numbers of the contact model live: damping, Hertz estimates, time step, check steps).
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

from core import contact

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
    hold: the dispatcher picks by shape pair. ``impacts`` and ``dt`` (see
    ``core.contact.yade_betan``) are for scenes whose impacts are known exactly (the contact
    benchmarks); a deposit leaves them.
    """
    betan = contact.yade_betan(params, impacts, dt)
    pid, tid = particle_mat.id, target_mat.id
    friction_angles = MatchMaker(matches=((pid, pid, math.atan(params["friction"])),
                                          (pid, tid, math.atan(params["target_friction"]))))
    ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(
        betan=MatchMaker(matches=((pid, pid, betan["particle"]), (pid, tid, betan["target"]))),
        betas=MatchMaker(algo="val", val=0.0),
        frictAngle=friction_angles,
        gamma=params["surface_energy"],
        eta=params["rolling_resistance"],
        krot=contact.rolling_stiffness(params) if params["rolling_resistance"] > 0 else 0.0,
        ktwist=contact.rolling_stiffness(params) if params["twisting_resistance"] > 0 else 0.0,
        label="ip2")
    law2 = Law2_ScGeom_MindlinPhys_Mindlin(
        includeAdhesion=params["surface_energy"] > 0,
        includeMoment=params["rolling_resistance"] > 0 or params["twisting_resistance"] > 0,
        label="law2")
    ig2 = [Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom(hertzian=True),
           Ig2_Wall_Sphere_ScGeom(hertzian=True), Ig2_Sphere_GridConnection_ScGridCoGeom()]
    return ig2, [ip2], [law2]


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
    twist_stiffness = contact.rolling_stiffness(params)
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
        r_star = contact.reduced(s1[0], s2[0])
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
            i_star = contact.reduced(s1[1], s2[1])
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
