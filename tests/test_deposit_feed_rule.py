"""The lean feed's ``feed_after_landing`` rule: with it, no particle enters while the last one fed
has touched nothing; without it, particles enter behind fliers (the trains the rule removes).

One YADE subprocess (~10 s) runs a small lean plate deposit each way, at a feed rate far above
what the landings allow, with soft contacts (stiffness_scale 0.01: the rule is about the feed,
not the contact law), and records at every insertion how many particles present have never
touched anything (been in contact at a check, or had their velocity turned off their free
parabola's).
"""

import shutil

import pytest

from yade_script import run_deposit_script

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

SCRIPT = r"""
import json, sys
sys.path[:0] = [%(scripts)r, %(repo)r]
from yade import O, utils
import numpy as np
import deposit
from core import schema

out = {}
for rule in (False, True):
    d = deposit.Deposit(schema.resolve({
        "scene": "plate", "n_particles": 25, "seed": 4, "vtk": False, "stiffness_scale": 0.01,
        "feed_rate": 5e7, "feed_after_landing": rule, "max_wall_time": 120.0}))
    touched, untouched_at_insertion, updating, flight = set(), [], [False], {}
    add_sphere, update_domain = d.grains.add, d.upkeep.update

    def watch(pos, vel, rad):
        # a particle has touched something when it is in contact now or its velocity is off
        # its free parabola's (a rebound may fall between two checks); a particle
        # fast-forwarded here (erased, added again under a new id) had touched nothing
        contacts = utils.numIntrsOfEachBody()
        for k, i in enumerate(d.grains.ids):
            if i in touched:
                continue
            t0, v0 = flight[i]
            free = v0 + d.scene.inlet.gravity * (O.time - t0)
            if contacts[i] or np.linalg.norm(vel[k] - free) > 1e-6 * d.scene.inlet.speed:
                touched.add(i)
        updating[0] = True
        try:
            return update_domain(pos, vel, rad)
        finally:
            updating[0] = False

    def insert(pos, vel, radius, ang_vel=(0.0, 0.0, 0.0)):
        if not updating[0]:  # fed, not fast-forwarded
            untouched_at_insertion.append(sum(1 for i in d.grains.ids if i not in touched))
        add_sphere(pos, vel, radius, ang_vel)
        flight[d.grains.ids[-1]] = (O.time, np.asarray(vel, dtype=float))

    d.upkeep.update, d.grains.add = watch, insert
    stop, _, _ = d.run()
    out[str(rule)] = {"stop": stop, "untouched_at_insertion": untouched_at_insertion,
                      "feed_waits": d.counts["feed_waits"], "inserted": d.counts["inserted"]}
json.dump(out, open(sys.argv[1], "w"))
"""


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    return run_deposit_script(tmp_path_factory.mktemp("feed-rule"), "feed_rule", SCRIPT)


def test_with_the_rule_no_particle_enters_while_one_has_touched_nothing(outcome):
    run = outcome["True"]
    assert run["stop"] == "rest"
    assert run["inserted"] >= 25
    assert max(run["untouched_at_insertion"]) == 0
    assert run["feed_waits"] > 0  # the rule held the feed back: the check above was exercised


def test_without_the_rule_particles_enter_behind_fliers(outcome):
    run = outcome["False"]
    assert run["feed_waits"] == 0
    assert max(run["untouched_at_insertion"]) >= 2
