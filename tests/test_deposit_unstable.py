"""A run's check for a grain through the target wall, and what a run stopped by a check keeps.

The check must call a grain through the wall only if its centre crossed the wall where one is
built: not one that went round the plate's rim and under it, nor one that came into the facet
tube through its open end (each was once called unstable).
"""

import math

import pytest

from tests.yade_script import run_deposit_script

SPEED = 2.5  # m/s: below the check's speed limit (1.5 inlet speeds of 2 m/s and more)
# Each grain flies free (its clearance from the rim or the wall's edges is more than its
# radius) or through a target whose contacts are switched off (mask 0), as a blown-up contact
# would let it through; lean=False where nothing but YADE may move it (no flight casts).
SCRIPT = r"""
import json, math, sys
sys.path[:0] = [%(scripts)r, %(repo)r]
import numpy as np
from yade import O
import deposit
from fouling import schema

SPEED = %(speed)r
out = {}


def fly(name, params, start, direction, sim_time, through):
    d = deposit.Deposit(schema.resolve(dict(params, n_particles=1, vtk=False,
                                            max_sim_time=sim_time)))
    if through:
        for i in d.target_ids:
            O.bodies[i].mask = 0
    r = d.r_min
    start = np.array(start(r, d.target), dtype=float)
    unit = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    d.add_sphere(start, SPEED * unit, r)
    try:
        d.run()
        found = None
    except deposit.Unstable as exc:
        found = {"message": str(exc), "body_ids": exc.body_ids}
    # the grain's body now (a flight cast of the lean scene replaces it by a new one)
    body = d.ids[0] if d.ids else None
    pos = None if body is None else O.bodies[body].state.pos
    vel = None if body is None else O.bodies[body].state.vel
    out[name] = {"unstable": found, "r": r, "start": start.tolist(), "unit": unit.tolist(),
                 "pos": None if pos is None else [pos[0], pos[1], pos[2]], "body": body,
                 "speed": None if vel is None else vel.norm(),
                 "check_s": d.chunk_steps * O.dt, "target": d.target}


plate = {"scene": "plate", "lean": False}
# past the rim 1.6 r from it (clearance 1.13 r), down and inwards at 45 deg: after 42 us the
# centre is 3.5 r below the plate and 1.9 r inside its footprint
fly("plate_rim", plate, lambda r, t: (t["point"][0], t["y_range"][1] + 3.1 * r, 1.5 * r),
    (0.0, -1.0, -1.0), 42e-6, False)
fly("plate_through", plate, lambda r, t: (t["point"][0], 0.0, 2.0 * r), (0.0, 0.0, -1.0),
    42e-6, True)
facets = {"scene": "tube", "tube_surface": "facets", "tube_diameter": 1e-3}
# into the full facet tube's open end, along its axis, halfway between axis and wall
fly("tube_open_end", dict(facets, lean=False), lambda r, t: (-1.5 * r, 0.0, 0.5 * t["radius"]),
    (1.0, 0.0, 0.0), 30e-6, False)
fly("tube_through", dict(facets, lean=True),
    lambda r, t: (0.5 * t["x_range"][1], 0.0, t["radius"] + 2.0 * r), (0.0, 0.0, -1.0),
    42e-6, True)
# into the smooth cylinder's round end, beyond the section (x past its length)
fly("cylinder_end", {"scene": "tube", "tube_diameter": 1e-3, "lean": False},
    lambda r, t: (t["x_range"][1] + 0.5 * r, 0.0, t["radius"] + 2.0 * r), (0.0, 0.0, -1.0),
    42e-6, True)
json.dump(out, open(sys.argv[1], "w"))
"""


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    return run_deposit_script(tmp_path_factory.mktemp("unstable"), "unstable", SCRIPT,
                              speed=SPEED)


def plate_frame(case):
    """Centre's height above the plate (m) and its distance inside the footprint's edge
    across the flow (m; negative outside)."""
    t = case["target"]
    return case["pos"][2] - t["point"][2], t["y_range"][1] - abs(case["pos"][1])


def assert_caught_at_the_next_check(case, past_m):
    """The run stopped as through the wall, naming the grain, at the first check after its
    centre crossed the wall: now ``past_m`` (m) beyond it, at most one check's travel."""
    found = case["unstable"]
    assert found is not None and "passed through the target wall" in found["message"]
    assert found["body_ids"] == [case["body"]]
    # a check's travel: below the speed now (which gravity has only increased) times the
    # check's duration; 1e-9 for rounding
    assert 0.0 < past_m <= case["speed"] * case["check_s"] * (1.0 + 1e-9)


def test_a_grain_round_the_plate_rim_and_under_it_is_not_through_the_plate(flights):
    case = flights["plate_rim"]
    r = case["r"]
    height, inside = plate_frame(case)
    assert case["unstable"] is None
    # where the old test (centre below by more than r, within the footprint, even the footprint
    # less a radius) called it through the wall
    assert height < -r and inside > r


def test_a_grain_through_the_plate_stops_the_run(flights):
    case = flights["plate_through"]
    assert_caught_at_the_next_check(case, -plate_frame(case)[0])


def test_a_grain_in_through_the_facet_tubes_open_end_is_not_through_the_wall(flights):
    case = flights["tube_open_end"]
    r, radius = case["r"], case["target"]["radius"]
    assert case["unstable"] is None
    # inside the section and the wall's circle by more than r: where the old test fired
    assert case["pos"][0] > r and math.hypot(case["pos"][1], case["pos"][2]) < radius - r


def test_a_grain_through_the_lean_facet_sector_stops_the_run(flights):
    case = flights["tube_through"]
    t = case["target"]
    # the facets' planes lie R cos(half a segment's angle) from the axis
    wall = t["radius"] * math.cos((t["sector_rad"][1] - t["sector_rad"][0]) / t["facets"])
    assert_caught_at_the_next_check(case, wall - math.hypot(*case["pos"][1:]))


def test_a_grain_deep_in_the_cylinders_round_end_stops_the_run(flights):
    case = flights["cylinder_end"]
    t = case["target"]
    # beyond the section, inside the round end deeper than its radius: the old test ignored it
    end = (t["x_range"][1], 0.0, 0.0)
    assert case["pos"][0] > t["x_range"][1]
    assert_caught_at_the_next_check(case, t["radius"] - case["r"] - math.dist(case["pos"], end))

