"""The tube's two surfaces (``tube_surface``): one contact per particle on the smooth cylinder,
doubled contacts on the facet polygon, and Hertz on the cylinder with R* = r R / (r + R).

One YADE subprocess (a few seconds) builds the deposit's tube scene (1 mm tube) for each
surface and sets 48 spheres at random places on the windward half, each overlapping the true
cylinder by 5 % of its radius and clear of the others, runs one step and counts each sphere's
contacts with the target. Then it drops a 100 um sphere on the smooth tube's top at 2 m/s, with
no damping, and records the contact's duration and peak overlap; and asks the run's stability
check about a grain set inside the tube.
"""

import math
import shutil

import pytest

from core import schema
from validation import hertz
from yade_script import run_deposit_script

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

TUBE = {"scene": "tube", "tube_diameter": 1e-3, "n_particles": 10, "vtk": False}
IMPACT = dict(TUBE, tube_surface="cylinder", beta=0.0, surface_energy=0.0, d_min=190e-6,
              d_max=200e-6)
IMPACT_RADIUS_M, IMPACT_SPEED = 100e-6, 2.0

SCRIPT = r"""
import json, math, sys
sys.path[:0] = [%(scripts)r, %(repo)r]
import numpy as np
from yade import O
import deposit
from core import schema

TUBE = %(tube)r
out = {}
rng = np.random.default_rng(7)
for surface in ("cylinder", "facets"):
    d = deposit.Deposit(schema.resolve(dict(TUBE, tube_surface=surface)))
    radius, r, length = d.scene.target["radius"], d.scene.r_min, d.p["section_length"]
    depth = 0.05 * r  # beyond the polygon's largest sag (0.02 r), so a facet is met everywhere
    # 12 angles 12 deg apart on the windward (upper) half, 4 places along the axis: 0.1 mm
    # apart, far more than a diameter; each moved by a random part of a facet's width
    for i in range(12):
        for j in range(4):
            angle = math.radians(-66.0 + 12.0 * i + rng.uniform(0.0, 4.0))
            x = length * (j + 0.5) / 4.0 + rng.uniform(-10e-6, 10e-6)
            reach = radius + r - depth
            d.grains.add((x, reach * math.sin(angle), reach * math.cos(angle)), (0, 0, 0), r)
    O.step()
    targets = set(d.scene.target_ids)
    counts, depths, kno = [], [], []
    for k in d.grains.ids:
        mine = [c for c in O.bodies[k].intrs()
                if c.isReal and (c.id1 in targets or c.id2 in targets)]
        counts.append(len(mine))
        depths += [c.geom.penetrationDepth for c in mine]
        kno += [c.phys.kno for c in mine]
    out[surface] = {"counts": counts, "depth_m": depth, "depths_m": depths, "kno": kno,
                    "radius_m": r, "tube_radius_m": radius}

# elastic normal impact on the smooth tube's top
d = deposit.Deposit(schema.resolve(%(impact)r))
radius, r, speed = d.scene.target["radius"], %(r_impact)r, %(speed)r
O.dt = O.dt / 10.0  # resolve the contact finely: ~1000 steps
centre = (0.5 * d.p["section_length"], 0.0, radius + r + 3.5 * speed * O.dt)
d.grains.add(centre, (0.0, 0.0, -speed), r)
steps_in, peak = 0, 0.0
for step in range(200000):
    O.step()
    pos = O.bodies[d.grains.ids[0]].state.pos
    overlap = radius + r - math.hypot(pos[1], pos[2])
    if overlap > 0:
        steps_in += 1
        peak = max(peak, overlap)
    elif steps_in:
        break
out["impact"] = {"contact_time_s": steps_in * O.dt, "max_overlap_m": peak, "dt_s": O.dt,
                 "mass_kg": O.bodies[d.grains.ids[0]].state.mass,
                 "rebound_speed": O.bodies[d.grains.ids[0]].state.vel[2]}

# the run's stability check on a grain inside the tube, on its windward and its back side
out["inside"] = {}
for surface in ("cylinder", "facets"):
    for side, sign in (("windward", 1.0), ("back", -1.0)):
        d = deposit.Deposit(schema.resolve(dict(TUBE, tube_surface=surface)))
        radius, r = d.scene.target["radius"], d.scene.r_min
        # moved in from just outside the wall, across it, since the last check
        before = np.array([[0.5 * d.p["section_length"], 0.0, sign * (radius + 2 * r)]])
        d.grains.add(before[0], (0.0, 0.0, 0.0), r)
        pos = np.array([[0.5 * d.p["section_length"], 0.0, sign * 0.5 * radius]])
        try:
            deposit.check_stable(d.scene, d.grains.ids, pos, np.array([r]), np.zeros((1, 3)),
                                 before, d.speed_limit)
            out["inside"][surface + " " + side] = None
        except deposit.Unstable as exc:
            out["inside"][surface + " " + side] = str(exc)
json.dump(out, open(sys.argv[1], "w"))
"""


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    return run_deposit_script(tmp_path_factory.mktemp("tube-surface"), "tube_surface", SCRIPT,
                              tube=TUBE, impact=IMPACT, r_impact=IMPACT_RADIUS_M,
                              speed=IMPACT_SPEED)


