"""The thick-deposit stiffness comparison (benchmarks/stiffness_thick.py): paired differences
from stiffness 1 with their Student-t intervals, the per-seed CPU ratios, and the choice of the
softest scale within every target. Pure arithmetic on records, no YADE."""

import json
import math

import pytest

from benchmarks.check_length import merged
from benchmarks.stiffness_thick import (KEYS, REFERENCE, SCALES, SCENES, choose, compare,
                                        scene_name)

# Student's t quantile t(0.975, 2) (tables: 4.302653), for three seeds.
T_975_2 = 4.302653


def record(seed, cpu, **values):
    rec = {"seed": seed, "cpu_time_s": cpu}
    rec.update({k: None for k in KEYS})
    rec.update(values)
    return rec


def runs_from(porosity_by_scale, cpu_by_scale, coordination=None):
    """{scene: [record per seed]} from per-scale lists over seeds 1, 2, 3."""
    return {scene_name(s): [record(i + 1, cpu, porosity=p, coordination_number=(
        coordination or {}).get(s, [2.5] * 3)[i])
        for i, (p, cpu) in enumerate(zip(porosity_by_scale[s], cpu_by_scale[s]))]
        for s in SCALES}


def test_paired_interval_is_student_t_over_the_seed_differences():
    # Differences from stiffness 1 at 0.1: +0.002, +0.004, +0.006: mean 0.004, sd 0.002.
    runs = runs_from({1.0: [0.70, 0.68, 0.72], 0.1: [0.702, 0.684, 0.726],
                      0.01: [0.70, 0.68, 0.72]},
                     {1.0: [100.0] * 3, 0.1: [50.0] * 3, 0.01: [10.0] * 3})
    d = compare(runs)[scene_name(0.1)]["minus_reference"]["porosity"]
    half = T_975_2 * 0.002 / math.sqrt(3)
    assert d["n"] == 3
    assert d["mean"] == pytest.approx(0.004, abs=1e-15)
    assert d["ci_half"] == pytest.approx(half, rel=1e-6)
    assert (d["lo"], d["hi"]) == pytest.approx((0.004 - half, 0.004 + half), rel=1e-6)
    assert d["verdict"] == "within"            # -0.001 .. +0.009 inside +-0.01


def test_a_seed_missing_a_value_on_either_side_drops_out_of_that_pair_only():
    runs = runs_from({1.0: [0.70, None, 0.72], 0.1: [0.71, 0.69, 0.73], 0.01: [0.70, 0.68, 0.72]},
                     {1.0: [100.0] * 3, 0.1: [50.0] * 3, 0.01: [10.0] * 3})
    entry = compare(runs)[scene_name(0.1)]["minus_reference"]
    assert entry["porosity"]["n"] == 2
    assert entry["coordination_number"]["n"] == 3
    assert entry["fd_pore_contour"] == {"mean": None, "sd": None, "n": 0, "ci_half": None,
                                        "verdict": "not measured", "lo": None, "hi": None}


def test_cpu_ratio_is_per_seed_reference_over_softer_and_its_geometric_mean():
    runs = runs_from({s: [0.7] * 3 for s in SCALES},
                     {1.0: [100.0, 200.0, 400.0], 0.1: [50.0, 50.0, 50.0],
                      0.01: [10.0, 20.0, 40.0]})
    ratio = compare(runs)[scene_name(0.1)]["cpu_ratio"]
    assert ratio["per_seed"] == [2.0, 4.0, 8.0]
    assert ratio["geometric_mean"] == pytest.approx(4.0, rel=1e-12)
    assert compare(runs)[scene_name(0.01)]["cpu_ratio"]["per_seed"] == [10.0, 10.0, 10.0]


def test_choice_is_the_softest_scale_within_every_measured_target():
    cpu = {1.0: [100.0] * 3, 0.1: [50.0] * 3, 0.01: [10.0] * 3}
    # 0.01's porosity is off by 0.03 in every seed (outside); 0.1's by +-0.001 (within).
    runs = runs_from({1.0: [0.70, 0.68, 0.72], 0.1: [0.701, 0.679, 0.720],
                      0.01: [0.73, 0.71, 0.75]}, cpu)
    choice = choose(compare(runs), SCALES)
    assert choice["scale"] == 0.1
    assert choice["blocking"] == {0.1: {}, 0.01: {"porosity": "outside"}}
    # Dimensions measured at no scale judge nothing and are named.
    assert choice["unmeasured"] == ["fd_pore_contour", "fd_surface_profile",
                                    "fd_surface_profile_higuchi"]
    # With 0.01 as close as 0.1, 0.01 is chosen.
    runs = runs_from({1.0: [0.70, 0.68, 0.72], 0.1: [0.701, 0.679, 0.720],
                      0.01: [0.701, 0.679, 0.720]}, cpu)
    assert choose(compare(runs), SCALES)["scale"] == 0.01


def test_an_undecided_interval_blocks_and_none_qualifying_keeps_stiffness_1():
    cpu = {1.0: [100.0] * 3, 0.1: [50.0] * 3, 0.01: [10.0] * 3}
    # Coordination differences +0.0, +0.1, +0.2 at both scales: mean 0.1, interval straddles.
    z = {1.0: [2.5, 2.5, 2.5], 0.1: [2.5, 2.6, 2.7], 0.01: [2.5, 2.6, 2.7]}
    runs = runs_from({s: [0.7] * 3 for s in SCALES}, cpu, coordination=z)
    choice = choose(compare(runs), SCALES)
    assert choice["scale"] == 1.0 == max(SCALES)
    assert choice["blocking"][0.1] == {"coordination_number": "undecided"}
    assert REFERENCE == scene_name(1.0)



def result_file(tmp_path, seeds, command, **change):
    """A result of stiffness_thick.py with runs of ``seeds``, written to a file."""
    result = {"command": command, "date": "d", "machine": "m", "base_params": {"a": 1},
              "scales": list(SCALES), "scenes": SCENES, "reference": REFERENCE,
              "runs": {scene_name(s): [dict(record(i, 1.0, porosity=0.7), steps=10,
                                            cpu_s_per_deposited=0.1, wall_s_per_deposited=0.1)
                                       for i in seeds] for s in SCALES}}
    result.update(change)
    path = tmp_path / ("%s.json" % command)
    path.write_text(json.dumps(result))
    return str(path)


def test_merging_results_pools_disjoint_seeds_in_seed_order_and_refuses_repeats(tmp_path):
    # stiffness_thick.py --merge is check_length.merged on this benchmark's results.
    pooled = merged([result_file(tmp_path, [4, 5], "b"), result_file(tmp_path, [1, 2, 3], "a")])
    assert [r["seed"] for r in pooled["runs"][scene_name(0.01)]] == [1, 2, 3, 4, 5]
    assert pooled["command"] == ["b", "a"]
    with pytest.raises(SystemExit, match="a seed is in more than one result"):
        merged([result_file(tmp_path, [1, 2], "c"), result_file(tmp_path, [2, 3], "d")])
    with pytest.raises(SystemExit, match="other parameters"):
        merged([result_file(tmp_path, [1], "e"),
                result_file(tmp_path, [7], "f", base_params={"a": 2})])
