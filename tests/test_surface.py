"""Wall coordinates of sections and the deposit's outer profile."""

import math

import numpy as np
import pytest

from analysis.surface import (check_target, deposit_sector, envelope_profile, layer_arc,
                              plate_edges, wall_coordinates, wall_points)

PLATE = {"type": "plate", "point": [0.0, 0.0, 1e-4], "normal": [0, 0, 1], "x_range": [0, 1e-3],
         "y_range": [-1e-3, 1e-3]}
TUBE = {"type": "tube", "axis_point": [0.0, 0.0, 0.0], "axis_dir": [1, 0, 0], "radius": 1e-3,
        "x_range": [0, 1e-3]}


def test_plate_coordinates_are_height_and_position_along_y():
    s, d = wall_coordinates(check_target(PLATE), "x", 5e-4, np.array([-2e-4, 3e-4]),
                            np.array([1e-4, 4e-4]))
    np.testing.assert_allclose(s, [-2e-4, 3e-4], rtol=0, atol=1e-20)
    np.testing.assert_allclose(d, [0.0, 3e-4], rtol=1e-15, atol=0)  # one rounded subtraction


@pytest.mark.parametrize("y, z, s_over_r", [
    (0.0, 1.5e-3, 0.0), (1.5e-3, 0.0, math.pi / 2), (-1.5e-3, 0.0, -math.pi / 2),
    (1.5e-3 / math.sqrt(2), 1.5e-3 / math.sqrt(2), math.pi / 4),
])
def test_tube_coordinates_are_arc_length_from_the_top_and_radial_distance(y, z, s_over_r):
    s, d = wall_coordinates(check_target(TUBE), "x", 2e-4, y, z)
    assert s == pytest.approx(s_over_r * 1e-3, abs=1e-15)
    assert d == pytest.approx(0.5e-3, rel=1e-12, abs=0.0)


@pytest.mark.parametrize("change, words", [
    ({"type": "cone"}, "type 'plate' or 'tube'"),
    ({"radius": None}, "lacks radius"),
    ({"radius": -1.0}, "must be > 0"),
    ({"radius": "big"}, "radius='big'"),
    ({"axis_dir": [0, 0, 1]}, "must be horizontal"),
    ({"axis_dir": [0, 0, 0]}, "not all zero"),
    ({"x_range": [1.0, 0.0]}, "lo < hi"),
    ({"axis_point": [0, float("nan"), 0]}, "finite"),
])
def test_bad_target_is_refused(change, words):
    target = dict(TUBE, **change)
    if change.get("radius", 0) is None:
        del target["radius"]
    with pytest.raises(ValueError, match=words):
        check_target(target, where="run/scene.json")


@pytest.mark.parametrize("angle_deg", [0.0, 30.0, -75.0])
def test_tilted_plate_coordinates_and_edges(angle_deg):
    a = math.radians(angle_deg)
    normal, cross = np.array([0, -math.sin(a), math.cos(a)]), np.array([0, math.cos(a),
                                                                        math.sin(a)])
    target = check_target({"type": "plate", "point": [2e-4, 0, 0], "normal": list(normal),
                           "in_plane_axes": [[1, 0, 0], list(cross)], "x_range": [0, 4e-4],
                           "y_range": [-1e-3, 1e-3]})
    edges = plate_edges(target)
    np.testing.assert_allclose(edges, [[2e-4, 0, 0] - 1e-3 * cross, [2e-4, 0, 0] + 1e-3 * cross],
                               rtol=0, atol=1e-18)
    # A point t along the plate and h above it has s = t, d = h.
    t, h = 3e-4, 5e-5
    point = np.array([2e-4, 0, 0]) + t * cross + h * normal
    s, d = wall_coordinates(target, "x", point[0], point[1], point[2])
    assert s == pytest.approx(t, rel=1e-12) and d == pytest.approx(h, rel=1e-12)


def test_section_not_across_the_tube_is_refused():
    with pytest.raises(ValueError, match="not perpendicular to the tube axis"):
        wall_coordinates(check_target(TUBE), "y", 0.0, 0.0, 0.0)