def effective_modulus():
    p = schema.resolve(IMPACT)
    return hertz.effective_modulus(p["young"] * p["stiffness_scale"], p["poisson"],
                                   p["target_young"] * p["stiffness_scale"], p["target_poisson"])


def test_every_particle_on_the_cylinder_has_one_contact_of_its_true_overlap(outcome):
    cyl = outcome["cylinder"]
    assert cyl["counts"] == [1] * 48
    # the geometry is exact: the overlap is the one the spheres were placed with (to rounding
    # of positions ~1e-3 m at 1e-16 relative)
    for depth in cyl["depths_m"]:
        assert depth == pytest.approx(cyl["depth_m"], rel=1e-6, abs=0.0)
    r, big_r = cyl["radius_m"], cyl["tube_radius_m"]
    expected = hertz.normal_stiffness(effective_modulus(), r * big_r / (r + big_r))
    for kno in cyl["kno"]:
        assert kno == pytest.approx(expected, rel=1e-12)


def test_facets_double_some_contacts(outcome):
    # the artifact the cylinder removes: a sphere near a rectangle's diagonal or a ridge meets
    # two or three triangles (measured: 17 of the 48 here with two, 4 with three)
    counts = outcome["facets"]["counts"]
    assert min(counts) == 1
    assert sum(c > 1 for c in counts) >= 5


def test_a_grain_inside_the_cylinder_stops_the_run_on_either_side(outcome):
    inside = outcome["inside"]
    for side in ("windward", "back"):
        assert "passed through the target wall" in inside["cylinder " + side]
    # the lean facet tube is only its windward sector: behind it a grain has fallen past the
    # sector's open back, not through a wall
    assert "passed through the target wall" in inside["facets windward"]
    assert inside["facets back"] is None


def test_an_impact_on_the_cylinder_is_hertz_with_the_tube_radius(outcome):
    imp = outcome["impact"]
    big_r, r = 0.5 * TUBE["tube_diameter"], IMPACT_RADIUS_M
    e_star = effective_modulus()
    cylinder = hertz.impact(IMPACT_SPEED, e_star, r * big_r / (r + big_r), imp["mass_kg"])
    flat = hertz.impact(IMPACT_SPEED, e_star, r, imp["mass_kg"])
    # ~1500 steps in contact: steps count the time to +-1 step (7e-4); the peak overlap is
    # sampled within a step of the top, where it changes by ~(dt/t_c)^2 (measured 8e-7)
    assert imp["contact_time_s"] == pytest.approx(cylinder["contact_time"], rel=1.5e-3, abs=0.0)
    assert imp["max_overlap_m"] == pytest.approx(cylinder["max_overlap"], rel=1e-5, abs=0.0)
    # the flat R* = r is 3.7 % away in time at r/R = 0.2: the test tells the two apart
    assert abs(flat["contact_time"] / cylinder["contact_time"] - 1.0) > 0.03
    # elastic: the leapfrog returns the energy (measured 3e-9)
    assert imp["rebound_speed"] == pytest.approx(IMPACT_SPEED, rel=1e-6)
