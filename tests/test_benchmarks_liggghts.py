"""The LIGGGHTS deck writer (benchmarks/liggghts/deck.py): same scene, same numbers as YADE's."""

import math
import os
import shutil
import subprocess

import numpy as np
import pytest

from analysis import surface
from benchmarks.liggghts import deck
from benchmarks.liggghts_compare import EQUAL_PHYSICS, log_warnings
from core import schema
from validation.integrator import beta_for_restitution

# What LIGGGHTS can express the model's way (no twisting resistance, restitution above 0.214).
EXPRESSIBLE = {"twisting_resistance": 0.0, "restitution": 0.3}


@pytest.mark.parametrize("segments", [24, 182])
def test_tube_mesh_vertices_lie_on_the_cylinder(segments):
    tris = np.array(deck.tube_triangles(2e-3, 5e-4, segments))
    assert tris.shape == (2 * segments, 3, 3)
    # exact up to the rounding of cos/sin (a few ulp of the radius)
    assert np.allclose(np.hypot(tris[..., 1], tris[..., 2]), 2e-3, rtol=1e-14, atol=0)
    assert set(np.unique(tris[..., 0])) == {0.0, 5e-4}


@pytest.mark.parametrize("length, width, z", [(5e-4, 4e-3, 0.0), (1e-3, 5e-4, 7e-4)])
def test_plate_mesh_is_the_rectangle_of_the_plate(length, width, z):
    tris = np.array(deck.plate_triangles(length, width, z))
    assert tris.shape == (2, 3, 3)
    assert np.all(tris[..., 2] == z)
    assert set(np.unique(tris[..., 0])) == {0.0, length}
    assert set(np.unique(tris[..., 1])) == {-0.5 * width, 0.5 * width}
    # the two triangles tile it: their areas add up to length x width
    areas = 0.5 * np.abs(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])[:, 2])
    assert math.isclose(areas.sum(), length * width, rel_tol=1e-15)


def test_stl_text_has_one_facet_per_triangle_with_unit_normals():
    text = deck.stl(deck.tube_triangles(1e-3, 1e-4, 30))
    normals = np.array([[float(v) for v in line.split()[2:]] for line in text.splitlines()
                        if line.startswith("facet normal")])
    assert len(normals) == 60
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-14)


def test_primes_are_primes_above_the_start():
    assert deck.primes_from(15485863, 3) == [15485863, 15485867, 15485917]


@pytest.mark.parametrize("d_min, d_max", [(30e-6, 60e-6), (10e-6, 200e-6)])
def test_size_classes_are_equally_likely_centres_of_the_uniform_distribution(d_min, d_max):
    p = schema.resolve(dict(EXPRESSIBLE, d_min=d_min, d_max=d_max))
    sizes = np.array(deck.derived(p)["size_class_diameters_m"])
    assert len(sizes) == deck.SIZE_CLASSES
    assert sizes.min() > d_min and sizes.max() < d_max
    # bin centres of a uniform distribution: their mean is its mean exactly (up to rounding)
    assert math.isclose(sizes.mean(), 0.5 * (d_min + d_max), rel_tol=1e-14)


@pytest.mark.parametrize("scene, reach_key, width_key", [("tube", "tube_diameter", "tube_diameter"),
                                                         ("plate", None, "plate_width")])
def test_time_step_and_far_distance_follow_the_yade_scene(scene, reach_key, width_key):
    p = schema.resolve(dict(EXPRESSIBLE, scene=scene, stiffness_scale=0.01, n_particles=300))
    d = deck.derived(p)
    r_min = 0.5 * p["d_min"]
    assert math.isclose(d["dt_s"], p["dt_fraction"] * r_min / math.sqrt(7e8 / p["density"]),
                        rel_tol=1e-15)
    # yade_scripts/deposit.py far_distance: reach + n V / (0.1 w L) + 10 d_max, where the tube's
    # reach and w are its radius, the plate's reach 0 and w its width
    mean_d3 = (p["d_max"] ** 4 - p["d_min"] ** 4) / (4.0 * (p["d_max"] - p["d_min"]))
    volume = 300 * math.pi / 6.0 * mean_d3
    reach = 0.5 * p[reach_key] if reach_key else 0.0
    width = 0.5 * p[width_key] if scene == "tube" else p[width_key]
    expected = reach + volume / (0.1 * width * p["section_length"]) + 10.0 * p["d_max"]
    assert math.isclose(d["far_distance_m"], expected, rel_tol=1e-12)


