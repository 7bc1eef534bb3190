"""The lean scene's one-go reach test (Scene.within_reach) against the flight cast it stands in
for: a free particle it flags must be one whose safe flight time is 0, else the upkeep would
skip a flight the cast would have fast-forwarded or removed.

One YADE subprocess (a few seconds) builds a plate scene and a tube scene at the defaults, puts a
few resting spheres on each, and sets free particles near them (random heights within two
diameters of the target, random velocities); it records, for each, the one-go answer and
``safe_flight_time``'s.
"""

import shutil

import pytest

from yade_script import run_deposit_script

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

SCRIPT = r"""
import json, sys
sys.path[:0] = [%(scripts)r, %(repo)r]
import numpy as np
import deposit
from scene import SAG_FRACTION
from core import schema

rng = np.random.default_rng(3)
out = {}
for scene in ("plate", "tube"):
    d = deposit.Deposit(schema.resolve({"scene": scene, "n_particles": 10, "vtk": False}))
    flow, r = d.scene.inlet.flow, d.scene.r_min
    x, cross = np.array([1.0, 0.0, 0.0]), d.scene.inlet.cross
    front = 0.5 * d.p["section_length"] * x - flow * d.scene.target_front
    sag = SAG_FRACTION * r
    # free particles on an 8 x 8 grid 2.5 r apart (clear of each other) at random heights of
    # r to 4 r above the target's front, resting spheres between four of them; then one
    # chattering on the target, one on a resting sphere, one far from everything
    grid = [(i - 3.5) * 2.5 * r * x + (j - 3.5) * 2.5 * r * cross
            for i in range(8) for j in range(8)]
    resting = [front + g + 1.25 * r * (x + cross) - flow * r for g in grid[::9]]
    free = [front + g - flow * rng.uniform(r, 4 * r) for g in grid]
    free += [front + 12 * r * x - flow * (r + 0.5 * sag)]
    free += [resting[0] - flow * (2 * r + 0.5 * sag)]
    free += [front - flow * 30 * r]
    pos = np.array(resting + free)
    rad = np.full(len(pos), r)
    vel = rng.normal(0.0, 0.5, size=pos.shape)
    idx = np.arange(len(resting), len(pos))
    near = d.scene.within_reach(idx, pos, rad)
    cast = []
    for k in idx:
        others = np.ones(len(pos), dtype=bool)
        others[k] = False
        cast.append(d.scene.safe_flight_time(pos[k], vel[k], rad[k], pos[others], rad[others]))
    out[scene] = {"near": near.tolist(), "cast_s": cast}
json.dump(out, open(sys.argv[1], "w"))
"""


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    return run_deposit_script(tmp_path_factory.mktemp("deposit-reach"), "reach", SCRIPT)


@pytest.mark.parametrize("scene", ["plate", "tube"])
def test_a_particle_flagged_within_reach_is_one_whose_cast_gives_zero(outcome, scene):
    near, cast = outcome[scene]["near"], outcome[scene]["cast_s"]
    assert [t for n, t in zip(near, cast) if n and t != 0.0] == []
    # the sample holds both kinds, so the check above is not vacuous
    assert 5 < sum(near) < len(near) - 5


@pytest.mark.parametrize("scene", ["plate", "tube"])
def test_chattering_particles_are_flagged_and_a_far_one_is_not(outcome, scene):
    near = outcome[scene]["near"]
    assert near[-3] and near[-2]  # half a sag off the target, off a resting sphere
    assert not near[-1]
