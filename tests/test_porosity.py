"""Deposit region, porosity (section, against wall distance, bulk), overlap lens volumes."""

import math

import numpy as np
import pytest

from analysis.packing import lattice_packing
from analysis.porosity import (box_porosity, bulk_porosity, deposit_region, lens_volumes,
                               plate_region_areas, pool_profiles, porosity_profile,
                               section_region, section_wall_coordinates, tube_region_areas)
from analysis.surface import check_target

A = 1e-4  # lattice cell edge used below, m


def _plate_frame(shape, px):
    """Wall coordinates of an image whose columns run along a plate and rows away from it."""
    target = check_target({"type": "plate", "point": [0, 0, 0], "normal": [0, 0, 1],
                           "x_range": [0, 1], "y_range": [-1, 1]})
    window = (0.0, shape[1] * px, -2 * px, (shape[0] - 2) * px)  # two rows below the plate
    return section_wall_coordinates(target, "x", 0.5, window, px, shape)


def test_region_is_every_pixel_between_the_wall_and_the_top_solid_pixel_of_its_column():
    rng = np.random.default_rng(1)
    shape, px = (40, 30), 1e-6
    solid = rng.random(shape) < 0.1
    solid[:, 5] = False          # a column without solid is not in the region
    solid[:, 9] = False
    solid[0, 9] = True           # solid below the wall only: not in the region either
    s, d = _plate_frame(shape, px)
    region, envelope, _ = deposit_region(solid, s, d, px)
    expected = np.zeros(shape, bool)
    for j in range(shape[1]):
        rows = np.flatnonzero(solid[2:, j])  # rows 0, 1 lie below the plate
        if rows.size:
            expected[2:2 + rows.max() + 1, j] = True
    np.testing.assert_array_equal(region, expected)
    assert np.isnan(envelope[5]) and np.isnan(envelope[9])


def test_region_is_limited_to_the_lateral_range():
    shape, px = (10, 20), 1.0
    solid = np.ones(shape, bool)
    s, d = _plate_frame(shape, px)
    region, _, _ = deposit_region(solid, s, d, px, s_range_m=(4.0, 9.0))
    assert set(np.flatnonzero(region.any(axis=0))) == set(range(4, 9))  # centres 4.5 .. 8.5


def test_empty_region_is_refused():
    with pytest.raises(ValueError, match="region of the section is empty"):
        porosity_profile(np.ones((3, 3), bool), np.zeros((3, 3), bool), np.ones((3, 3)), 1.0)


def test_porosity_profile_counts_each_distance_bin():
    rng = np.random.default_rng(2)
    shape, px = (50, 40), 1.0
    solid = rng.random(shape) < np.linspace(0.9, 0.1, shape[0])[:, None]
    s, d = _plate_frame(shape, px)
    region, _, _ = deposit_region(solid, s, d, px)
    prof = porosity_profile(solid, region, d, 5.0)
    for k, dist in enumerate(prof["distance_m"]):
        in_bin = region & (d >= dist - 2.5) & (d < dist + 2.5)
        assert prof["pixels"][k] == np.count_nonzero(in_bin)
        assert prof["porosity"][k] == pytest.approx(
            1 - np.count_nonzero(solid & in_bin) / np.count_nonzero(in_bin), rel=1e-14)
    halves = [porosity_profile(solid[:, :20], region[:, :20], d[:, :20], 5.0),
              porosity_profile(solid[:, 20:], region[:, 20:], d[:, 20:], 5.0)]
    pooled = pool_profiles(halves, 5.0)
    assert pooled["pixels"] == prof["pixels"]
    np.testing.assert_allclose(pooled["porosity"], prof["porosity"], rtol=1e-14)


