"""Freezing in yade_scripts/deposit.py: nothing may reach a buried particle unseen.

The bug these pin (issue 5): a buried particle (radius shrunk, out of the contact search) was
invisible to the lean scene's flight casts, and its radius came back only after the check in
which a particle reached it, and then not into the collider until its next sort; a particle
fast-forwarded 1.4 radii into one was thrown off at 1500 m/s. One YADE subprocess (a few
seconds) builds the deposit scene (tube, 1 mm, default real stiffness) with one particle B
resting on the tube's windward point, frozen and buried by Freezer.freeze_buried, and one
particle A on the flow line upstream of it, and records what the deposit's own methods do.
"""

import shutil

import pytest

from yade_script import run_deposit_script

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

SCRIPT = r"""
import json, math, sys
sys.path[:0] = [%(scripts)r, %(repo)r]
import numpy as np
from yade import O
import deposit, physics
from scene import SAG_FRACTION
from core import schema

PARAMS = schema.resolve({"scene": "tube", "tube_diameter": 1e-3, "n_particles": 10,
                         "surface_energy": 0.3, "freeze": True, "vtk": False})


def scene(bury=True):
    # B rests on the windward point: its centre a little inside the smooth tube's radius plus
    # its own, so it touches the tube
    d = deposit.Deposit(PARAMS)
    t, flow = d.scene.target, d.scene.inlet.flow
    r_b = d.scene.r_max
    at_b = np.array([0.5 * PARAMS["section_length"], 0.0, 0.0]) - flow * (t["radius"] + 0.999 * r_b)
    d.grains.add(at_b, (0.0, 0.0, 0.0), r_b)
    O.step()  # B's contacts with the tube
    d.freezer.set_frozen(d.grains.ids[0], True)
    if bury:
        d.freezer.freeze_buried(*d.grains.positions())
    return d, at_b, r_b


def add_a(d, at_b, r_b, gap, speed):
    # A on the flow line upstream of B, ``gap`` (m) between the surfaces, flying at B
    r_a, flow = d.scene.r_min, d.scene.inlet.flow
    d.grains.add(at_b - flow * (r_a + r_b + gap), speed * flow, r_a)
    return r_a


def surface_gap(d):
    pos, _, rad = d.grains.positions()
    return float(np.linalg.norm(pos[1] - pos[0]) - rad[0] - rad[1])


out = {}
d, at_b, r_b = scene()
out["buried_alone"] = d.grains.ids[0] in d.freezer.buried
out["shrunk_radius_m"] = O.bodies[d.grains.ids[0]].shape.radius
out["positions_radius_m"] = float(d.grains.positions()[2][0])
out["true_radius_m"] = r_b
out["sag_m"] = SAG_FRACTION * d.scene.r_min
out["travel_m"] = d.freezer.unbury_travel
out["check_flight_m"] = PARAMS["inlet_speed"] * d.chunk_steps * O.dt

# the lean feed's cast of a particle aimed at B from 5 radii upstream
flow, r_a = d.scene.inlet.flow, d.scene.r_min
start = at_b - flow * 5.0 * r_b
centres, _, radii = d.grains.positions()
t = d.scene.safe_flight_time(start, PARAMS["inlet_speed"] * flow, r_a, centres, radii)
p_t = start + PARAMS["inlet_speed"] * flow * t + 0.5 * d.scene.inlet.gravity * t * t
out["cast_gap_to_b_m"] = float(np.linalg.norm(p_t - at_b) - r_a - r_b)

# A set flying at the buried B from a gap within / beyond a check's travel, then one check.
# A enters at rest and the collider sorts it in, so the check itself triggers no sort (A moves
# ~4e-7 m, a tenth of its Verlet distance): B's radius must reach the collider through resort
for name, gap_m in (("within", 0.05 * out["check_flight_m"]), ("beyond", 1.5 * out["travel_m"])):
    d, at_b, r_b = scene()
    add_a(d, at_b, r_b, gap_m, 0.0)
    O.step()
    O.bodies[d.grains.ids[1]].state.vel = tuple(PARAMS["inlet_speed"] * d.scene.inlet.flow)
    d.freezer.unbury_reachable(*d.grains.positions()[::2])
    unburied = d.grains.ids[0] not in d.freezer.buried
    physics.run_check(PARAMS, d.chunk_steps, [d.grains.ids[1]])
    v_a = np.array(O.bodies[d.grains.ids[1]].state.vel)
    out[name] = {"unburied": unburied, "gap_after_m": surface_gap(d),
                 "approach_speed_after": float(v_a @ d.scene.inlet.flow),
                 "speed_after": float(np.linalg.norm(v_a))}

# a frozen B is buried only when no dynamic particle is within a check's travel
for name, fraction in (("bury_near", 0.5), ("bury_far", 2.0)):
    d, at_b, r_b = scene(bury=False)
    add_a(d, at_b, r_b, fraction * d.freezer.unbury_travel, 0.0)
    d.freezer.freeze_buried(*d.grains.positions())
    out[name] = d.grains.ids[0] in d.freezer.buried

# a particle found inside a buried one: the run stops, unless it is a neighbour thawed after
# the last check (resting where both were frozen)
for name, thawed in (("inside_moving", False), ("inside_thawed", True)):
    d, at_b, r_b = scene()
    add_a(d, at_b, r_b, -0.01 * d.scene.r_min, 0.0 if thawed else PARAMS["inlet_speed"])
    if thawed:
        d.freezer.just_thawed = {d.grains.ids[1]}
    try:
        d.freezer.unbury_reachable(*d.grains.positions()[::2])
        out[name] = {"stopped": False, "unburied": d.grains.ids[0] not in d.freezer.buried}
    except deposit.Unstable as exc:
        out[name] = {"stopped": True, "message": str(exc)}
json.dump(out, open(sys.argv[1], "w"))
"""


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    return run_deposit_script(tmp_path_factory.mktemp("deposit-freezing"), "freezing", SCRIPT)


