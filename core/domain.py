"""The deposit's domain and the distances its upkeep tests: surface gaps, the domain's bounds,
the flight casts' reach and the time a free particle takes to leave.

Coordinates: x along the tube axis, z up; the upstream coordinate s = -u . (p - c) of a point
(u the flow direction, c the target centre) grows against the flow. SI units throughout.
"""

import math

import numpy as np

# Rows of within_reach's test taken at once (its memory: 24 bytes x this x n).
REACH_BLOCK = 256


def smallest_gaps(centres, radii, others, other_radii):
    """Smallest surface gap of each sphere to a set of spheres.

    Parameters
    ----------
    centres, radii : (n, 3), (n,) arrays
        The spheres measured from, m.
    others, other_radii : (m, 3), (m,) arrays
        The spheres measured to, m.

    Returns
    -------
    (n,) array
        Smallest gap (m), negative for an overlap, inf if m = 0. Rows go in blocks of about
        2^20 pairs, to bound the memory.
    """
    gaps = np.full(len(radii), np.inf)
    if len(other_radii) == 0:
        return gaps
    block = max(1, 2 ** 20 // len(other_radii))
    for start in range(0, len(radii), block):
        rows = slice(start, start + block)
        distance = np.linalg.norm(centres[rows, None, :] - others[None, :, :], axis=2)
        gaps[rows] = np.min(distance - other_radii[None, :], axis=1) - radii[rows]
    return gaps


def outside(upstream_s, across_m, x_m, low_s, half_width_m, x_range_m):
    """Bool array (n,): the points outside the domain.

    The domain: upstream of the plane ``low_s`` (m, the tube's axis or the plate's face less
    d_max), within ``half_width_m`` across the flow and within ``x_range_m`` (lo, hi) along x;
    upstream it is open. ``upstream_s``, ``across_m``, ``x_m``: (n,) arrays, the points'
    upstream coordinate, their distance across the flow (absolute) and their x, m.
    """
    return (upstream_s < low_s) | (across_m > half_width_m) | \
        (x_m < x_range_m[0]) | (x_m > x_range_m[1])


def near_others(points, reach, idx, pos, rad):
    """Bool array (len(idx),): whether each of the points ``points`` (k, 3) m, widened by
    ``reach`` (k,) m, overlaps one of the spheres ``pos`` (n, 3), ``rad`` (n,) m other than
    itself (``idx``, (k,) indices into ``pos``). Rows go in blocks of REACH_BLOCK, to bound the
    memory ((block, n, 3))."""
    near = np.zeros(len(idx), dtype=bool)
    for start in range(0, len(idx), REACH_BLOCK):
        rows = slice(start, start + REACH_BLOCK)
        w = points[rows, None, :] - pos[None, :, :]
        gap2 = np.einsum("ijk,ijk->ij", w, w)
        gap2[np.arange(len(gap2)), idx[rows]] = np.inf  # not itself
        near[rows] = np.any(gap2 < (rad[None, :] + reach[rows, None]) ** 2, axis=1)
    return near


def flight_time_left(height_m, upstream_speed, upstream_gravity, max_flight_s):
    """Time (s) until a free particle ``height_m`` (m) upstream of the domain's downstream plane,
    moving upstream at ``upstream_speed`` (m/s) with gravity ``upstream_gravity`` (m/s^2, its
    upstream component) crosses that plane; at most ``max_flight_s``, and that if nothing
    brings it back."""
    c, b, a = height_m, upstream_speed, 0.5 * upstream_gravity
    if a < 0.0:
        t = (-b - math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
    elif a == 0.0 and b < 0.0:
        t = -c / b
    else:  # nothing brings it back downstream
        t = math.inf
    return min(t, max_flight_s)