def test_tube_region_of_a_solid_ring_is_the_ring_and_the_gap_below_it():
    target = check_target({"type": "tube", "axis_point": [0, 0, 0], "axis_dir": [1, 0, 0],
                           "radius": 1.0, "x_range": [0, 1]})
    px = 0.005
    window = (-1.5, 1.5, -1.5, 1.5)
    shape = (600, 600)
    s, d = section_wall_coordinates(target, "x", 0.5, window, px, shape)
    solid = (d >= 0.2) & (d <= 0.3)
    region, _, _ = deposit_region(solid, s, d, px)
    # Every angular bin holds ring pixels, so the region is the annulus 0 <= d <= (top of the
    # ring in that bin), which lies within a pixel diagonal of d = 0.3.
    assert np.all(region[(d >= 0) & (d <= 0.3 - math.sqrt(2) * px)])
    assert not np.any(region[(d < 0) | (d > 0.3)])
    # Porosity: the gap's area over the annulus', to within the ring's outer band of pixels.
    gap, ring = math.pi * (1.2 ** 2 - 1.0 ** 2), math.pi * (1.3 ** 2 - 1.2 ** 2)
    band = 2 * math.pi * 1.3 * math.sqrt(2) * px
    phi = 1.0 - np.count_nonzero(solid & region) / np.count_nonzero(region)
    assert gap / (gap + ring) - 0.02 < phi < gap / (gap + ring - band) + 0.02


def test_tube_envelope_is_resolved_at_the_deposits_outer_edge():
    # 24 teeth round a thin tube (R = 0.1), alternately reaching d = 1.1 and d = 0.3. The region
    # is the area under the teeth; its pixel error lies within a pixel diagonal of its boundary
    # (wall circle, teeth's outer arcs, 24 radial steps). Wedges a pixel wide at the wall would
    # be 12 px wide at d = 1.1 and swell the short teeth's regions along every step.
    radius, px, n_teeth, long, short = 0.1, 0.005, 24, 1.1, 0.3
    target = check_target({"type": "tube", "axis_point": [0, 0, 0], "axis_dir": [1, 0, 0],
                           "radius": radius, "x_range": [0, 1]})
    s, d = section_wall_coordinates(target, "x", 0.5, (-1.25, 1.25, -1.25, 1.25), px, (500, 500))
    tooth = np.floor((s / radius + np.pi) / (2 * np.pi / n_teeth)).astype(int) % 2
    solid = (d >= 0.2) & (d <= np.where(tooth == 0, long, short))
    # The wedge width section_region chooses: a pixel at the outer edge (checked below).
    region, _, _ = deposit_region(solid, s, d, px * radius / (radius + long))
    wedge = 2 * np.pi / n_teeth
    exact = n_teeth / 2 * wedge / 2 * (((radius + long) ** 2 - radius ** 2)
                                       + ((radius + short) ** 2 - radius ** 2))
    boundary = (2 * np.pi * radius + n_teeth / 2 * wedge * (2 * radius + long + short)
                + n_teeth * (long - short))
    assert abs(np.count_nonzero(region) * px * px - exact) <= math.sqrt(2) * px * boundary
    coarse, _, _ = deposit_region(solid, s, d, px)
    assert np.count_nonzero(coarse) * px * px - exact > math.sqrt(2) * px * boundary


def test_section_region_of_a_tube_uses_wedges_a_pixel_wide_at_the_outer_edge():
    target = check_target({"type": "tube", "axis_point": [0, 0, 0], "axis_dir": [1, 0, 0],
                           "radius": 0.2, "x_range": [0, 1]})
    # Spokes of touching spheres (r = 0.02) from the wall, the longest reaching d = 1.0.
    spokes = []
    for k, top in enumerate([1.0, 0.5] * 6):
        theta = 2 * np.pi * k / 12
        for rho in np.arange(0.22, 0.2 + top, 0.04):
            spokes.append([0.5, rho * np.sin(theta), rho * np.cos(theta)])
    centres = np.array(spokes)
    radii = np.full(len(centres), 0.02)
    sec = section_region(centres, radii, target, "x", 0.5, (-1.3, 1.3, -1.3, 1.3), 0.005)
    outer = max(np.hypot(centres[:, 1], centres[:, 2]) + 0.02) - 0.2
    assert sec["bin_m"] == pytest.approx(0.005 * 0.2 / (0.2 + outer), rel=1e-12, abs=0.0)


