"""The deposit's YADE-free tests on arrays (core/): gaps, the domain, the reach, flight times, the
wall crossings, the rest tests. Plain numpy, exact geometry: the values
below are exact in binary floating point unless a comment says otherwise."""

import math

import numpy as np
import pytest

from core import domain, rest, walls


def test_smallest_gaps_are_surface_gaps_negative_for_an_overlap_and_inf_without_others():
    centres = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    others = np.array([[5.0, 0.0, 0.0], [10.0, 3.0, 0.0]])
    gaps = domain.smallest_gaps(centres, np.array([1.0, 2.0]), others, np.array([2.0, 2.0]))
    # 5 - 2 - 1 to the first; the second: 3 - 2 - 2 to its neighbour above
    assert gaps.tolist() == [2.0, -1.0]
    empty = domain.smallest_gaps(centres, np.ones(2), np.zeros((0, 3)), np.zeros(0))
    assert empty.tolist() == [math.inf, math.inf]


def test_smallest_gaps_in_blocks_equal_the_gaps_row_by_row():
    rng = np.random.default_rng(1)
    others = rng.normal(size=(2 ** 19 + 1, 3))  # blocks of one row
    radii = rng.uniform(0.0, 0.1, len(others))
    centres = rng.normal(size=(3, 3))
    gaps = domain.smallest_gaps(centres, np.full(3, 0.05), others, radii)
    rows = [np.min(np.linalg.norm(c - others, axis=1) - radii) - 0.05 for c in centres]
    assert gaps.tolist() == rows


@pytest.mark.parametrize("s, across, x, out", [
    (0.0, 2.0, 0.0, False),      # on every bound: inside
    (0.0, 2.0, 5.0, False),
    (-0.5, 0.0, 1.0, True),      # downstream of the plane
    (3.0, 2.5, 1.0, True),       # beside the inlet
    (3.0, 0.0, -0.5, True),      # before the section
    (3.0, 0.0, 5.5, True),       # after it
    (1e9, 0.0, 1.0, False),      # upstream the domain is open
])
def test_outside_the_domain_is_past_one_of_its_planes(s, across, x, out):
    mask = domain.outside(np.array([s]), np.array([across]), np.array([x]), 0.0, 2.0,
                          (0.0, 5.0))
    assert mask.tolist() == [out]


def test_near_others_skips_the_particle_itself_and_needs_a_strict_overlap():
    pos = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    rad = np.array([1.0, 1.0, 1.0])
    idx = np.array([0, 1, 2])
    # reach 1: particles 0 and 1 are 3 apart, 1 + 1 < 3 apart only with reach above 2
    assert domain.near_others(pos[idx], np.full(3, 1.0), idx, pos, rad).tolist() == \
        [False, False, False]
    assert domain.near_others(pos[idx], np.full(3, 2.0), idx, pos, rad).tolist() == \
        [False, False, False]  # touching (gap exactly 0) is not near
    assert domain.near_others(pos[idx], np.full(3, 2.5), idx, pos, rad).tolist() == \
        [True, True, False]


def test_near_others_in_blocks_equals_one_block():
    n = domain.REACH_BLOCK + 7
    pos = np.column_stack([np.arange(n, dtype=float) * 3.0, np.zeros(n), np.zeros(n)])
    pos[-1, 0] = pos[0, 0] + 1.0  # the last one next to the first, across the blocks
    idx = np.arange(n)
    near = domain.near_others(pos, np.full(n, 0.5), idx, pos, np.full(n, 0.75))
    assert np.flatnonzero(near).tolist() == [0, n - 1]


@pytest.mark.parametrize("height, speed, gravity, t", [
    (2.0, 0.0, -4.0, 1.0),           # falling from rest: sqrt(2 h / g)
    (3.0, -1.5, 0.0, 2.0),           # no gravity along the flow: h / speed
    (3.0, 1.5, 0.0, 10.0),           # flying away, nothing brings it back: the cap
    (1e6, 0.0, -2e-6, 10.0),         # 1e6 s of fall: the cap
])
def test_flight_time_left_until_the_downstream_plane(height, speed, gravity, t):
    assert domain.flight_time_left(height, speed, gravity, 10.0) == t