def test_section_parallel_to_the_plate_is_refused():
    with pytest.raises(ValueError, match="parallel to the plate"):
        wall_coordinates(check_target(PLATE), "z", 0.0, 0.0, 0.0)


def test_plate_profile_is_the_top_of_the_disks_and_the_bare_plate_between():
    target = check_target(PLATE)
    centres = np.array([[0.0, 1e-4 + 5e-5], [1.2e-4, 1e-4 + 2e-4]])
    radii = np.array([5e-5, 3e-5])
    step = 1e-6
    s, h = envelope_profile(centres, radii, target, "x", 0.0, step, (-1e-4, 2e-4))
    assert len(s) == 300 and s[0] == pytest.approx(-1e-4 + 0.5 * step, rel=1e-12, abs=0.0)
    np.testing.assert_allclose(np.diff(s), step, rtol=1e-9)
    top = np.zeros(s.shape)
    for (y, z), r in zip(centres, radii):
        inside = np.abs(s - y) <= r
        top[inside] = np.maximum(top[inside], z - 1e-4 + np.sqrt(r ** 2 - (s[inside] - y) ** 2))
    np.testing.assert_allclose(h, top, rtol=1e-12, atol=0)
    # Between and beside the disks the outer boundary is the plate itself: h is exactly 0.
    bare = (np.abs(s - 0.0) > 5e-5) & (np.abs(s - 1.2e-4) > 3e-5)
    assert bare.sum() > 100 and np.all(h[bare] == 0.0)


def _ray_exit(theta, centre, r, tube_r):
    """Largest t with (t sin theta, t cos theta) in the disk: solved in Cartesian coordinates."""
    u = np.array([math.sin(theta), math.cos(theta)])  # (y, z) of the ray from the axis
    b = float(u @ centre)
    disc = b * b - (float(centre @ centre) - r * r)
    if disc < 0 or b + math.sqrt(disc) <= 0:  # misses, or lies behind the axis
        return 0.0
    return max(b + math.sqrt(disc) - tube_r, 0.0)


def _tube_disks(theta_c):
    rho_c, r = 1e-3 + 4e-5, 4e-5
    centres = np.array([[rho_c * math.sin(theta_c), rho_c * math.cos(theta_c)],
                        [(rho_c + 6e-5) * math.sin(theta_c + 0.03),
                         (rho_c + 6e-5) * math.cos(theta_c + 0.03)]])
    return centres, np.array([r, 3e-5])


@pytest.mark.parametrize("theta_c", [0.0, 0.7, -2.0, math.pi - 0.01])
def test_tube_profile_round_the_tube_is_the_radial_exit_of_the_rays(theta_c):
    target = check_target(TUBE)
    centres, radii = _tube_disks(theta_c)
    s, h = envelope_profile(centres, radii, target, "x", 0.0, 1e-6,
                            (-math.pi * 1e-3, math.pi * 1e-3))
    # Round the whole tube the step is shortened so that the samples close the turn.
    assert len(s) == math.ceil(2 * math.pi * 1e-3 / 1e-6)
    np.testing.assert_allclose(np.diff(s), 2 * math.pi * 1e-3 / len(s), rtol=1e-9)
    expected = np.array([max(_ray_exit(t, c, rr, 1e-3) for c, rr in zip(centres, radii))
                         for t in s / 1e-3])
    np.testing.assert_allclose(h, expected, rtol=1e-9, atol=1e-18)
    # The sphere resting on the wall reaches 2 r above it on the ray through its centre.
    assert h.max() >= 2 * radii[0] - 1e-12
    assert (h == 0.0).sum() > len(h) // 2   # the bare wall, most of the way round


def test_tube_profile_over_a_sector_samples_only_the_sector():
    target = check_target(TUBE)
    centres, radii = _tube_disks(0.2)
    sector = deposit_sector(target, "x", np.column_stack([np.zeros(2), centres]), radii)
    s, h = envelope_profile(centres, radii, target, "x", 0.0, 1e-6, sector)
    assert s[0] == pytest.approx(sector[0] + 0.5e-6, rel=1e-12, abs=0.0) and s[-1] < sector[1]
    expected = np.array([max(_ray_exit(t, c, rr, 1e-3) for c, rr in zip(centres, radii))
                         for t in s / 1e-3])
    np.testing.assert_allclose(h, expected, rtol=1e-9, atol=1e-18)