@pytest.mark.parametrize("scene, below", [("tube", 0.0), ("plate", -6e-5)])
def test_the_domain_ends_where_yade_removes_particles_and_rises_above_any_rebound(scene, below):
    p = schema.resolve(dict(EXPRESSIBLE, scene=scene, inlet_speed=2.0))
    d = deck.derived(p)
    assert d["delete_below_z_m"] == below
    (x0, x1), (y0, y1), (z0, z1) = d["box_m"]
    assert (x0, x1) == (-p["d_max"], p["section_length"] + p["d_max"])
    assert math.isclose(y1, 0.5 * d["inlet_width_m"] + p["d_max"], rel_tol=1e-15) and y0 == -y1
    assert z0 < below
    # no rebound rises above the inlet by more than the inlet speed's height v^2 / 2g
    assert z1 >= d["far_distance_m"] + p["inlet_speed"] ** 2 / (2.0 * p["gravity"])


@pytest.mark.parametrize("restitution", [0.25, 0.3, 0.5, 0.9])
def test_liggghts_dashpot_is_the_models(restitution):
    e_l = deck.liggghts_restitution(schema.resolve({"restitution": restitution}))
    # LIGGGHTS' beta from its e; the model's dashpot 2 beta sqrt(m* kn sqrt(delta)) is LIGGGHTS'
    # 2 sqrt(5/6) beta_L sqrt(m* 1.5 kn sqrt(delta)): beta_L = beta / sqrt(1.25) exactly
    beta_l = -math.log(e_l) / math.sqrt(math.log(e_l) ** 2 + math.pi ** 2)
    assert math.isclose(beta_l * math.sqrt(1.25), beta_for_restitution(restitution),
                        rel_tol=1e-12)


def test_no_damping_is_restitution_one():
    assert deck.liggghts_restitution(schema.resolve({"restitution": 1.0})) == 1.0


@pytest.mark.parametrize("given, words", [
    ({"size_dist": "lognormal"}, ["size_dist=uniform"]),
    ({"inlet_angle_deg": 30.0}, ["inlet_angle_deg=0"]),
    ({"twisting_resistance": 0.2, "restitution": 0.3}, ["twisting_resistance=0.2", "allowed 0"]),
    # the schema's default e = 0.1 needs more damping than LIGGGHTS' hertz can give
    ({"twisting_resistance": 0.0}, ["restitution 0.1", "allowed restitution > 0.214"]),
    ({"twisting_resistance": 0.0, "restitution": None, "beta": 1.0}, ["allowed", "beta < 0.772"]),
])
def test_scenes_the_deck_cannot_express_are_refused_in_one_line(given, words):
    with pytest.raises(schema.ParamError) as err:
        deck.derived(schema.resolve(given))
    assert all(w in str(err.value) for w in words) and "\n" not in str(err.value)


def test_the_deck_uses_the_schema_material_and_no_cohesion_without_adhesion(tmp_path):
    deck.write_deck(str(tmp_path), dict(EXPRESSIBLE, surface_energy=0.0, rolling_resistance=0.0))
    text = (tmp_path / "in.deposit").read_text()
    assert "cohesion" not in text and "rolling_friction" not in text
    assert "youngsModulus peratomtype 70000000000 200000000000" in text
    assert "coefficientFriction peratomtypepair 2 0.4 0.4 0.4 0.4" in text
    for name in ("tube.stl", "face.stl", "deck.json"):
        assert (tmp_path / name).is_file()


def test_the_equal_physics_plate_deck_has_the_models_contact_and_feed(tmp_path):
    deck.write_deck(str(tmp_path), dict(EQUAL_PHYSICS, n_particles=100))
    text = (tmp_path / "in.deposit").read_text()
    lines = text.splitlines()
    # the same contact law between particles and against the plate: no pull, no tangential
    # dashpot, the rolling moment capped (epsd2)
    contact = [line for line in lines if line.startswith(("pair_style", "fix walls"))]
    assert len(contact) == 2
    for line in contact:
        assert "rolling_friction epsd2" in line and line.endswith(
            "limitForce on tangential_damping off")
    assert "fix target all mesh/surface file plate.stl type 2" in lines
    assert (tmp_path / "plate.stl").is_file() and not (tmp_path / "tube.stl").exists()
    assert "fix ins nve_group insert/stream" in text and "nparticles 100 " in text
    e_l = deck.liggghts_restitution(schema.resolve(EQUAL_PHYSICS))
    assert "coefficientRestitution peratomtypepair 2 %.17g" % e_l in text


def test_plate_target_is_one_the_analysis_reads():
    p = schema.resolve(EQUAL_PHYSICS)
    target = deck.target_description(p, deck.derived(p))
    checked = surface.check_target(target)
    assert checked["type"] == "plate"
    assert np.allclose(surface.plate_edges(checked), [[2.5e-4, -2e-3, 0.0], [2.5e-4, 2e-3, 0.0]],
                       rtol=0, atol=1e-18)


