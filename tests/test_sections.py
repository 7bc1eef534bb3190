"""Planar sections: exact disks, their rasterisation, exact union areas, lattice area fractions."""

import json
import math

import numpy as np
import pytest

from analysis.packing import lattice_packing
from analysis.sections import (check_window, default_px, parse_plane, rasterise_disks,
                               section_disks, section_image, union_area, window_half_planes)


def pixel_error_bound(disk_radii_m, px_m):
    """Largest possible |pixel area - true area| of a union of disks, m^2.

    A pixel is solid when its centre is in a disk, so every wrongly classified point lies within
    h = px/sqrt(2) (half a pixel diagonal) of some disk's circle; the band of half-width h round
    a circle of radius rho has area 4 pi rho h.
    """
    return float(np.sum(4.0 * math.pi * disk_radii_m * px_m / math.sqrt(2.0)))


def lattice_area_fraction(kind, cell_m, radius_m, z_m):
    """Exact area fraction of a z-plane through a cubic lattice (an infinite one).

    Each layer of sites at height z_l has sites_per_cell / a^2 disks per unit area, each of
    area pi (r^2 - (z - z_l)^2) where positive.
    """
    sites = {"sc": [(0, 1)], "bcc": [(0, 1), (0.5, 1)], "fcc": [(0, 2), (0.5, 2)]}[kind]
    total = 0.0
    for z_layer, per_cell in sites:
        nearest = round(z_m / cell_m - z_layer)
        for shift in (-1, 0, 1):
            d = (z_m / cell_m - z_layer - nearest - shift) * cell_m
            total += per_cell * math.pi * max(radius_m ** 2 - d ** 2, 0.0)
    return total / cell_m ** 2


def test_plane_cuts_exact_disks():
    centres = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 0.3], [5.0, 5.0, 3.0]])
    radii = np.array([0.5, 0.5, 1.0])
    disk_c, disk_r, index = section_disks(centres, radii, "z", 0.1)
    np.testing.assert_array_equal(index, [0, 1])
    np.testing.assert_array_equal(disk_c, [[0.0, 0.0], [1.0, 2.0]])
    np.testing.assert_allclose(disk_r, [math.sqrt(0.25 - 0.01), math.sqrt(0.25 - 0.04)],
                               rtol=1e-15)
    disk_c, _, index = section_disks(centres, radii, "y", 5.5)
    np.testing.assert_array_equal(index, [2])
    np.testing.assert_array_equal(disk_c, [[5.0, 3.0]])  # (x, z) for a y-plane


@pytest.mark.parametrize("axis, value", [("z", 10.0), ("x", -2.0), ("y", 1.5)])
def test_plane_missing_the_packing_is_refused(axis, value):
    centres = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="misses the packing"):
        section_image(centres, np.array([0.5, 0.5]), axis, value)


def test_rasterisation_is_the_pixel_centre_rule():
    rng = np.random.default_rng(5)
    centres = rng.uniform(0.0, 1.0, (60, 2))
    radii = rng.uniform(0.01, 0.12, 60)
    window, px = (0.05, 0.93, 0.1, 0.87), 0.004
    image = rasterise_disks(centres, radii, window, px)
    a = window[0] + (np.arange(image.shape[1]) + 0.5) * px
    b = window[2] + (np.arange(image.shape[0]) + 0.5) * px
    inside = ((a[None, :, None] - centres[:, 0]) ** 2 + (b[:, None, None] - centres[:, 1]) ** 2
              <= radii ** 2).any(axis=2)
    np.testing.assert_array_equal(image, inside)


@pytest.mark.parametrize("rho_px, px", [(3.3, 1.0), (40.0, 0.5), (250.7, 1e-6)])
def test_disk_area_within_the_pixel_bound(rho_px, px):
    rho = rho_px * px
    image = rasterise_disks(np.array([[0.3 * px, 0.1 * px]]), np.array([rho]),
                            (-rho - 2 * px, rho + 2 * px, -rho - 2 * px, rho + 2 * px), px)
    area = image.sum() * px * px
    assert abs(area - math.pi * rho ** 2) <= pixel_error_bound(np.array([rho]), px)


