"""Two-body impact benchmark scene: a sphere against a sphere, a wall, a facet or the tube.

Run in YADE's Python: ``python -m core.yadelaunch yade_scripts/impact.py CASE.json OUT.json``
(or ``yade -n -x``, which also opens YADE's servers). CASE.json holds contact parameters
(core.schema.CONTACT_PARAMS names; missing ones take their defaults); OUT.json receives
the resolved parameters, the contact physics YADE built (kno, kso, radii) and the time series of
the impact, one row per step.

Geometry: body 1 is a sphere moving towards -z with normal speed ``speed cos(angle)`` and
tangential speed ``speed sin(angle)`` along +x, spinning about y; body 2 (second sphere centred
at the origin at first touch, wall z = 0, a facet in z = 0, or the deposits' smooth tube of
radius ``radius2`` along the y axis, so the impact stays in the x-z plane) lies below. The
bodies touch with their line of centres along z, sphere 1 at x = 0, START_GAP_STEPS steps after
the start. Sphere-sphere impacts run in the centre-of-mass frame, so both spheres move. The
physics (materials, Hertz-Mindlin functors, time step) comes from yade_scripts/physics.py
exactly as the deposits call it; gravity is zero and NewtonIntegrator has no numerical damping.
"""

import json
import math
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0])))
sys.path.insert(0, REPO)
sys.path.insert(0, os.path.join(REPO, "yade_scripts"))

from yade import (Bo1_Facet_Aabb, Bo1_GridConnection_Aabb, Bo1_Sphere_Aabb,  # noqa: E402
                  Bo1_Wall_Aabb, ForceResetter, InsertionSortCollider, InteractionLoop,
                  NewtonIntegrator, O, utils)
import yade.config  # noqa: E402

import physics  # noqa: E402
import targets  # noqa: E402
from core import schema  # noqa: E402
from core.contact import (design_step, effective_modulus, hertz_impact, reduced,  # noqa: E402
                          time_step)
from core.jsonfile import write_text  # noqa: E402

# Steps of free flight before the bodies touch: the first rows are free flight, which the
# analysis uses to interpolate the contact start exactly.
START_GAP_STEPS = 3.5
# Free-flight steps recorded after the contact ends (the rebound velocities are then constant).
AFTER_STEPS = 3
# Cap on the run length, in Hertz contact times of the elastic impact: damping lengthens the
# contact only by a few tens of percent, so a sphere still in contact after this many is
# captured by adhesion (stop "captured") or, without adhesion, a failure worth reporting.
MAX_CONTACT_TIMES = 50.0
# Half-size of the facet triangle's inscribed circle, in sphere radii: the sphere, which slides
# or rolls a small fraction of its radius during one contact, stays far from the edges.
FACET_SIZE_RADII = 20.0


def pair_constants(contact, m1, m2):
    """(R* m, E* Pa, m* kg, normal speed m/s) of the case's impact; ``m2`` None for a wall,
    facet or tube (an infinite body)."""
    r1, r2 = contact["radius"], contact["radius2"]
    if m2 is None:
        # A wall or facet is flat (infinite radius); the tube is curved across its axis only.
        r_star = reduced(r1, r2 if contact["case"] == "sphere-tube" else math.inf)
        m_star = m1
        young2, poisson2 = contact["wall_young"], contact["wall_poisson"]
    else:
        r_star, m_star = reduced(r1, r2), reduced(m1, m2)
        young2, poisson2 = contact["young"], contact["poisson"]
    e_star = effective_modulus(contact["young"], contact["poisson"], young2, poisson2)
    vn = contact["speed"] * math.cos(math.radians(contact["angle_deg"]))
    return r_star, e_star, m_star, vn


def build_scene(contact):
    """Add the two bodies to O.bodies and the engines; return (id1, id2, masses (m1, m2 or
    None), dt s, deposit params, impact constants (``pair_constants``))."""
    params = schema.contact_deposit_params(contact)
    particle_mat, target_mat = physics.make_materials(params)
    O.materials.append(particle_mat)
    O.materials.append(target_mat)
    r1, r2 = contact["radius"], contact["radius2"]
    dt = time_step(params, min(r1, r2))
    vn = contact["speed"] * math.cos(math.radians(contact["angle_deg"]))
    vt = contact["speed"] * math.sin(math.radians(contact["angle_deg"]))
    # Each body starts where free flight brings it to the touching position, line of centres
    # along z, START_GAP_STEPS steps later: the references start there. (Starting sphere 1
    # straight above sphere 2 tilted the touching line by 3.5 vt dt / (r1 + r2), 6e-4 rad at
    # 80 deg, which moved the two spheres' restitution by -0.8 %.)
    lead_s = START_GAP_STEPS * dt
    case = contact["case"]
    if case == "sphere-sphere":
        body2 = utils.sphere((0, 0, 0), r2, material=particle_mat)
        body1 = utils.sphere((0, 0, r1 + r2), r1, material=particle_mat)
        m1, m2 = body1.state.mass, body2.state.mass
        # centre-of-mass frame: the relative velocity is (vt, 0, -vn)
        body1.state.vel = (vt * m2 / (m1 + m2), 0, -vn * m2 / (m1 + m2))
        body2.state.vel = (-vt * m1 / (m1 + m2), 0, vn * m1 / (m1 + m2))
    else:
        # the tube is built below: targets.smooth_cylinder appends its bodies itself
        body2, top = None, (r2 if case == "sphere-tube" else 0.0)
        if case == "sphere-wall":
            body2 = utils.wall(0.0, axis=2, sense=1, material=target_mat)
        elif case == "sphere-facet":
            a = FACET_SIZE_RADII * r1
            # equilateral triangle in z = 0 with inscribed circle of radius a about the origin
            corners = [(2 * a * math.cos(math.radians(90 + 120 * k)),
                        2 * a * math.sin(math.radians(90 + 120 * k)), 0.0) for k in range(3)]
            body2 = utils.facet(corners, material=target_mat)
        body1 = utils.sphere((0, 0, r1 + top), r1, material=particle_mat)
        m1, m2 = body1.state.mass, None
        body1.state.vel = (vt, 0, -vn)
    for body in (body1, body2):
        if body is not None:
            body.state.pos = body.state.pos - body.state.vel * lead_s
    if body2 is None:
        half = FACET_SIZE_RADII * r1
        id2 = targets.smooth_cylinder((0, -half, 0), (0, half, 0), r2, target_mat)
    else:
        id2 = O.bodies.append(body2)
    id1 = O.bodies.append(body1)
    O.bodies[id1].state.angVel = (0, contact["spin"], 0)
    # the damping is solved for this very impact at this step (the deposits: for their mean one)
    impact = pair_constants(contact, m1, m2)
    ig2, ip2, law2 = physics.contact_functors(params, particle_mat, target_mat,
                                              impacts={"particle": impact, "target": impact},
                                              dt=dt)
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb(), Bo1_Facet_Aabb(),
                               Bo1_GridConnection_Aabb()],
                              verletDist=0.1 * min(r1, r2)),
        InteractionLoop(ig2, ip2, law2),
        NewtonIntegrator(damping=0.0, gravity=(0, 0, 0)),
    ]
    O.dt = dt
    return id1, id2, (m1, m2), dt, params, impact