def test_log_warnings_are_counted_by_message():
    text = ("WARNING: \n\tThe contact model you specified is not located in any whitelist.\n"
            "x\nWARNING: \n\tThe contact model you specified is not located in any whitelist.\n"
            "WARNING: Lost atoms: original 100 current 99\n")
    assert log_warnings(text) == {
        "The contact model you specified is not located in any whitelist.": 2,
        "Lost atoms: original 100 current 99": 1}


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS is not installed")
@pytest.mark.parametrize("pair", ["target", "particle"])
@pytest.mark.parametrize("restitution", [0.3, 0.6])
def test_liggghts_realises_the_models_restitution(tmp_path, pair, restitution):
    p = schema.resolve(dict(EQUAL_PHYSICS, restitution=restitution))
    d = deck.derived(p)
    r = 0.25 * (p["d_min"] + p["d_max"])
    (tmp_path / "in.impact").write_text(deck.impact_text(p, d, pair, p["inlet_speed"]))
    (tmp_path / "plate.stl").write_text(deck.stl(deck.plate_triangles(6 * r, 6 * r)))
    run = subprocess.run(["liggghts", "-in", "in.impact"], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:]
    vz = [float(v) for v in next(line for line in run.stdout.splitlines()
                                 if line.startswith("VZ")).split()[1:]]
    e = vz[0] / p["inlet_speed"] if pair == "target" else (vz[1] - vz[0]) / p["inlet_speed"]
    # the dashpot is the model's exactly; what is left is LIGGGHTS' time stepping at ~400 steps
    # per contact (measured -0.2 % at e = 0.3), against the 2 % YADE's leapfrog would lose
    # uncorrected (docs/performance.md, "LIGGGHTS 3.8, in a scene both codes model alike")
    assert e == pytest.approx(restitution, rel=5e-3)



def liggghts_at_rest(params, work_dir):
    """Stand-in for liggghts_compare.liggghts_record: a LIGGGHTS run at rest after 30 s of CPU."""
    return {"stop_reason": "rest", "deposited": 1, "fed": 1, "steps": 1, "wall_time_s": 1.0,
            "cpu_time_s": 30.0, "cpu_s_per_deposited": 30.0, "steps_per_cpu_s": 1.0,
            "porosity": None}

def test_compare_seed_hands_the_yade_run_parameters_it_can_name_a_run_from(tmp_path, monkeypatch):
    """compare_seed once passed the benchmark's raw parameters to deposit_record, which names
    its run from the resolved lean and freeze switches: KeyError 'lean', after the LIGGGHTS
    run had taken its five minutes. Both runs are stood in for here; what is checked is the
    hand-over, which needs neither code."""
    from benchmarks import liggghts_compare

    seen = {}

    def fake_deposit(params, work_dir):
        seen.update(params)
        return {"stop_reason": "rest", "steps": 10, "cpu_time_s": 1.0, "deposited": 1,
                "fed": 1, "wall_time_s": 1.0, "cpu_s_per_deposited": 1.0, "porosity": None}

    monkeypatch.setattr(liggghts_compare, "liggghts_record", liggghts_at_rest)
    monkeypatch.setattr(liggghts_compare, "deposit_record", fake_deposit)
    liggghts_compare.compare_seed(dict(EQUAL_PHYSICS, n_particles=5, seed=1), str(tmp_path),
                                  None, 4.0)
    assert seen["lean"] is True and seen["freeze"] is False
    assert seen["max_wall_time"] == 120.0  # 4 x LIGGGHTS' 30 s of CPU


def test_compare_seed_analyses_a_yade_run_stopped_before_rest(tmp_path, monkeypatch):
    """A YADE run stopped at its wall limit is analysed as it was at the stop, from the one
    directory deposit_record made (compare_seed looked for a 'run-' name deposit_record no
    longer makes, and crashed after both runs)."""
    from benchmarks import liggghts_compare

    analysed = []

    def fake_deposit(params, work_dir):
        os.makedirs(os.path.join(work_dir, "lean-seed1"))
        return {"stop_reason": "wall_time_limit", "steps": 10, "cpu_time_s": 1.0,
                "deposited": 1, "fed": 1, "wall_time_s": 1.0, "cpu_s_per_deposited": 1.0,
                "porosity": None}

    monkeypatch.setattr(liggghts_compare, "liggghts_record", liggghts_at_rest)
    monkeypatch.setattr(liggghts_compare, "deposit_record", fake_deposit)
    monkeypatch.setattr(liggghts_compare, "add_statistics",
                        lambda record, run_dir: analysed.append(run_dir) or record)
    result = liggghts_compare.compare_seed(dict(EQUAL_PHYSICS, n_particles=5, seed=1),
                                           str(tmp_path), None, 4.0)
    assert analysed == [os.path.join(str(tmp_path), "yade-seed1", "lean-seed1")]
    assert result["both_at_rest"] is False
