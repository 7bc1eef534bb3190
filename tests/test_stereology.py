"""Stereology: exact disk perimeters and shared chords, intercepts, chords, contiguity."""

import math

import numpy as np
import pytest

from analysis.sections import rasterise_disks
from analysis.stereology import disk_boundaries, intercept_stereology, perimeter_stereology


def _exposed_by_sampling(centres, radii, k, samples=40_000):
    """Exposed length of circle k by testing points spread evenly round it."""
    t = (np.arange(samples) + 0.5) * 2 * math.pi / samples
    pts = centres[k] + radii[k] * np.column_stack([np.cos(t), np.sin(t)])
    others = np.delete(np.arange(len(radii)), k)
    dist = np.linalg.norm(pts[:, None, :] - centres[others][None], axis=2)
    return float(np.count_nonzero(np.all(dist >= radii[others], axis=1))) / samples * (
        2 * math.pi * radii[k])


def test_isolated_disk_is_all_exposed():
    exposed, shared = disk_boundaries(np.array([[0.0, 0.0], [5.0, 0.0]]), np.array([1.0, 2.0]))
    np.testing.assert_allclose(exposed, [2 * math.pi, 4 * math.pi], rtol=1e-15)
    np.testing.assert_array_equal(shared, [0.0, 0.0])


@pytest.mark.parametrize("d", [0.2, 1.0, 1.9, 2.0])
def test_two_equal_disks(d):
    exposed, shared = disk_boundaries(np.array([[0.0, 0.0], [d, 0.0]]), np.array([1.0, 1.0]))
    half = math.acos(d / 2)
    np.testing.assert_allclose(exposed, 2 * math.pi - 2 * half, rtol=1e-12, atol=1e-15)
    chord = 2 * math.sqrt(1 - d * d / 4)
    np.testing.assert_allclose(shared, chord / 2, rtol=1e-12, atol=1e-15)


def test_nested_disk_is_covered_and_adds_nothing_to_its_host():
    exposed, shared = disk_boundaries(np.array([[0.0, 0.0], [0.3, 0.0]]), np.array([1.0, 0.5]))
    np.testing.assert_allclose(exposed, [2 * math.pi, 0.0], atol=1e-15)
    np.testing.assert_array_equal(shared, [0.0, 0.0])


def test_exposed_arcs_of_overlapping_clusters_match_sampling():
    rng = np.random.default_rng(4)
    centres = rng.uniform(0, 4, (25, 2))
    radii = rng.uniform(0.3, 0.8, 25)
    exposed, _ = disk_boundaries(centres, radii)
    for k in range(len(radii)):
        # Sampling resolves an arc end to half a sample spacing; each circle has at most 2 ends
        # per neighbour, so the error is at most (ends) x (half spacing).
        ends = 2 * np.count_nonzero(np.linalg.norm(centres - centres[k], axis=1)
                                    < radii + radii[k]) + 2
        tol = ends * 0.5 * 2 * math.pi * radii[k] / 40_000
        assert abs(exposed[k] - _exposed_by_sampling(centres, radii, k)) <= tol


def test_perimeter_stereology_of_one_disk():
    out = perimeter_stereology(np.array([[0.0, 0.0]]), np.array([2.0]), np.array([True]), 50.0)
    assert out["perimeter_per_area_per_m"] == pytest.approx(4 * math.pi / 50.0, rel=1e-15)
    assert out["specific_surface_per_m"] == pytest.approx(16.0 / 50.0, rel=1e-15)  # 8 r / A
    assert out["contiguity"] == 0.0


def test_contiguity_of_two_overlapping_disks():
    d = 1.2
    out = perimeter_stereology(np.array([[0.0, 0.0], [d, 0.0]]), np.array([1.0, 1.0]),
                               np.array([True, True]), 10.0)
    chord = 2 * math.sqrt(1 - d * d / 4)
    exposed = 2 * (2 * math.pi - 2 * math.acos(d / 2))
    # The common chord is a boundary of both particles: 2 L_ss / (2 L_ss + L_sp).
    assert out["contiguity"] == pytest.approx(2 * chord / (2 * chord + exposed), rel=1e-12)


@pytest.mark.parametrize("width, gap", [(3, 5), (1, 1), (7, 2)])
def test_stripes_give_exact_chords_and_intercepts(width, gap):
    period, n_periods, px = width + gap, 6, 2e-6
    row = np.zeros(period * n_periods + gap, bool)
    for k in range(n_periods):
        row[gap + k * period: gap + k * period + width] = True
    solid = np.tile(row, (10, 1))
    region = np.ones_like(solid)
    out = intercept_stereology(solid, region, px)
    rows = out["per_direction"]["rows"]
    assert rows["mean_solid_chord_m"] == pytest.approx(width * px, rel=1e-15, abs=0.0)
    # Pore runs at both image edges are cut by the edge; only the 5 between stripes count.
    assert rows["mean_pore_chord_m"] == pytest.approx(gap * px, rel=1e-15, abs=0.0)
    crossings = 10 * 2 * n_periods
    assert rows["intercepts_per_m"] == pytest.approx(crossings / (solid.size * px), rel=1e-15)
    columns = out["per_direction"]["columns"]
    assert columns["intercepts_per_m"] == 0.0
    assert columns["mean_solid_chord_m"] is None  # every column run meets the image edge
    assert out["intercepts_per_m"] == pytest.approx(crossings / (2 * solid.size * px), rel=1e-15)
    assert out["specific_surface_intercept_per_m"] == pytest.approx(
        2 * out["intercepts_per_m"], rel=1e-15)


def test_disk_intercepts_agree_with_its_perimeter():
    r, px = 1e-4, 1e-6
    window = (-2e-4, 2e-4, -2e-4, 2e-4)
    solid = rasterise_disks(np.array([[1.3e-6, -0.4e-6]]), np.array([r]), window, px)
    out = intercept_stereology(solid, np.ones_like(solid), px)
    area = (4e-4) ** 2
    # Each row (and column) whose centre line crosses the disk crosses its edge twice: 2 r / px
    # lines +- 1 in each direction, so S_V = 2 P_L = 8 r / A to within 2 lines in 4 r / px.
    assert out["specific_surface_intercept_per_m"] == pytest.approx(8 * r / area,
                                                                     rel=2 / (2 * r / px))
    # Mean chord of a disk over parallel lines: area / diameter = pi r / 2; each pixel chord
    # is within a pixel of the true chord at the row's centre line.
    assert out["mean_solid_chord_m"] == pytest.approx(math.pi * r / 2, abs=1.5 * px)


def test_region_limits_the_pores_but_not_the_particle_chords():
    solid = np.zeros((1, 12), bool)
    solid[0, [2, 3, 7, 8, 9]] = True
    region = np.zeros_like(solid)
    region[0, 3:11] = True   # the first particle is cut by the region's side
    out = intercept_stereology(solid, region, 1.0)["per_direction"]["rows"]
    # Pores in the region: 4..6 (bounded by solid on both sides) and 10 (ends outside): one
    # complete pore chord of 3 px; crossings: 3|4, 6|7, 9|10.
    assert out["mean_pore_chord_m"] == 3.0
    assert out["intercepts_per_m"] == pytest.approx(3 / 8)
    # Solid chords: 7..9 starts in the region (3 px); 2..3 starts outside it and is left out.
    assert out["mean_solid_chord_m"] == 3.0