def geometric_overlap(contact, id1, id2):
    """Overlap (m) from the body positions: positive in contact, negative = gap."""
    p1 = O.bodies[id1].state.pos
    if contact["case"] == "sphere-sphere":
        p2 = O.bodies[id2].state.pos
        return contact["radius"] + contact["radius2"] - (p1 - p2).norm()
    if contact["case"] == "sphere-tube":
        return contact["radius"] + contact["radius2"] - math.hypot(p1[0], p1[2])
    return contact["radius"] - p1[2]


def _vec(v):
    return [v[0], v[1], v[2]]


def run(contact):
    """Run one impact; return the JSON-ready result (see the module docstring)."""
    id1, id2, masses, dt, params, impact = build_scene(contact)
    max_steps = int(MAX_CONTACT_TIMES * hertz_impact(impact)[1] / dt) + 100
    names = ("t", "overlap", "overlap_yade", "fn", "ft", "pos1", "vel1", "angvel1", "pos2", "vel2",
             "angvel2")
    series = {k: [] for k in names}
    phys_seen = None
    touched, after = False, 0
    stop = "step limit"
    for _ in range(max_steps):
        # state at t_n before the step; the step then computes the forces from these positions
        row = {"t": O.time, "overlap": geometric_overlap(contact, id1, id2)}
        b1, b2 = O.bodies[id1].state, O.bodies[id2].state
        row.update(pos1=_vec(b1.pos), vel1=_vec(b1.vel), angvel1=_vec(b1.angVel),
                   pos2=_vec(b2.pos), vel2=_vec(b2.vel), angvel2=_vec(b2.angVel))
        O.step()
        inter = O.interactions[id1, id2] if O.interactions.has(id1, id2) else None
        real = inter is not None and inter.isReal
        if real:
            touched = True
            # YADE applies -(normalForce + shearForce) to its id1, +() to id2; geom.normal
            # points from id1 to id2, so normalForce . normal is the repulsion either way
            sign = 1.0 if inter.id1 == id2 else -1.0
            row.update(overlap_yade=inter.geom.penetrationDepth,
                       fn=inter.phys.normalForce.dot(inter.geom.normal),
                       ft=_vec(inter.phys.shearForce * sign))
            if phys_seen is None:
                phys_seen = {"kno": inter.phys.kno, "kso": inter.phys.kso,
                             "betan": inter.phys.betan, "betas": inter.phys.betas,
                             "tan_friction_angle": inter.phys.tangensOfFrictionAngle,
                             "refR1": inter.geom.refR1, "refR2": inter.geom.refR2,
                             "body1_is": "impacting sphere" if inter.id1 == id1 else "target"}
        else:
            row.update(overlap_yade=None, fn=0.0, ft=[0.0, 0.0, 0.0])
        for k in names:
            series[k].append(row[k])
        if touched and not real:
            after += 1
            if after > AFTER_STEPS:
                stop = "separated"
                break
    if stop == "step limit" and touched and contact["surface_energy"] > 0:
        stop = "captured"
    return {"contact": contact, "deposit_params": params, "dt": dt, "yade_version":
            yade.config.version, "masses": list(masses), "stop": stop, "phys": phys_seen,
            "design_step": design_step(impact, dt),
            "series": series}


def main(argv):
    if len(argv) != 3:
        sys.stderr.write("usage: impact.py CASE.json OUT.json\n")
        return 2
    with open(argv[1]) as f:
        try:
            contact = schema.resolve_contact(json.load(f))
        except ValueError as exc:
            sys.stderr.write("impact.py: %s\n" % exc)
            return 2
    result = run(contact)
    write_text(argv[2], json.dumps(result))
    return 0 if result["stop"] in ("separated", "captured") else 1


sys.exit(main(sys.argv))
