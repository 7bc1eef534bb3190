"""deposit.py's paths pinned to their bytes: the same seed gives the same files, whatever the code's
layout.

Each case is a short deposit (seconds) through one path of the scene: the straightforward feed
(lean=false), freezing and burying, the facet tube, rebounds without adhesion (removals and
flights fast-forwarded), and a run stopped as unstable (its failed folder). Each pins the sha256
of its particle file (packing.csv, or last_state.csv of the failed run) and of its scene.json
less the wall time, the one field that is not a function of the parameters. Contacts are softened
100x where that shortens the run (fewer, longer steps); --threads 1 fixes the order of YADE's
force sums. The hashes were measured on YADE 2023.02a, x86-64: a change is a change of the
deposits' results (or of the machine's floating point), to be explained.
"""

import hashlib
import json
import shutil

import pytest

from core import yadelaunch
from tests.yade_script import REPO

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

SOFT = {"stiffness_scale": 0.01, "vtk": False}
# name: the run's parameters and its particle file
CASES = {
    "straightforward_plate": (dict(SOFT, scene="plate", lean=False, n_particles=20,
                                   max_sim_time=1e-3), "packing.csv"),
    # a 0.2 mm square plate: 120 grains pile up more than 3 d_max deep in its columns
    "frozen_plate": (dict(SOFT, scene="plate", plate_width=2e-4, section_length=2e-4,
                          freeze=True, n_particles=120, max_sim_time=5e-3), "packing.csv"),
    "facet_tube": ({"scene": "tube", "tube_surface": "facets", "n_particles": 20,
                    "max_sim_time": 1e-3, "vtk": False}, "packing.csv"),
    # without adhesion most grains rebound off the tube and leave: it runs to the feed limit
    "rebounding_tube": (dict(SOFT, scene="tube", surface_energy=0.0, n_particles=20,
                             max_feed_factor=10.0), "packing.csv"),
    # tests/test_deposit_unstable.py's snapping grain: unstable within microseconds
    "unstable_plate": ({"scene": "plate", "n_particles": 5, "gravity": 0.0, "inlet_speed": 0.01,
                        "surface_energy": 10.0, "plate_width": 2e-4, "section_length": 2e-4,
                        "vtk": False}, "last_state.csv"),
}
# name: sha256 of the particle file, of scene.json less wall_time_s
SHA256 = {
    "straightforward_plate": ("8aba741f221887c27e95f579f46d28c7e2c048f886e84458474c1660e3649dc2",
                              "c80c641d84c17a1eb07b6be086fb25e5979cf000efb0807080e1dea8ca64288e"),
    "frozen_plate": ("20b61fb9e050f58f4a1282caa4d62b29b8c2c985193540efcff25a62e0fae8c8",
                     "a2ec28fcb74e84e63e019903748b50934ad34fcf79b1976432d7cc285b3e8f0f"),
    "facet_tube": ("765989fcdbbe0c909664799270626dbb0e138773f60415212484b073cebab829",
                   "6737fd796154c31500228df7b2177bc100f86360178c0e98bce40f06d8064a84"),
    "rebounding_tube": ("fd18d574d347125198f7c7dbf7a884f5b07f20d52dd61fbc4232e9598aa0ce8c",
                        "56e92e14edd01c696f2631314a66926e50d95006e8d129d49fd8d6abba2cf39d"),
    "unstable_plate": ("e33972b3fe6c6e0c163c6a152b5db16b57902c7de5332c88d77ce860d5fd8ffe",
                       "18a0cf3d9f7dc4d95c912706bc67aedf3dec866d1591e4d77c8bc76daa2925f3"),
}
EXIT_CODES = {"rest": 0, "sim_time_limit": 3, "feed_limit": 3, "unstable": 4}


@pytest.fixture(scope="module", params=sorted(CASES))
def run(request, tmp_path_factory):
    name = request.param
    params = CASES[name][0]
    out = tmp_path_factory.mktemp(name) / "run"
    done = yadelaunch.run(str(REPO / "yade_scripts" / "deposit.py"),
                          ["--out", str(out)] + ["%s=%r" % item for item in params.items()],
                          threads=1, capture_output=True, text=True, timeout=600)
    scene = json.loads((out / "scene.json").read_text())
    assert done.returncode == EXIT_CODES[scene["stop_reason"]], done.stdout[-2000:]
    return name, out, scene


def sha256(data):
    return hashlib.sha256(data).hexdigest()


def test_each_path_gives_the_pinned_bytes(run):
    name, out, scene = run
    del scene["wall_time_s"]
    measured = (sha256((out / CASES[name][1]).read_bytes()),
                sha256(json.dumps(scene, sort_keys=True).encode()))
    assert measured == SHA256[name]


def test_each_case_takes_the_path_it_pins(run):
    name, _, scene = run
    counts, freezing = scene["counts"], scene["freezing"]
    if name == "straightforward_plate":
        # no flight is cast: every grain flies from the inlet plane
        assert counts["fast_forwarded"] == counts["skipped_missing"] == 0 < counts["inserted"]
    elif name == "frozen_plate":
        assert min(freezing[k] for k in ("frozen", "thawed", "buried", "unburied")) > 0
    elif name == "rebounding_tube":
        assert min(counts[k] for k in ("removed_rebound", "removed_missed",
                                       "fast_forwarded")) > 0
    elif name == "unstable_plate":
        assert scene["stop_reason"] == "unstable" and scene["unstable"]["particles"]
    else:
        assert scene["target"]["surface"] == "facets"