@pytest.mark.parametrize("kind, exact", [
    ("sc", 1 - math.pi / 6), ("bcc", 1 - math.sqrt(3) * math.pi / 8),
    ("fcc", 1 - math.pi / (3 * math.sqrt(2))),
])
def test_box_porosity_of_lattices_is_exact(kind, exact):
    packing = lattice_packing(kind, A, (7, 7, 7))
    # A box of 4^3 whole cells, placed off the lattice sites so no centre lies on its faces.
    lo = np.full(3, 1.3 * A)
    assert box_porosity(packing.centres_m, packing.radii_m, lo, lo + 4 * A) == pytest.approx(
        exact, rel=1e-12)


def test_box_porosity_subtracts_overlap_lenses():
    # Spheres of radius 0.6 a on a simple cubic lattice overlap each neighbour in a lens.
    packing = lattice_packing("sc", A, (7, 7, 7), radius_m=0.6 * A)
    r = 0.6 * A
    lens = float(lens_volumes(A, r, r))
    exact = 1 - (4 / 3 * math.pi * r ** 3 - 6 * lens / 2) / A ** 3
    lo = np.full(3, 1.3 * A)
    assert box_porosity(packing.centres_m, packing.radii_m, lo, lo + 4 * A) == pytest.approx(
        exact, rel=1e-12)


@pytest.mark.parametrize("d, r1, r2, expected", [
    (3.0, 1.0, 1.0, 0.0),                              # apart
    (2.0, 1.0, 1.0, 0.0),                              # touching
    (0.5, 2.0, 1.0, 4 / 3 * math.pi),                  # nested: the small sphere
    (1.0, 1.0, 1.0, 5 / 12 * math.pi),                 # equal spheres at d = r
    (0.0, 1.0, 1.0, 4 / 3 * math.pi),                  # coincident
])
def test_lens_volumes(d, r1, r2, expected):
    assert float(lens_volumes(d, r1, r2)) == pytest.approx(expected, rel=1e-14, abs=1e-300)


def test_lens_volume_is_the_sum_of_two_caps():
    d, r1, r2 = 1.3, 1.0, 0.7
    a = (d * d + r1 * r1 - r2 * r2) / (2 * d)      # plane of the lens from centre 1
    h1, h2 = r1 - a, r2 - (d - a)
    caps = math.pi * h1 ** 2 * (3 * r1 - h1) / 3 + math.pi * h2 ** 2 * (3 * r2 - h2) / 3
    assert float(lens_volumes(d, r1, r2)) == pytest.approx(caps, rel=1e-13)


def sc_on_plate(layers=3, x_shift_m=0.0):
    """Simple cubic spheres (r = a/2) in columns of ``layers`` on the plate z = 0, 6 x 8 columns
    (the first at x = a/2 + x_shift).

    Under the envelope each column is a cylinder of radius r up to the top centres (z_top) and
    a hemisphere above it, so phi = 1 - layers (4/3) pi r^3 / (pi r^2 z_top + (2/3) pi r^3).

    Returns (packing, scene target, exact porosity).
    """
    r = A / 2
    packing = lattice_packing("sc", A, (6, 8, layers),
                              origin_m=(A / 2 + x_shift_m, -3.5 * A, A / 2))
    target = {"type": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "x_range": [0, 6 * A],
              "y_range": [-4 * A, 4 * A]}
    z_top = A / 2 + (layers - 1) * A
    exact = 1 - layers * 4 / 3 * math.pi * r ** 3 / (math.pi * r * r * z_top
                                                     + 2 / 3 * math.pi * r ** 3)
    return packing, target, exact


def sc_bulk_tolerance(slab_m, exact):
    """Error bound of the bulk porosity of ``sc_on_plate`` from exact sections.

    The section areas are exact, so the error is the midpoint rule's over slabs of width
    ``slab_m``: section areas vary as sqrt(r^2 - x^2) near each sphere's ends, so its relative
    error is O((slab / r)^1.5).
    """
    return (1 - exact) * 2 * (slab_m / (A / 2)) ** 1.5


