"""YADE script: cost of a deposit check against the fraction of particles frozen or buried.

A cubic block of n^3 touching spheres at rest (the deposits' mean size, material and contact law,
yade_scripts/physics.py, default parameters) is stepped by the deposits' own check
(physics.run_check: the engines, then the moment caps of every contact) three ways: all
particles dynamic; the lowest layers frozen (non-dynamic, as deposit.py freezes); the same
layers buried (radius shrunk by core.burial's BURIED_RADIUS_FRACTION, so out of the contact
search). Writes CPU seconds per step for each fraction of layers. Run by benchmarks/freezing.py:

    yade -n -x benchmarks/freezing_steps.py OUT.json N_SIDE CHECKS FRACTION [FRACTION ...]
"""

import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
REPO = os.path.dirname(HERE)
sys.path[:0] = [os.path.join(REPO, "yade_scripts"), REPO]

from yade import (O, Bo1_Sphere_Aabb, ForceResetter, InsertionSortCollider,  # noqa: E402
                  InteractionLoop, NewtonIntegrator, utils)

import physics  # noqa: E402
from core.burial import BURIED_RADIUS_FRACTION  # noqa: E402
from core import contact, schema  # noqa: E402
from core.jsonfile import write_json  # noqa: E402



def build(p, n_side):
    """The block and engines; returns the body ids layer by layer (lowest first)."""
    O.reset()
    mat, target = physics.make_materials(p)
    O.materials.append(mat)
    O.materials.append(target)
    r, r_star, e_star, _ = contact.mean_pair(p)
    # spacing at the overlap where the Hertz force balances the DMT pull-off 4 pi gamma R*:
    # the block rests, every contact closed
    kno = contact.hertz_coefficient(r_star, e_star)
    step = 2.0 * r - (4.0 * 3.141592653589793 * p["surface_energy"] * r_star / kno) ** (2 / 3)
    layers = []
    for k in range(n_side):
        layers.append([O.bodies.append(utils.sphere((i * step, j * step, k * step), r,
                                                    material=mat))
                       for i in range(n_side) for j in range(n_side)])
    ig2, ip2, law2 = physics.contact_functors(p, mat, target)
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=0.2 * r),
                 InteractionLoop(ig2, ip2, law2), NewtonIntegrator(damping=0.0)]
    O.dt = contact.time_step(p, 0.5 * p["d_min"])
    return layers


def cpu_per_step(p, steps, checks):
    """CPU seconds per step over ``checks`` deposit checks of ``steps`` steps."""
    physics.run_check(p, steps)  # contacts made, caps set
    start = time.process_time()
    for _ in range(checks):
        physics.run_check(p, steps)
    return (time.process_time() - start) / (checks * steps)


def main():
    out, n_side, checks = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    fractions = [float(f) for f in sys.argv[4:]]
    p = schema.resolve({})
    steps = contact.check_steps(p, 0.5 * p["d_min"])
    shrink = BURIED_RADIUS_FRACTION
    rows = []
    cases = [(0.0, "dynamic")] + [(f, m) for f in fractions for m in ("frozen", "buried")]
    for fraction, mode in cases:
        layers = build(p, n_side)
        chosen = [i for layer in layers[:int(round(fraction * n_side))] for i in layer]
        for i in chosen:
            O.bodies[i].dynamic = False
            if mode == "buried":
                O.bodies[i].shape.radius *= shrink
        cost = cpu_per_step(p, steps, checks)
        rows.append({"fraction_of_layers": fraction, "mode": mode,
                     "particles": n_side ** 3, "chosen": len(chosen),
                     "contacts": O.interactions.countReal(), "cpu_s_per_step": cost})
        print("%5.2f %-8s %6d particles, %6d contacts, %.3g ms/step"
              % (fraction, mode, n_side ** 3, rows[-1]["contacts"], 1e3 * cost), flush=True)
    write_json(out, {"steps_per_check": steps, "checks": checks, "rows": rows}, sort_keys=False)


main()