def test_a_move_through_the_plate_rectangle_crosses_it_and_one_round_its_rim_does_not():
    plate = (np.zeros(3), np.array([0.0, 0.0, 1.0]), np.eye(3)[:2], np.array([1.0, 1.0]))
    before = np.array([[0.5, 0.0, 1.0], [1.5, 0.0, 0.5], [0.5, 0.0, 1.0], [0.0, 0.0, -1.0]])
    after = np.array([[0.5, 0.0, -1.0], [0.5, 0.0, -0.5], [0.5, 0.5, 0.5], [0.0, 0.0, -2.0]])
    # through the face; under the rim (crossing the plane at x = 1.0 exactly: on the rim,
    # inside); parallel above; below all along
    assert walls.crossed_plate(before, after, *plate).tolist() == [True, True, False, False]
    rim = np.array([[2.5, 0.0, 1.0]]), np.array([[1.0, 0.0, -1.0]])  # crosses at x = 1.75
    assert walls.crossed_plate(*rim, *plate).tolist() == [False]


def test_a_move_into_the_tube_crosses_its_wall_only_where_the_wall_is_built():
    # angles from -z towards +y: the sector holds +y (pi/2) and +z (pi), not -y (3 pi/2)
    sector = (0.25 * math.pi, 1.25 * math.pi)
    before = np.array([[1.0, 0.0, 3.0], [1.0, 0.0, 3.0], [5.0, 0.0, 3.0], [-1.0, 0.0, 0.5]])
    after = np.array([[1.0, 0.0, 1.0], [1.0, 0.0, -3.0], [5.0, 0.0, 1.0], [1.0, 0.0, 0.5]])
    # in through the wall; in and out again; beyond the section; in through the open end
    crossed = walls.crossed_tube_wall(before, after, 2.0, (0.0, 4.0), sector)
    assert crossed.tolist() == [True, False, False, False]
    # through -y: the open back of the sector; through +y: its wall
    back = walls.crossed_tube_wall(np.array([[1.0, -3.0, 0.0]]), np.array([[1.0, -1.0, 0.0]]),
                                   2.0, (0.0, 4.0), sector)
    front = walls.crossed_tube_wall(np.array([[1.0, 3.0, 0.0]]), np.array([[1.0, 1.0, 0.0]]),
                                    2.0, (0.0, 4.0), sector)
    assert back.tolist() == [False] and front.tolist() == [True]


def test_inside_the_capsule_is_deeper_than_the_radius_in_the_cylinder_or_its_round_ends():
    points = np.array([[1.0, 0.0, 0.5], [1.0, 0.0, 1.5], [5.0, 0.0, 0.0], [4.5, 0.0, 0.0]])
    # depth 1 in a capsule of radius 2: 1.5 from the axis is not deeper; 1 past the end neither
    inside = walls.inside_capsule(points, np.ones(4), 2.0, (0.0, 4.0))
    assert inside.tolist() == [True, False, False, True]


def test_the_target_clearance_is_the_distance_to_its_cylinder_or_plane():
    assert walls.clearance(np.array([0.0, 3.0, 4.0]), {"type": "tube", "radius": 2.0}, None) == 3.0
    plate = (np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0]))
    assert walls.clearance(np.array([9.0, 9.0, 3.5]), {"type": "plate"}, plate) == 2.5


def test_moving_is_strictly_faster_than_the_fraction_of_the_inlet_speed():
    vel = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -2.0 * rest.MOVING_FRACTION],
                    [0.0, 3.0 * rest.MOVING_FRACTION, 0.0]])
    assert rest.moving(vel, 2.0).tolist() == [False, False, True]


def test_translational_energy_and_speed_limit():
    vel = np.array([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0]])
    assert rest.translational_energy(np.array([2.0, 5.0]), vel) == 9.0
    assert rest.translational_energy(np.zeros(0), np.zeros((0, 3))) == 0.0
    assert rest.speed_limit(2.0, 2.0, 4.0) == rest.EJECT_FACTOR * 2.0 + 4.0


def test_the_energy_rest_test_is_below_the_bound_per_particle():
    assert rest.at_rest_by_energy(0.99, 1.0, 10, 0.1)
    assert not rest.at_rest_by_energy(1.0, 1.0, 10, 0.1)


def test_the_displacement_rest_test_needs_the_same_particles_all_but_still():
    pos = np.zeros((2, 3))
    bound = rest.REST_DISPLACEMENT * 1.0
    moved = pos + np.array([[0.0, 0.0, 0.5 * bound], [0.0, 0.0, 0.0]])
    assert not rest.at_rest_by_displacement(None, [1, 2], pos, 1.0)
    assert not rest.at_rest_by_displacement(([1, 3], pos), [1, 2], moved, 1.0)
    assert rest.at_rest_by_displacement(([1, 2], pos), [1, 2], moved, 1.0)
    assert not rest.at_rest_by_displacement(([1, 2], pos), [1, 2], pos + [0.0, 0.0, bound], 1.0)