def test_bulk_porosity_of_a_lattice_standing_on_a_plate():
    layers = 3
    packing, target, exact = sc_on_plate(layers)
    assert exact == pytest.approx(5 / 17, rel=1e-14)   # z_top = 5 r
    k = 64
    xs = 2 * A + (np.arange(k) + 0.5) * (2 * A / k)     # midpoints of 64 slabs over 2 cells
    result = bulk_porosity(packing.centres_m, packing.radii_m, check_target(target), "x", xs,
                           s_range_m=(-2 * A, 2 * A))
    assert abs(result["porosity"] - exact) <= sc_bulk_tolerance(2 * A / k, exact)
    assert result["sections"] == k


def test_region_of_one_disk_on_a_tube_is_its_cone_less_the_wall():
    # A disk resting on the wall: the rays from the axis that meet it span +-alpha,
    # sin alpha = r / rho; the region between the wall and its far side is the kite of the
    # axis, the tangent points and the centre (r L, L the tangent length), the disk's sector
    # beyond the tangent points (angle pi + 2 alpha), less the tube's sector of angle 2 alpha.
    R, r = 1.0, 0.3
    for rho in (R + r, R + 2.5 * r):
        alpha, tangent = math.asin(r / rho), math.sqrt(rho * rho - r * r)
        solid, region = tube_region_areas(np.array([0.4]), np.array([rho]), np.array([r]), R,
                                          (-math.pi, math.pi))
        assert solid == pytest.approx(math.pi * r * r, rel=1e-14)
        assert region == pytest.approx(r * tangent + 0.5 * r * r * (math.pi + 2 * alpha)
                                       - R * R * alpha, rel=1e-13)


def test_region_of_a_tube_wraps_round_its_bottom_and_cuts_at_its_range():
    # The same disk at the bottom (theta = pi, where the angle wraps), and at the top cut by a
    # range ending at its centre's angle: half of everything.
    R, r, rho = 1.0, 0.3, 1.3
    whole = tube_region_areas(np.array([0.0]), np.array([rho]), np.array([r]), R,
                              (-math.pi, math.pi))
    bottom = tube_region_areas(np.array([math.pi - 1e-3]), np.array([rho]), np.array([r]), R,
                               (-math.pi, math.pi))
    half = tube_region_areas(np.array([0.0]), np.array([rho]), np.array([r]), R, (-2.0, 0.0))
    np.testing.assert_allclose(bottom, whole, rtol=1e-13)
    np.testing.assert_allclose(half, np.array(whole) / 2, rtol=1e-13)


def test_a_disk_sunk_into_the_tube_keeps_only_its_part_outside():
    R, r, d = 1.0, 0.2, 1.15
    a1 = math.acos((d * d + R * R - r * r) / (2 * d * R))
    a2 = math.acos((d * d + r * r - R * R) / (2 * d * r))
    lens = R * R * (a1 - 0.5 * math.sin(2 * a1)) + r * r * (a2 - 0.5 * math.sin(2 * a2))
    solid, region = tube_region_areas(np.array([0.0]), np.array([d]), np.array([r]), R,
                                      (-math.pi, math.pi))
    assert solid == pytest.approx(math.pi * r * r - lens, rel=1e-13)
    assert region >= solid


def test_plate_region_is_the_area_under_the_top_disks():
    # Two columns of two touching disks (r = 1) and a lone low disk sunk half into the plate:
    # region = rectangles up to the top centres + half disks on top, and the lone disk's
    # part above the plate (a half disk); solid = what lies above the plate.
    s = np.array([0.0, 0.0, 3.0, 3.0, 7.0])
    t = np.array([1.0, 3.0, 1.0, 3.0, 0.0])
    r = np.ones(5)
    solid, region = plate_region_areas(s, t, r, (-10.0, 10.0))
    assert solid == pytest.approx(4 * math.pi + math.pi / 2, rel=1e-14)
    assert region == pytest.approx(2 * (2 * 3.0 + math.pi / 2) + math.pi / 2, rel=1e-14)
