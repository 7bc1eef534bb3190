"""Planar sections of sphere packings: exact disks, and their raster images.

A plane ``axis = value`` cuts a sphere of radius r whose centre is at distance d < r from it in
an exact disk of radius sqrt(r^2 - d^2). The section's in-plane coordinates are the two other
axes in x, y, z order: (y, z) for an x-plane, (x, z) for a y-plane, (x, y) for a z-plane; they
are called (a, b) below.

Images are bool arrays of shape (rows, cols) = (n_b, n_a), solid True; pixel (i, j) is the
square of side ``px`` whose centre is at ``a = a0 + (j + 0.5) px``, ``b = b0 + (i + 0.5) px``
(row 0 at the low b edge: draw with ``origin="lower"``). A pixel is solid when its centre lies
in a disk, so the set of wrongly classified points lies within px/sqrt(2) of a disk's edge.
"""

import math

import numpy as np

AXES = "xyz"
# Largest default image side, px: keeps a default section near 16 Mpx (16 MB as bool).
MAX_DEFAULT_SIDE = 4096
# Default pixel size over the smallest radius: a disk of the smallest sphere cut through its
# centre spans 20 px, so its area is resolved to about a percent.
DEFAULT_PX_PER_RMIN = 10.0


def in_plane_axes(axis):
    """The two in-plane axis indices (a, b) of the plane normal to ``axis`` ('x', 'y' or 'z')."""
    if axis not in ("x", "y", "z"):
        raise ValueError("plane axis %r: allowed x, y or z" % (axis,))
    k = AXES.index(axis)
    return tuple(i for i in range(3) if i != k)


def parse_plane(text):
    """Parse ``AXIS=VALUE`` (VALUE in metres) into (axis, value)."""
    axis, sep, value = text.partition("=")
    axis = axis.strip().lower()
    try:
        value = float(value)
    except ValueError:
        value = float("nan")
    if not sep or axis not in ("x", "y", "z") or not math.isfinite(value):
        raise ValueError("--plane %r: expected AXIS=VALUE with AXIS x, y or z and VALUE a finite "
                         "number of metres, e.g. x=2.5e-4" % text)
    return axis, value


def plane_cuts(centres_m, radii_m, axis, value_m):
    """True when the plane ``axis = value`` crosses at least one sphere (touching is not)."""
    return bool(np.any(np.abs(centres_m[:, AXES.index(axis)] - value_m) < radii_m))


def section_disks(centres_m, radii_m, axis, value_m):
    """The disks a plane cuts from spheres.

    Parameters
    ----------
    centres_m : (n, 3) float
        Sphere centres, m.
    radii_m : (n,) float
        Sphere radii, m.
    axis : {'x', 'y', 'z'}
        The plane's normal axis.
    value_m : float
        The plane's position on that axis, m.

    Returns
    -------
    disk_centres_m : (m, 2) float
        Disk centres in the in-plane axes (a, b), m.
    disk_radii_m : (m,) float
        Disk radii sqrt(r^2 - d^2), m; only spheres with |d| < r.
    index : (m,) int
        Index of each disk's sphere in the input arrays.

    Raises
    ------
    ValueError
        If the plane misses every sphere.
    """
    k = AXES.index(axis)
    ia, ib = in_plane_axes(axis)
    d = centres_m[:, k] - value_m
    index = np.flatnonzero(np.abs(d) < radii_m)
    if index.size == 0:
        lo = np.min(centres_m[:, k] - radii_m) if len(radii_m) else float("nan")
        hi = np.max(centres_m[:, k] + radii_m) if len(radii_m) else float("nan")
        raise ValueError("plane %s=%g m misses the packing (its spheres span %s in [%g, %g] m)"
                         % (axis, value_m, axis, lo, hi))
    rho = np.sqrt(radii_m[index] ** 2 - d[index] ** 2)
    return centres_m[index][:, [ia, ib]], rho, index


def packing_window(centres_m, radii_m, axis):
    """Extent (a0, a1, b0, b1) of the packing in the in-plane axes of ``axis``, m."""
    ia, ib = in_plane_axes(axis)
    lo = centres_m - radii_m[:, None]
    hi = centres_m + radii_m[:, None]
    return (float(lo[:, ia].min()), float(hi[:, ia].max()),
            float(lo[:, ib].min()), float(hi[:, ib].max()))


def default_px(window_m, r_min_m):
    """Pixel size: r_min / 10, coarsened so the longer image side is at most 4096 px, m."""
    a0, a1, b0, b1 = window_m
    return max(r_min_m / DEFAULT_PX_PER_RMIN, max(a1 - a0, b1 - b0) / MAX_DEFAULT_SIDE)


