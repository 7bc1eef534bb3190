"""DEM deposits in YADE: where they lie, overlaps at rest, reproducibility, refused input.

Each deposit here is a real YADE run of a few dozen particles (seconds); the fixtures run each
configuration once per session and the tests read its files.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from core import yadelaunch
from fouling import cli
from core.rundeposit import run_deposit

SMALL = {"n_particles": 40, "max_wall_time": 300.0}
# The tube settles slowly (adhesive particles creep on the curved wall at a few per cent of the
# inlet speed): it runs with contacts softened 100x and the benchmarks' rest bound, which leave
# the geometry tested here unchanged. At the schema's bound (1e-4) the creep kept this 40-particle
# tube from resting for 3 ms to over 14 ms of simulated time, by seed (seeds 1-4, session 9).
SOFT_TUBE = {"scene": "tube", "stiffness_scale": 0.01, "rest_ke_fraction": 1e-3}


def read_packing(run_dir):
    data = np.loadtxt(os.path.join(run_dir, "packing.csv"), delimiter=",", skiprows=1)
    return data[:, 1:4], data[:, 4]


def max_pair_overlap(centres, radii):
    """Largest (r_i + r_j - |c_i - c_j|) / min(r_i, r_j) over all pairs (brute force)."""
    d = np.linalg.norm(centres[:, None, :] - centres[None, :, :], axis=2)
    overlap = (radii[:, None] + radii[None, :] - d) / np.minimum(radii[:, None], radii[None, :])
    np.fill_diagonal(overlap, -np.inf)
    return float(overlap.max())


@pytest.fixture(scope="session")
def deposits(tmp_path_factory):
    base = tmp_path_factory.mktemp("deposits")
    runs = {}
    for name, extra in [("tube", dict(SOFT_TUBE, seed=1)),
                        ("plate", {"scene": "plate", "seed": 1}),
                        ("plate_again", {"scene": "plate", "seed": 1}),
                        ("plate_seed2", {"scene": "plate", "seed": 2})]:
        out = str(base / name)
        runs[name] = (out, run_deposit(dict(SMALL, **extra), out))
    return runs


@pytest.mark.parametrize("name", ["tube", "plate"])
def test_deposit_completes_at_rest_with_every_file(deposits, name):
    out, scene = deposits[name]
    assert scene["complete"] and scene["stop_reason"] == "rest"
    assert scene["counts"]["deposited"] == SMALL["n_particles"]
    for f in ("packing.csv", "scene.json", "deposit.vtk", "target.vtk", "yade.log"):
        assert os.path.getsize(os.path.join(out, f)) > 0
    assert 0.0 < scene["capture_efficiency"] <= 1.0
    with open(os.path.join(out, "packing.csv")) as f:
        assert f.readline().strip() == "id,x,y,z,r"


def test_tube_deposit_lies_on_the_windward_side(deposits):
    out, scene = deposits["tube"]
    centres, radii = read_packing(out)
    radius = scene["target"]["radius"]
    axis_distance = np.hypot(centres[:, 1], centres[:, 2])
    # Nothing inside the wall: centres at least one radius out, less the facet chord sag
    # (2% of r_min) and a Hertz overlap (< 5% of r at rest on the soft tube).
    assert np.all(axis_distance >= radius + 0.93 * radii)
    # The flow comes from +z: every particle rests on the upper (windward) half.
    assert np.all(centres[:, 2] > 0.0)
    assert np.all((centres[:, 0] > -radii) & (centres[:, 0] < scene["params"]["section_length"]
                                               + radii))


def test_plate_deposit_lies_on_the_face(deposits):
    out, scene = deposits["plate"]
    centres, radii = read_packing(out)
    assert np.all(centres[:, 2] >= 0.99 * radii)  # above the face, less a Hertz overlap
    half_width = 0.5 * scene["params"]["plate_width"]
    assert np.all(np.abs(centres[:, 1]) < half_width + radii)


@pytest.mark.parametrize("name", ["tube", "plate"])
def test_overlaps_at_rest_are_small_against_the_radii(deposits, name):
    out, scene = deposits[name]
    centres, radii = read_packing(out)
    # At rest a contact holds gravity and the DMT pull-off only: Hertz overlaps of ~1e-3 r at
    # full stiffness, and (100x softer) ^(2/3) = 21.5x that on the soft tube.
    limit = 0.01 if scene["params"]["stiffness_scale"] == 1.0 else 0.05
    assert max_pair_overlap(centres, radii) < limit
    assert scene["contacts"]["max_overlap_over_radius"] < limit


def test_same_seed_gives_a_byte_identical_packing(deposits):
    with open(os.path.join(deposits["plate"][0], "packing.csv"), "rb") as a, \
            open(os.path.join(deposits["plate_again"][0], "packing.csv"), "rb") as b:
        assert a.read() == b.read()


def test_another_seed_gives_another_packing(deposits):
    a, _ = read_packing(deposits["plate"][0])
    b, _ = read_packing(deposits["plate_seed2"][0])
    assert a.shape != b.shape or not np.array_equal(a, b)


@pytest.mark.parametrize("argv, message", [
    (["--set", "no_such=1"], "unknown parameter 'no_such'"),
    (["--set", "d_min=-1e-5"], "d_min="),
    (["--set", "d_min=0"], "d_min="),
    (["--set", "d_min=1e-4", "--set", "d_max=5e-5"], "d_min must not exceed d_max"),
    (["--set", "dt_fraction=1"], "dt_fraction="),
    (["--set", "dt_fraction=1.5"], "dt_fraction="),
    (["--set", "restitution=0.3", "--set", "beta=0.2"], "both given"),
    (["--set", "scene=pipe"], "scene="),
    (["--set", "n_particles"], "expected NAME=VALUE"),
    # outside the measured stable region (core.stability): refused before YADE starts
    (["--set", "dt_fraction=0.95", "--set", "restitution=0.01"], "dt_fraction=0.95 is too large"),
    (["--set", "stiffness_scale=0.001", "--set", "inlet_speed=100"], "overlaps"),
])
def test_bad_parameters_are_refused_and_nothing_is_written(tmp_path, capsys, argv, message):
    out = tmp_path / "run"
    code = cli.main(["deposit", "--out", str(out)] + argv)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_a_non_empty_output_directory_is_refused(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert cli.main(["deposit", "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert sorted(os.listdir(out)) == ["keep.txt"]


def test_yade_batch_runs_the_script_on_a_table_row(tmp_path):
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    table = tmp_path / "tiny.table"
    table.write_text("description scene n_particles seed\n'one' 'plate' 5 3\n")
    subprocess.run(["yade-batch", "-j", "1", "--log", str(tmp_path / "@.log"), str(table),
                    os.path.join(repo, "yade_scripts", "deposit.py")],
                   cwd=tmp_path, check=True, capture_output=True, timeout=600)
    # yade-batch exits 0 even when a job fails: success is read from the job's own files.
    with open(tmp_path / "runs" / "tiny" / "one" / "scene.json") as f:
        scene = json.load(f)
    assert scene["stop_reason"] == "rest" and scene["params"]["n_particles"] == 5
    assert scene["params"]["scene"] == "plate" and scene["seed"] == 3


def test_the_cli_reports_an_incomplete_run_with_exit_code_3(tmp_path):
    out = tmp_path / "run"
    # Ten fed particles cannot make 40 deposited: the feed limit stops the run.
    proc = subprocess.run([sys.executable, "-m", "fouling.cli", "deposit", "--out", str(out),
                           "--set", "n_particles=40", "--set", "max_feed_factor=1.0",
                           "--set", "restitution=0.9", "--set", "surface_energy=0"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 3, proc.stderr
    assert "stopped at feed_limit" in proc.stderr
    with open(out / "scene.json") as f:
        scene = json.load(f)
    assert scene["complete"] is False and scene["stop_reason"] == "feed_limit"


# Run inside YADE: a small lean deposit whose every check compares the cached
# bookkeeping (Grains.positions() from the States kept at insertion, contacts from one
# utils.numIntrsOfEachBody call) with YADE's bodies read one by one, as the code did before.
BOOKKEEPING_SCRIPT = r"""
import json, sys
sys.path[:0] = [%(scripts)r, %(repo)r]
import numpy as np
from yade import O, utils
import deposit
from core import schema

