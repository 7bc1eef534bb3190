"""Moves through the target's wall: the test that a deposit's integration went wrong.

A centre that crossed the target's surface where it is built came through it (the plate's
rectangle, the facet tube's wall), or a sphere lies wholly inside the solid cylinder. SI units.
"""

import math

import numpy as np


def crossed_plate(before, after, point, normal, in_plane, half_extents):
    """Bool array (n,): whether each centre's move from ``before`` to ``after`` ((n, 3), m)
    crossed the plate's plane inside its rectangle (``point``, ``normal``, ``in_plane`` (2, 3)
    and ``half_extents`` (2,) m, as the scene's ``plate``): the sphere went through the plate.

    The plate has no thickness, so a centre past its plane got there either through the
    rectangle or round its rim, and only where the centre crossed the plane tells which: a
    centre below the plate and within its footprint may have gone round the rim and under it.
    The move is taken as straight: between two checks a centre moves at most ~1.5 r_min
    (contact.check_steps, rest.speed_limit), so one rolling round the rim turns less than half a
    turn about it, and the chord of such an arc crosses the plane on the arc's side of the rim.
    """
    s0, s1 = (before - point) @ normal, (after - point) @ normal
    crossed = (s0 > 0.0) != (s1 > 0.0)
    fraction = np.where(crossed, s0 / np.where(crossed, s0 - s1, 1.0), 0.0)
    at = before + fraction[:, None] * (after - before)
    return crossed & np.all(np.abs((at - point) @ in_plane.T) <= half_extents, axis=1)


def crossed_tube_wall(before, after, radius_m, x_range, sector_rad):
    """Bool array (n,): whether each centre's move from ``before`` to ``after`` ((n, 3), m)
    crossed the cylinder of radius ``radius_m`` about the x axis where a wall is built: x in
    ``x_range`` (m) and the angle (facetCylinder's, from -z towards +y) in ``sector_rad``
    (lo, hi), so not through an open tube end or the open back of a sector.

    The move is taken as straight, as in crossed_plate; the chord of an arc round the rim of an
    end or a sector edge crosses the cylinder on the arc's side of it.
    """
    q0, q1 = before[:, 1:], after[:, 1:]
    step = q1 - q0
    c0 = np.einsum("ij,ij->i", q0, q0) - radius_m ** 2
    c1 = np.einsum("ij,ij->i", q1, q1) - radius_m ** 2
    crossed = (c0 < 0.0) != (c1 < 0.0)
    a = np.where(crossed, np.einsum("ij,ij->i", step, step), 1.0)
    b = np.einsum("ij,ij->i", q0, step)
    root = np.sqrt(np.maximum(b * b - a * c0, 0.0))
    # |q0 + f step| = radius has one root in [0, 1]: the first one coming in, the second going out
    fraction = np.where(crossed, (-b + np.where(c0 < 0.0, root, -root)) / a, 0.0)
    at = before + fraction[:, None] * (after - before)
    lo, hi = sector_rad
    angle = np.arctan2(at[:, 1], -at[:, 2])
    in_sector = np.mod(angle - lo, 2.0 * math.pi) <= hi - lo
    return crossed & in_sector & (at[:, 0] >= x_range[0]) & (at[:, 0] <= x_range[1])


def inside_capsule(points, depth_m, radius_m, x_range):
    """Bool array (n,): whether each point (n, 3) m lies deeper than ``depth_m`` (n,) inside
    the capsule of radius ``radius_m`` round the x axis between ``x_range`` (the smooth
    cylinder with its round ends)."""
    axial = np.clip(points[:, 0], x_range[0], x_range[1])
    distance = np.hypot(np.hypot(points[:, 1], points[:, 2]), points[:, 0] - axial)
    return distance < radius_m - depth_m


def clearance(point, target, plate):
    """Distance (m) of ``point`` (3,) from the target's surface: the tube's cylinder or the
    plate's plane (edges ignored, so never more than the true clearance). ``target``: the
    scene's description (scene.json's "target"); ``plate``: its (point, normal, ...) or None."""
    if target["type"] == "tube":
        return float(np.hypot(point[1], point[2])) - target["radius"]
    plate_point, normal = plate[:2]
    return float((point - plate_point) @ normal)