def check_window(window_m, px_m):
    """Validate a window (a0, a1, b0, b1) and pixel size; return the image shape (n_b, n_a).

    The image covers [a0, a0 + n_a px) x [b0, b0 + n_b px) with n = ceil(width / px): the last
    column or row may reach past a1 or b1 by less than a pixel.
    """
    a0, a1, b0, b1 = (float(v) for v in window_m)
    if not all(math.isfinite(v) for v in (a0, a1, b0, b1)) or a1 <= a0 or b1 <= b0:
        raise ValueError("window %s: expected A0,A1,B0,B1 finite with A0 < A1 and B0 < B1 (m)"
                         % (",".join("%g" % v for v in window_m),))
    if not (math.isfinite(px_m) and px_m > 0.0):
        raise ValueError("pixel size %r m: must be a finite number > 0" % (px_m,))
    # The small slack keeps a width that is a whole number of pixels from gaining a column
    # through rounding of (a1 - a0) / px.
    shape = (int(math.ceil((b1 - b0) / px_m - 1e-9)), int(math.ceil((a1 - a0) / px_m - 1e-9)))
    if shape[0] * shape[1] > 2 ** 28:
        raise ValueError("window %gx%g m at px=%g m is %dx%d px; at most 2^28 px allowed: give a "
                         "larger --px or a smaller --window" % (a1 - a0, b1 - b0, px_m,
                                                              shape[1], shape[0]))
    return shape


def chord_pairs(centre_m, half_width_m, start_m, step_m, n, periodic=False):
    """Every (interval, sample) pair with the sample inside the interval, on a uniform grid.

    The samples are at ``start + (k + 0.5) step`` for k in range(n); interval i is
    [centre_i - half_width_i, centre_i + half_width_i].

    Parameters
    ----------
    centre_m, half_width_m : (m,) float
    start_m, step_m : float
    n : int
    periodic : bool
        Wrap sample indices modulo n (an angle grid) instead of dropping those outside.

    Returns
    -------
    interval : (k,) int
    sample : (k,) int
    offset_m : (k,) float
        Sample position minus the interval's centre (before wrapping).
    """
    lo = np.ceil((centre_m - half_width_m - start_m) / step_m - 0.5)
    hi = np.floor((centre_m + half_width_m - start_m) / step_m - 0.5) + 1
    if not periodic:
        lo, hi = np.clip(lo, 0, n), np.clip(hi, 0, n)
    lo = lo.astype(np.int64)
    counts = np.maximum(hi.astype(np.int64) - lo, 0)
    interval = np.repeat(np.arange(len(centre_m)), counts)
    first = np.cumsum(counts) - counts
    sample = lo[interval] + (np.arange(interval.size) - first[interval])
    offset = start_m + (sample + 0.5) * step_m - centre_m[interval]
    return interval, (sample % n if periodic else sample), offset


def rasterise_disks(disk_centres_m, disk_radii_m, window_m, px_m):
    """Bool image of a union of disks: a pixel is True when its centre is in a disk.

    Parameters
    ----------
    disk_centres_m : (m, 2) float
        Disk centres (a, b), m.
    disk_radii_m : (m,) float
        Disk radii, m.
    window_m : (4,) floats
        (a0, a1, b0, b1), m.
    px_m : float
        Pixel side, m.

    Returns
    -------
    (n_b, n_a) bool
        Solid True. Cost grows with the number of (disk, row) pairs, not with disk areas: each
        chord is written as +1/-1 marks into a difference image, summed along the rows.
    """
    shape = check_window(window_m, px_m)
    a0 = window_m[0]
    disk, row, db = chord_pairs(disk_centres_m[:, 1], disk_radii_m, window_m[2], px_m, shape[0])
    half = np.sqrt(np.maximum(disk_radii_m[disk] ** 2 - db ** 2, 0.0))
    ac = disk_centres_m[disk, 0]
    # Columns j with |a0 + (j + 0.5) px - ac| <= half.
    j0 = np.clip(np.ceil((ac - half - a0) / px_m - 0.5), 0, shape[1]).astype(np.int64)
    j1 = np.clip(np.floor((ac + half - a0) / px_m - 0.5) + 1, 0, shape[1]).astype(np.int64)
    keep = j1 > j0
    width = shape[1] + 1
    marks = (np.bincount(row[keep] * width + j0[keep], minlength=shape[0] * width)
             - np.bincount(row[keep] * width + j1[keep], minlength=shape[0] * width))
    return np.cumsum(marks.reshape(shape[0], width)[:, :-1], axis=1) > 0


def section_image(centres_m, radii_m, axis, value_m, window_m=None, px_m=None):
    """Raster image of the plane ``axis = value`` through a packing.

    Parameters
    ----------
    centres_m : (n, 3) float
    radii_m : (n,) float
    axis : {'x', 'y', 'z'}
    value_m : float
    window_m : (4,) floats, optional
        (a0, a1, b0, b1) in the in-plane axes, m; default the packing's extent.
    px_m : float, optional
        Pixel side, m; default ``default_px`` (r_min / 10, at most 4096 px a side).

    Returns
    -------
    image : (n_b, n_a) bool
        Solid True.
    window_m : tuple
        The window used.
    px_m : float
        The pixel size used.
    """
    disk_c, disk_r, _ = section_disks(centres_m, radii_m, axis, value_m)
    if window_m is None:
        window_m = packing_window(centres_m, radii_m, axis)
    window_m = tuple(float(v) for v in window_m)
    if px_m is None:
        px_m = default_px(window_m, float(np.min(radii_m)))
    return rasterise_disks(disk_c, disk_r, window_m, px_m), window_m, float(px_m)


def pixel_centres(window_m, px_m, shape):
    """Coordinates of the pixel centres: a (n_a,) and b (n_b,), m."""
    a = window_m[0] + (np.arange(shape[1]) + 0.5) * px_m
    b = window_m[2] + (np.arange(shape[0]) + 0.5) * px_m
    return a, b
