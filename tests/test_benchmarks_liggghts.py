"""The LIGGGHTS deck writer (benchmarks/liggghts/deck.py): same scene, same numbers as YADE's."""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "benchmarks"))
from liggghts import deck  # noqa: E402

from fouling import schema  # noqa: E402


@pytest.mark.parametrize("segments", [24, 182])
def test_tube_mesh_vertices_lie_on_the_cylinder(segments):
    tris = np.array(deck.tube_triangles(2e-3, 5e-4, segments))
    assert tris.shape == (2 * segments, 3, 3)
    # exact up to the rounding of cos/sin (a few ulp of the radius)
    assert np.allclose(np.hypot(tris[..., 1], tris[..., 2]), 2e-3, rtol=1e-14, atol=0)
    assert set(np.unique(tris[..., 0])) == {0.0, 5e-4}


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
    p = schema.resolve({"d_min": d_min, "d_max": d_max})
    sizes = np.array(deck.derived(p)["size_class_diameters_m"])
    assert len(sizes) == deck.SIZE_CLASSES
    assert sizes.min() > d_min and sizes.max() < d_max
    # bin centres of a uniform distribution: their mean is its mean exactly (up to rounding)
    assert math.isclose(sizes.mean(), 0.5 * (d_min + d_max), rel_tol=1e-14)


def test_time_step_and_far_distance_follow_the_yade_scene():
    p = schema.resolve({"stiffness_scale": 0.01, "n_particles": 300})
    d = deck.derived(p)
    r_min = 0.5 * p["d_min"]
    assert math.isclose(d["dt_s"], p["dt_fraction"] * r_min / math.sqrt(7e8 / p["density"]),
                        rel_tol=1e-15)
    assert d["far_distance_m"] > 0.5 * p["tube_diameter"] + 10 * p["d_max"]


@pytest.mark.parametrize("given, word", [({"scene": "plate"}, "scene=tube"),
                                         ({"size_dist": "lognormal"}, "size_dist=uniform"),
                                         ({"inlet_angle_deg": 30.0}, "inlet_angle_deg=0")])
def test_scenes_the_deck_cannot_express_are_refused_in_one_line(given, word):
    with pytest.raises(schema.ParamError) as err:
        deck.derived(schema.resolve(given))
    assert word in str(err.value) and "\n" not in str(err.value)


def test_the_deck_uses_the_schema_material_and_no_cohesion_without_adhesion(tmp_path):
    deck.write_deck(str(tmp_path), {"surface_energy": 0.0, "rolling_resistance": 0.0})
    text = (tmp_path / "in.deposit").read_text()
    assert "cohesion" not in text and "rolling_friction" not in text
    assert "youngsModulus peratomtype 70000000000 200000000000" in text
    assert "coefficientFriction peratomtypepair 2 0.4 0.4 0.4 0.4" in text
    for name in ("tube.stl", "face.stl", "deck.json"):
        assert (tmp_path / name).is_file()