def test_deposit_sector_is_the_arc_the_spheres_shade():
    target = check_target(TUBE)
    theta = np.array([0.3, -0.2, 0.1])
    radii = np.array([2e-5, 3e-5, 1e-5])
    rho = 1e-3 + np.array([2e-5, 1e-4, 5e-5])
    centres = np.column_stack([np.full(3, 5e-4), rho * np.sin(theta), rho * np.cos(theta)])
    lo, hi = deposit_sector(target, "x", centres, radii)
    half = np.arcsin(radii / rho)
    assert lo == pytest.approx(1e-3 * (-0.2 - half[1]), rel=1e-12, abs=0.0)
    assert hi == pytest.approx(1e-3 * (0.3 + half[0]), rel=1e-12, abs=0.0)


@pytest.mark.parametrize("theta", [
    [0.0, math.pi - 1e-3],                      # one sphere shades the bottom of the tube
    list(np.linspace(-math.pi, math.pi, 200)),  # spheres all round: no free angle
    [-2.5, 2.5, 3.0],                           # the deposit's arc runs round the bottom
])
def test_deposit_sector_round_the_bottom_is_the_whole_tube(theta):
    target = check_target(TUBE)
    theta = np.array(theta)
    rho = 1e-3 + 3e-5
    centres = np.column_stack([np.zeros(len(theta)), rho * np.sin(theta), rho * np.cos(theta)])
    sector = deposit_sector(target, "x", centres, np.full(len(theta), 3e-5))
    assert sector == (-math.pi * 1e-3, math.pi * 1e-3)


@pytest.mark.parametrize("target", [
    TUBE, PLATE,
    {"type": "plate", "point": [2e-4, 1e-4, 3e-4], "normal": [0, -0.5, math.sqrt(0.75)],
     "in_plane_axes": [[1, 0, 0], [0, math.sqrt(0.75), 0.5]], "x_range": [0, 4e-4],
     "y_range": [-1e-3, 1e-3]},
])
def test_wall_points_lie_on_the_wall_at_their_position(target):
    target = check_target(target)
    s = np.linspace(-9e-4, 9e-4, 7)
    points = wall_points(target, "x", 1e-4, s)
    s_back, d_back = wall_coordinates(target, "x", 1e-4, points[:, 0], points[:, 1])
    np.testing.assert_allclose(s_back, s, rtol=0, atol=1e-15)
    np.testing.assert_allclose(d_back, 0.0, rtol=0, atol=1e-15)


@pytest.mark.parametrize("mean, smooth, expected", [
    ([0, 1, 3, 5, 4, 2, 0, 3, 0], 1, slice(2, 5)),     # the run round the peak, not the other
    ([3, 3, 0, 1, 5, 5, 0, 0, 0], 1, slice(4, 6)),
    ([5, 5, 5, 5], 1, slice(0, 4)),                    # all thick: all
    ([0, 1, 2, 1, 0], 1, slice(0, 5)),                 # never thick: all kept
    ([0, 0, 6, 6, 6, 6, 0, 0, 0], 3, slice(1, 7)),     # moving mean of 3: 2, 4, 6, 6, 4, 2
])
def test_layer_arc_is_the_thick_run_round_the_peak(mean, smooth, expected):
    mean = np.array(mean, float)
    # two planes whose mean is ``mean``: one above it, one below by the same amount
    h = np.array([mean + 0.5, mean - 0.5])
    assert layer_arc(h, 2.5 if smooth == 1 else 1.9, smooth) == expected


def test_a_thick_run_narrower_than_twice_the_smoothing_is_no_layer():
    # moving mean of 3: 2, 4, 6, 4, 2 at samples 1-5, five samples: less than twice the
    # smoothing, a lump, so the whole range is kept (six, in the case above, is a layer)
    h = np.array([[0, 0, 6, 6, 6, 0, 0, 0, 0]], float)
    assert layer_arc(h, 1.9, 3) == slice(0, 9)
