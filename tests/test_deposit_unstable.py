"""A run's check for a grain through the target wall, and what a run stopped by a check keeps.

The check must call a grain through the wall only if its centre crossed the wall where one is
built: not one that went round the plate's rim and under it, nor one that came into the facet
tube through its open end (each was once called unstable). A run stopped as unstable leaves a
folder that shows why (scene.json, last_state.csv, yade.log), marked as no deposit, which
``fouling analyze`` refuses.
"""

import csv
import json
import math
import os
import subprocess
import sys

import pytest

from tests.yade_script import REPO, run_deposit_script

SPEED = 2.5  # m/s: below the check's speed limit (1.5 inlet speeds of 2 m/s and more)
# Each grain flies free (its clearance from the rim or the wall's edges is more than its
# radius) or through a target whose contacts are switched off (mask 0), as a blown-up contact
# would let it through; lean=False where nothing but YADE may move it (no flight casts).
SCRIPT = r"""
import json, sys
sys.path[:0] = [%(scripts)r, %(repo)r]
import numpy as np
from yade import O
import deposit
from core import schema

SPEED = %(speed)r
out = {}


def fly(name, params, start, direction, sim_time, through):
    d = deposit.Deposit(schema.resolve(dict(params, n_particles=1, vtk=False,
                                            max_sim_time=sim_time)))
    if through:
        for i in d.scene.target_ids:
            O.bodies[i].mask = 0
    r = d.scene.r_min
    start = np.array(start(r, d.scene.target), dtype=float)
    unit = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    d.grains.add(start, SPEED * unit, r)
    try:
        d.run()
        found = None
    except deposit.Unstable as exc:
        found = {"message": str(exc), "body_ids": exc.body_ids}
    # the grain's body now (a flight cast of the lean scene replaces it by a new one)
    body = d.grains.ids[0] if d.grains.ids else None
    pos = None if body is None else O.bodies[body].state.pos
    vel = None if body is None else O.bodies[body].state.vel
    out[name] = {"unstable": found, "r": r, "start": start.tolist(), "unit": unit.tolist(),
                 "pos": None if pos is None else [pos[0], pos[1], pos[2]], "body": body,
                 "speed": None if vel is None else vel.norm(),
                 "check_s": d.chunk_steps * O.dt, "target": d.scene.target}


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


# Adhesion far above what an inlet speed of 1 cm/s allows for (no gravity): the first grain to
# touch the plate snaps onto it at ~0.1 m/s, past the check's speed limit of 1.5 inlet speeds,
# within the first microseconds.
SNAPPING = dict(n_particles=5, gravity=0.0, inlet_speed=0.01, surface_energy=10.0,
                plate_width=2e-4, section_length=2e-4)
FAILING = ["--scene", "plate"] + [arg for name, value in SNAPPING.items()
                                  for arg in ("--set", "%s=%s" % (name, value))]


def fouling(*args):
    return subprocess.run([sys.executable, "-m", "fouling.cli", *args], capture_output=True,
                          text=True, timeout=600, cwd=REPO)


@pytest.fixture(scope="module")
def failed(tmp_path_factory):
    out = tmp_path_factory.mktemp("failed") / "run"
    return out, fouling("deposit", "--out", str(out), *FAILING)


def read_state(path):
    with open(path) as f:
        return {int(row["id"]): row for row in csv.DictReader(f)}


def test_a_run_stopped_as_unstable_says_why_and_where_with_exit_1(failed):
    out, proc = failed
    assert proc.returncode == 1, proc.stderr
    # the progress lines, then one error line
    errors = [ln for ln in proc.stderr.splitlines() if not ln.startswith("[deposit]")]
    assert len(errors) == 1 and errors[0].startswith("fouling deposit: error: ")
    assert "numerically unstable: a particle reached" in errors[0] and str(out) in errors[0]


def test_a_run_stopped_as_unstable_keeps_its_last_state_marked_as_not_a_deposit(failed):
    out, _ = failed
    assert sorted(os.listdir(out)) == ["last_state.csv", "scene.json", "yade.log"]
    # nothing half made beside it: the temporary folders are gone
    assert os.listdir(out.parent) == ["run"]
    with open(out / "scene.json") as f:
        scene = json.load(f)
    assert scene["complete"] is False and scene["stop_reason"] == "unstable"
    unstable = scene["unstable"]
    assert "reached" in unstable["message"] and unstable["time_s"] == scene["sim_time_s"]
    state = read_state(out / "last_state.csv")
    with open(out / "last_state.csv") as f:
        assert f.readline().strip() == "id,x,y,z,r,vx,vy,vz"
    # every particle in the domain at the failing check, the offending one among them, with
    # the same numbers as scene.json gives it (%.17g and JSON both round-trip a double)
    assert len(state) == scene["counts"]["deposited"] >= 1
    assert len(unstable["particles"]) == 1
    grain = unstable["particles"][0]
    row = state[grain["id"]]
    assert [float(row[k]) for k in "xyz"] == grain["position_m"]
    assert [float(row[k]) for k in ("vx", "vy", "vz")] == grain["velocity_m_s"]
    assert float(row["r"]) == grain["radius_m"]
    speed = math.hypot(*grain["velocity_m_s"])
    assert speed > 1.5 * scene["params"]["inlet_speed"]
    assert "deposit.py: error: numerically unstable" in (out / "yade.log").read_text()


def test_analyze_refuses_a_failed_run_in_one_line(failed):
    out, _ = failed
    proc = fouling("analyze", str(out))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "%s is a failed run (unstable: a particle reached" % out in lines[0]
    assert not os.path.exists(out / "analysis.json")


def test_a_study_row_stopped_as_unstable_keeps_its_folder_under_failed(tmp_path):
    from studies.rows import RowTask, execute_row, failed_dir, staging_dir
    for folder in (failed_dir(tmp_path), staging_dir(tmp_path)):  # as the study makes them
        os.makedirs(folder)
    row = execute_row(RowTask(out_dir=str(tmp_path), description="snaps", line=2,
                              params=dict(SNAPPING, scene="plate"), threads=1))
    assert row["status"] == "failed" and "numerically unstable" in row["message"]
    failed = tmp_path / "failed" / "snaps"
    assert str(failed) in row["message"]
    assert sorted(os.listdir(failed)) == ["last_state.csv", "scene.json", "status.json",
                                          "yade.log"]
