"""Rolling and twisting resistance benchmark: one adhesive sphere on the plate.

Run in YADE's Python (``yade -n -x`` runs it too, and opens YADE's servers):
``python -m core.yadelaunch yade_scripts/resistance.py roll|twist OUT.json [--checks N]
[--after N] [NAME=VALUE ...]``
(deposit parameter names, core/schema.py). The sphere (diameter d_min) sits on the deposit
plate at its equilibrium overlap under gravity and adhesion, then either rolls along +x at
``inlet_speed`` (``roll``) or spins about the plate normal at ``inlet_speed / r`` (``twist``).
The contact physics, the check interval and the moment caps between checks come from
yade_scripts/physics.py and core/contact.py exactly as the deposits use them. OUT.json receives
the sphere's speed and spin at every check, and what the theory needs (mass, radius, loads,
overlap).
"""

import json
import math
import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0])))
sys.path[:0] = [REPO, os.path.join(REPO, "yade_scripts")]

from yade import (Bo1_Facet_Aabb, Bo1_Sphere_Aabb, ForceResetter,  # noqa: E402
                  InsertionSortCollider, InteractionLoop, NewtonIntegrator, O, utils)

import physics  # noqa: E402
import targets  # noqa: E402
from core import contact, schema  # noqa: E402
from core.jsonfile import write_text  # noqa: E402

# The sphere has stopped once its speed (spin times radius) falls below this fraction of the
# start; the run goes on AFTER_CHECKS (--after) checks after that, or stops at --checks (default
# 400).
STOPPED_FRACTION, AFTER_CHECKS, MAX_CHECKS = 0.01, 10, 400


def main(argv):
    mode, out, args = argv[1], argv[2], list(argv[3:])
    counts = {"--checks": MAX_CHECKS, "--after": AFTER_CHECKS}
    for option in counts:
        if option in args:
            k = args.index(option)
            counts[option] = int(args[k + 1])
            del args[k:k + 2]
    max_checks, after_checks = counts["--checks"], counts["--after"]
    params = schema.resolve(dict(schema.parse_assignment(a) for a in args))
    particle_mat, target_mat = physics.make_materials(params)
    O.materials.append(particle_mat)
    O.materials.append(target_mat)
    targets.build_plate(params, target_mat, (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))
    ig2, ip2, law2 = physics.contact_functors(params, particle_mat, target_mat)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()]),
                 InteractionLoop(ig2, ip2, law2),
                 NewtonIntegrator(damping=0.0, gravity=(0.0, 0.0, -params["gravity"]))]
    radius = 0.5 * params["d_min"]
    O.dt = contact.time_step(params, radius)
    steps = contact.check_steps(params, radius)

    # inside the first of the plate's two triangles, far from the diagonal and the edges
    centre = (0.75 * params["section_length"], -0.25 * params["plate_width"])
    sphere = utils.sphere(centre + (radius,), radius, material=particle_mat)
    mass = sphere.state.mass
    kno = contact.hertz_coefficient(radius, contact.target_modulus(params))
    adhesion = 4.0 * math.pi * params["surface_energy"] * radius
    load = adhesion + mass * params["gravity"]  # Hertz load at rest: kno delta^1.5 = F_ad + m g
    overlap = (load / kno) ** (2.0 / 3.0)
    sphere.state.pos = centre + (radius - overlap,)
    speed = params["inlet_speed"]
    if mode == "roll":
        sphere.state.vel = (speed, 0.0, 0.0)
        sphere.state.angVel = (0.0, speed / radius, 0.0)  # rolling without slip along +x
    else:
        sphere.state.angVel = (0.0, 0.0, speed / radius)
    sid = O.bodies.append(sphere)

    rows, start, quiet = [], speed, 0
    while len(rows) < max_checks and quiet < after_checks:
        physics.run_check(params, steps, [sid] if O.iter < physics.FRESH_CHECKS * steps else [])
        state = O.bodies[sid].state
        rows.append([O.time, state.vel[0], state.vel.norm(), state.angVel[2], state.angVel[1]])
        now = state.vel[0] if mode == "roll" else state.angVel[2] * radius
        quiet = quiet + 1 if quiet or now < STOPPED_FRACTION * start else 0
    phys = O.interactions[sid, 0].phys if O.interactions.has(sid, 0) else None
    record = {"mode": mode, "params": params, "mass": mass, "radius": radius,
              "adhesion": adhesion, "load": load, "overlap": overlap, "kno": kno,
              "yade_kno": phys.kno if phys else None,
              "yade_adhesion": phys.adhesionForce if phys else None,
              "twist_stiffness": contact.rolling_stiffness(params),
              "check_steps": steps, "dt": O.dt,
              "columns": ["t", "vx", "speed", "spin_z", "spin_y"], "rows": rows}
    write_text(out, json.dumps(record))


main(sys.argv)
