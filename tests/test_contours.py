"""Contours: OpenCV boundaries of the phase, drawn back as 1-px curves, and their dimension."""

import numpy as np
import pytest

from analysis.contours import contour_dimension, draw_contours, find_contours
from validation import fractals


def _square(n=64, lo=10, hi=50):
    mask = np.zeros((n, n), bool)
    mask[lo:hi, lo:hi] = True
    return mask


def test_square_has_one_contour_of_its_outline_pixels():
    mask = _square()
    contours = find_contours(mask)
    assert len(contours) == 1
    assert contours[0].shape == (4 * 39, 2)
    outline = mask.copy()
    outline[11:49, 11:49] = False  # straight sides: no diagonal step, no corner added
    assert np.array_equal(draw_contours(mask.shape, contours), outline)


def test_hole_gives_a_second_contour_and_region_masks_the_phase():
    mask = _square()
    mask[25:35, 25:35] = False
    assert len(find_contours(mask)) == 2
    region = np.zeros_like(mask)
    region[:, :30] = True
    # inside the region the ring is cut at column 30: one contour, left of it
    contours = find_contours(mask, region)
    assert len(contours) == 1 and contours[0][:, 0].max() <= 29


def test_contours_are_x_y_integer_pairs():
    mask = _square(n=80, lo=20, hi=30)
    mask[20:30, 30:60] = True  # wider than tall: x spans more than y
    c = find_contours(mask)[0]
    assert c.dtype.kind == "i"
    assert np.ptp(c[:, 0]) == 39 and np.ptp(c[:, 1]) == 9


# Tolerances: the bias measured at 1024 px plus a margin (measured with the scaling law: disk
# +0.0014, square +0.0149, snowflake +0.0058, Minkowski island +0.0103; the outlines'
# segments, below a pixel, filled at pixel centres and traced back by OpenCV).
@pytest.mark.parametrize("make, exact, tol", [
    (lambda: fractals.fill_polygon((1024, 1024), fractals.to_pixels(
        fractals.circle_vertices(8192), 1024, 900, (0.3, 0.2))), 1.0, 0.01),
    (lambda: fractals.fill_polygon((1024, 1024), fractals.to_pixels(
        fractals.square_vertices(), 1024, 600, (0.3, 0.2), 27)), 1.0, 0.02),
    (lambda: fractals.fill_polygon((1024, 1024), fractals.to_pixels(
        fractals.snowflake_vertices(7), 1024, 1000, angle_deg=7)), fractals.DIM_KOCH, 0.02),
    (lambda: fractals.fill_polygon((1024, 1024), fractals.to_pixels(
        fractals.minkowski_island_vertices(4), 1024, 700, (6.1, -2.9), 23)),
     fractals.DIM_QUADRATIC_KOCH, 0.02),
])
def test_contour_dimension_of_exact_outlines(make, exact, tol):
    fit = contour_dimension(make())
    assert abs(fit.dimension - exact) <= tol
    assert fit.method.startswith("contours")


def test_edges_of_the_region_and_image_are_not_interfaces():
    # a phase filling the left half: its only interface is column 511, rows 1-1022 (the
    # image's edge rows are cut edges): a segment of L = 1022 px, whose mean count over all
    # placements of s-boxes is (L + s - 1) / s, halved by the partly-covered weighting
    mask = np.zeros((1024, 1024), bool)
    mask[:, :512] = True
    fit = contour_dimension(mask)
    # counted over every placement up to 12 px (larger: a lattice of them); at 1 px each
    # curve pixel is also a full box
    exact = (fit.sizes >= 2) & (fit.sizes <= 12)
    expected = (1022 + fit.sizes - 1) / fit.sizes / 2
    assert np.allclose(fit.counts[exact], expected[exact], rtol=1e-12)
    # beyond 12 px only placements on the pyramid's 2**j-px lattice are averaged: the
    # segment's ends fall on a coarser set of positions relative to the boxes (measured
    # deviation <= 1.2 %)
    assert np.allclose(fit.counts[1:], expected[1:], rtol=0.02)


def test_drawn_contours_are_four_connected():
    disk = fractals.fill_polygon((200, 200), fractals.to_pixels(
        fractals.circle_vertices(2000), 200, 150))
    curve = draw_contours(disk.shape, find_contours(disk), inside=disk)
    # a 4-connected closed curve: every pixel has at least two edge neighbours on it
    padded = np.pad(curve, 1)
    edge_neighbours = (padded[:-2, 1:-1].astype(int) + padded[2:, 1:-1] + padded[1:-1, :-2]
                       + padded[1:-1, 2:])
    assert np.all(edge_neighbours[curve] >= 2)
    assert np.all(curve <= disk)  # corners of the chain's steps are boundary pixels too


@pytest.mark.parametrize("mask", [np.zeros((64, 64)), np.ones((64, 64))])
def test_single_phase_has_no_contour(mask):
    with pytest.raises(ValueError, match="single phase"):
        contour_dimension(mask)


def test_region_of_another_shape_is_refused():
    with pytest.raises(ValueError, match="shape"):
        find_contours(_square(), np.ones((10, 10), bool))