@pytest.mark.parametrize("kind, z_over_a", [
    ("sc", 0.0), ("sc", 0.2), ("sc", 0.45),
    ("bcc", 0.0), ("bcc", 0.25), ("bcc", 0.5), ("bcc", 0.1),
    ("fcc", 0.0), ("fcc", 0.25), ("fcc", 0.4),
])
def test_lattice_section_area_fraction(kind, z_over_a):
    a = 1e-4
    packing = lattice_packing(kind, a, (8, 8, 8))
    z = 4 * a + z_over_a * a
    # A window of whole cells (3..6 in x and y) far from the lattice's edges.
    window = (3 * a, 7 * a, 3 * a, 7 * a)
    px = a / 256
    image, _, _ = section_image(packing.centres_m, packing.radii_m, "z", z, window, px)
    assert image.shape == (1024, 1024)
    exact = lattice_area_fraction(kind, a, packing.radii_m[0], z)
    disk_c, disk_r, _ = section_disks(packing.centres_m, packing.radii_m, "z", z)
    inside = np.all((disk_c > 3 * a - a) & (disk_c < 7 * a + a), axis=1)
    bound = pixel_error_bound(disk_r[inside], px) / (4 * a) ** 2
    assert abs(image.mean() - exact) <= bound
    # The bound is loose: errors of opposite sign cancel along a circle (the lattice-point count
    # of a disk of n px radius errs by O(n^(2/3)), Gauss's circle problem, against the band's
    # ~8.9 n). Measured here: 0.05 % to 3 % of the bound. A radius biased by half a pixel
    # would use ~35 % of it, so a tenth of the bound still catches systematic errors.
    assert abs(image.mean() - exact) <= 0.1 * bound


def test_default_pixel_is_a_tenth_of_the_smallest_radius_capped_at_4096():
    # one division each: round-off (abs=0: the pixel is ~1e-6 m)
    assert default_px((0.0, 1e-3, 0.0, 2e-3), 2e-5) == pytest.approx(2e-6, rel=1e-15, abs=0.0)
    assert default_px((0.0, 1e-2, 0.0, 2e-3), 2e-5) == pytest.approx(1e-2 / 4096, rel=1e-15,
                                                                     abs=0.0)


@pytest.mark.parametrize("text, expected", [("x=2.5e-4", ("x", 2.5e-4)), ("Z = -1", ("z", -1.0))])
def test_parse_plane(text, expected):
    assert parse_plane(text) == expected


@pytest.mark.parametrize("text", ["x", "w=1", "x=abc", "y=nan", "=3"])
def test_parse_plane_refuses_bad_text(text):
    with pytest.raises(ValueError, match="AXIS=VALUE"):
        parse_plane(text)


@pytest.mark.parametrize("window, px, words", [
    ((0, 1, 1, 0), 0.1, "A0 < A1"),
    ((0, float("nan"), 0, 1), 0.1, "finite"),
    ((0, 1, 0, 1), 0.0, "> 0"),
    ((0, 1, 0, 1), 1e-5, "at most 2^28"),
])
def test_bad_window_or_pixel_is_refused(window, px, words):
    with pytest.raises(ValueError, match=words.replace("^", r"\^")):
        check_window(window, px)


def test_window_of_whole_pixels_gains_no_column():
    # 0.3 / 0.1 is 2.9999999999999996 in floating point.
    assert check_window((0.0, 0.3, 0.0, 0.7), 0.1) == (7, 3)


# --- exact areas of unions of disks ---------------------------------------------------------


def _chord_union_area(centres, radii, window):
    """The disks' union in the window by slices: the exact length of the union of the chords on
    each line a = const, integrated over a by adaptive quadrature between the kinks (disk ends
    and circle crossings), independently of ``union_area``'s boundary integral."""
    from scipy.integrate import quad

    a0, a1, b0, b1 = window

    def length(a):
        half = np.sqrt(np.maximum(radii ** 2 - (a - centres[:, 0]) ** 2, 0.0))
        hit = half > 0
        lo = np.clip(centres[hit, 1] - half[hit], b0, b1)
        hi = np.clip(centres[hit, 1] + half[hit], b0, b1)
        order = np.argsort(lo)
        total, reach = 0.0, -np.inf
        for x, y in zip(lo[order], hi[order]):
            total += max(0.0, y - max(x, reach))
            reach = max(reach, y)
        return total

    from analysis.porosity import circle_crossings
    kinks = np.concatenate([centres[:, 0] - radii, centres[:, 0] + radii,
                            circle_crossings(centres, radii)[:, 0]])
    cuts = np.unique(np.clip(np.concatenate([kinks, [a0, a1]]), a0, a1))
    return sum(quad(length, x, y, epsabs=1e-15, epsrel=1e-13, limit=200)[0]
               for x, y in zip(cuts[:-1], cuts[1:]))


def _segment(r, h):
    """Area of the part of a disk of radius r beyond a line at distance h from its centre."""
    return r * r * math.acos(h / r) - h * math.sqrt(r * r - h * h)