seen = {"checks": 0, "position_mismatches": 0, "contact_mismatches": 0}
d = deposit.Deposit(schema.resolve(json.loads(sys.argv[2])))
update = d.upkeep.update


def compared(pos, vel, rad):
    cached = d.grains.positions()
    bodies = [O.bodies[i] for i in d.grains.ids]
    direct = (np.array([tuple(b.state.pos) for b in bodies]).reshape(-1, 3),
              np.array([tuple(b.state.vel) for b in bodies]).reshape(-1, 3),
              np.array([b.shape.radius for b in bodies]))
    seen["position_mismatches"] += sum(not np.array_equal(a, b) for a, b in zip(cached, direct))
    counts = utils.numIntrsOfEachBody()
    seen["contact_mismatches"] += sum(bool(counts[i]) != any(c.isReal for c in O.bodies[i].intrs())
                                      for i in d.grains.ids)
    seen["checks"] += 1
    return update(pos, vel, rad)


d.upkeep.update = compared
seen["stop"] = d.run()[0]
seen["counts"] = d.counts
json.dump(seen, open(sys.argv[1], "w"))
"""


def test_cached_bookkeeping_matches_yade_through_removals_and_fast_forwards(tmp_path):
    # 20 particles on the default tube, seed 2: rebounds removed and particles fast-forwarded
    # (measured: 8 removed, 5 fast-forwarded, ~4 s)
    params = {"scene": "tube", "n_particles": 20, "seed": 2, "vtk": False, "max_wall_time": 300.0}
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    script, out = tmp_path / "bookkeeping.py", tmp_path / "out.json"
    script.write_text(BOOKKEEPING_SCRIPT % {"scripts": os.path.join(repo, "yade_scripts"),
                                            "repo": repo})
    done = yadelaunch.run(script, [out, json.dumps(params)], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    seen = json.loads(out.read_text())
    assert seen["stop"] == "rest" and seen["checks"] > 10
    # the cache must have lived through bodies erased and re-added (fast-forward) and removed
    assert seen["counts"]["fast_forwarded"] > 0
    assert seen["counts"]["removed_rebound"] + seen["counts"]["removed_missed"] > 0
    assert seen["position_mismatches"] == 0 and seen["contact_mismatches"] == 0