def test_a_buried_particle_is_shrunk_in_yade_but_has_its_true_radius_for_the_casts(outcome):
    assert outcome["buried_alone"]
    assert outcome["shrunk_radius_m"] < 1e-5 * outcome["true_radius_m"]
    assert outcome["positions_radius_m"] == outcome["true_radius_m"]


def test_the_flight_cast_stops_before_the_true_surface_of_a_buried_particle(outcome):
    # parabola_first_hit stops at most 4 sags short, then casts again with a tenth of the sag
    # (tests/test_feed_cast.py): at most 0.4 sags short of the first contact
    assert 0.0 < outcome["cast_gap_to_b_m"] <= 0.4 * outcome["sag_m"]


def test_the_unbury_reach_covers_a_check_of_flight_at_the_speed_limit(outcome):
    # twice the speed limit (1.5 inlet speeds plus gravity's) exceeds the inlet speed 3-fold
    assert outcome["travel_m"] > 3.0 * outcome["check_flight_m"]


def test_a_particle_reaching_a_buried_one_within_a_check_meets_it(outcome):
    hit = outcome["within"]
    assert hit["unburied"]
    # flying at 2 m/s it would have gone on unchanged and ended ~0.95 of a check's flight
    # (4e-7 m) inside B; met, it is stopped or thrown back, and no energy is made
    assert hit["approach_speed_after"] < 1.0
    assert hit["speed_after"] <= 2.0
    assert hit["gap_after_m"] > -0.01 * outcome["true_radius_m"]


def test_a_particle_beyond_a_checks_travel_leaves_the_buried_one_buried_and_cannot_reach_it(
        outcome):
    far = outcome["beyond"]
    assert not far["unburied"]
    assert far["gap_after_m"] > 0.0
    # nothing touched it: only gravity acted (~2e-6 m/s over a check)
    assert far["approach_speed_after"] == pytest.approx(2.0, rel=1e-5)


@pytest.mark.parametrize("case, buried", [("bury_near", False), ("bury_far", True)])
def test_a_frozen_particle_is_buried_only_beyond_a_checks_travel_of_every_dynamic_one(
        outcome, case, buried):
    assert outcome[case] is buried


def test_a_moving_particle_found_inside_a_buried_one_stops_the_run(outcome):
    assert outcome["inside_moving"]["stopped"]
    assert "reached it unseen" in outcome["inside_moving"]["message"]


def test_a_thawed_neighbour_resting_in_contact_unburies_it_without_stopping(outcome):
    assert outcome["inside_thawed"] == {"stopped": False, "unburied": True}