@pytest.mark.parametrize("centre, window, exact", [
    ((0.0, 0.0), (-2.0, 2.0, -2.0, 2.0), math.pi),                     # whole disk
    ((0.0, 0.0), (0.0, 2.0, 0.0, 2.0), math.pi / 4),                   # centre on a corner
    ((0.0, 0.0), (-2.0, 0.0, -2.0, 2.0), math.pi / 2),                 # centre on an edge
    ((0.0, 0.0), (-2.0, 0.3, -2.0, 2.0), math.pi - _segment(1.0, 0.3)),  # one edge cuts it
    ((0.0, 0.0), (-0.6, 0.3, -2.0, 2.0),
     math.pi - _segment(1.0, 0.3) - _segment(1.0, 0.6)),               # two parallel edges
    ((5.0, 5.0), (0.0, 1.0, 0.0, 1.0), 0.0),                           # outside
])
def test_area_of_a_disk_in_a_window_is_its_closed_form(centre, window, exact):
    area = union_area(np.array([centre]), np.array([1.0]), *window_half_planes(window))
    assert area == pytest.approx(exact, rel=1e-14, abs=1e-15)


def test_area_of_a_disk_cut_at_a_corner_is_the_quadrature_of_its_chords():
    centres, radii = np.array([[0.1, -0.2]]), np.array([1.0])
    for window in ((-0.5, 0.4, -3.0, 0.35), (-3.0, 0.4, -0.9, 3.0), (0.5, 3.0, 0.5, 3.0)):
        assert union_area(centres, radii, *window_half_planes(window)) == pytest.approx(
            _chord_union_area(centres, radii, window), rel=1e-12)


@pytest.mark.parametrize("d", [0.05, 0.7, 1.3, 1.999])
def test_two_overlapping_disks_lose_their_lens(d):
    r = 1.0
    lens = 2 * r * r * math.acos(d / (2 * r)) - 0.5 * d * math.sqrt(4 * r * r - d * d)
    area = union_area(np.array([[0.0, 0.0], [d, 0.0]]), np.array([r, r]))
    assert area == pytest.approx(2 * math.pi * r * r - lens, rel=1e-14)


def test_nested_touching_and_repeated_disks():
    one = np.array([[0.0, 0.0]])
    # a disk inside another, a copy of a disk, two disks touching at a point
    assert union_area(np.array([[0.0, 0.0], [0.2, 0.1]]), np.array([1.0, 0.5])) == \
        pytest.approx(math.pi, rel=1e-15)
    assert union_area(np.vstack([one, one]), np.array([1.0, 1.0])) == pytest.approx(math.pi,
                                                                                     rel=1e-15)
    assert union_area(np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([1.0, 1.0])) == \
        pytest.approx(2 * math.pi, rel=1e-15)


def test_union_with_triple_overlaps_in_a_window_is_the_quadrature_of_its_chords():
    # 40 disks overlapping heavily (many points lie in three or more), cut by a window: the
    # boundary integral is exact whatever the overlaps, so it agrees with the chord quadrature
    # to the quadrature's own accuracy (1e-13 relative asked).
    rng = np.random.default_rng(3)
    centres = rng.uniform(0.0, 1.0, (40, 2))
    radii = rng.uniform(0.05, 0.25, 40)
    window = (0.1, 0.9, 0.2, 0.85)
    area = union_area(centres, radii, *window_half_planes(window))
    assert area == pytest.approx(_chord_union_area(centres, radii, window), rel=1e-11)


def test_union_outside_a_circle_loses_the_lens_inside_it():
    # a disk overlapping a tube's wall: its part inside the tube is the lens of the two circles
    R, r, d = 1.0, 0.2, 1.15
    a1 = math.acos((d * d + R * R - r * r) / (2 * d * R))
    a2 = math.acos((d * d + r * r - R * R) / (2 * d * r))
    lens = (R * R * (a1 - 0.5 * math.sin(2 * a1)) + r * r * (a2 - 0.5 * math.sin(2 * a2)))
    area = union_area(np.array([[0.0, d]]), np.array([r]), outside=((0.0, 0.0), R))
    assert area == pytest.approx(math.pi * r * r - lens, rel=1e-13)


@pytest.mark.parametrize("offset, exact", [(0.0, math.pi / 4), (0.5, 3 * math.pi / 16)])
def test_slice_solid_fraction_of_a_lattice_is_exact(tmp_path, capsys, offset, exact):
    # Simple cubic, r = a/2: a plane through the centres cuts disks of radius r (pi/4 of each
    # cell), half a radius off them disks of radius r sqrt(3)/2 (3 pi/16). The default window is
    # the packing's extent, whole cells.
    from analysis.packing import write_csv
    from fouling.cli import main

    a = 1e-4
    packing = lattice_packing("sc", a, (4, 4, 3), origin_m=(a / 2, a / 2, a / 2))
    path = str(tmp_path / "packing.csv")
    write_csv(path, packing)
    z = 1.5 * a + offset * a / 2
    assert main(["slice", path, "--plane", "z=%r" % z, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["solid_fraction"] == pytest.approx(exact, rel=1e-12)
    # the raster's own fraction errs by the pixel bound (it stays in the output)
    assert abs(result["pixel_solid_fraction"] - exact) > 1e-4
