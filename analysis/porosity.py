"""Porosity of a deposit: in a section, against distance from the wall, and in bulk (3-D).

The deposit region of a section is the set of points between the target's surface and the
deposit's outer envelope: a point at along-wall position s and wall distance d belongs to it when
0 <= d <= H(s), H(s) being the largest wall distance of solid at that s (the envelope, per bin of
s). Pores under an overhang are inside; the free space above the envelope is not. Porosity is
the pore fraction of that region, computed from the exact disks (``exact_section_areas``: the
disks' union by Green's theorem, the region under their upper envelope in closed form); the
raster images (``section_region``) serve the contours, chords and the profile against wall
distance.

Bulk 3-D porosity integrates sections over the axis normal to them (Cavalieri): solid and region
areas of equally spaced parallel sections (midpoint rule) give their volumes up to a common
factor, and phi = 1 - V_solid / V_region. A 3-D column under the deposit's height map is the
same column as in the section that contains it, so this is the porosity under the 3-D envelope.

``box_porosity`` is the classic estimator for a box inside a packing: the volume of the spheres
whose centres lie in the box (less the lens volumes of overlapping pairs) over the box volume;
exact for a lattice whose box holds whole cells.
"""

import math

import numpy as np

from analysis.packing import contact_pairs
from analysis.sections import (AXES, pixel_centres, plane_cuts, rasterise_disks,
                               section_disks, union_area)
from analysis.surface import wall_coordinates


def section_wall_coordinates(target, axis, value_m, window_m, px_m, shape):
    """Wall coordinates of every pixel centre of a section image.

    Returns
    -------
    s_m, d_m : (n_b, n_a) float32
        Along-wall position and wall distance, m (float32: its 6e-8 relative precision is far
        below a pixel for images of at most a few thousand pixels a side).
    """
    a, b = pixel_centres(window_m, px_m, shape)
    s, d = wall_coordinates(target, axis, value_m, a[None, :], b[:, None])
    return (np.broadcast_to(s, shape).astype(np.float32),
            np.broadcast_to(d, shape).astype(np.float32))


def deposit_region(solid, s_m, d_m, bin_m, s_range_m=None):
    """The deposit region of a section and its envelope.

    Parameters
    ----------
    solid : (n_b, n_a) bool
        Section image, solid True.
    s_m, d_m : (n_b, n_a) float
        Wall coordinates of the pixel centres, m (``section_wall_coordinates``).
    bin_m : float
        Width of the bins of s over which the envelope is taken, m (the pixel size, normally).
    s_range_m : (2,) floats, optional
        Keep only s in [lo, hi] (e.g. the plate away from its edges).

    Returns
    -------
    region : (n_b, n_a) bool
        Pixels with 0 <= d <= H(s) in a bin that holds solid.
    envelope_m : (n_bins,) float
        H per bin (NaN where the bin holds no solid); bin k covers s0 + (k +- 1/2) bin.
    s0_m : float
        Centre of the first bin (the smallest s), m.
    """
    inside = d_m >= 0.0
    if s_range_m is not None:
        inside &= (s_m >= s_range_m[0]) & (s_m <= s_range_m[1])
    s0 = float(np.min(s_m))
    # Bins are centred on s0 + k bin: image columns, whose centres are exactly a pixel apart,
    # then fall one to a bin however (s - s0) / bin rounds.
    bins = np.rint((s_m - s0) / bin_m).astype(np.int64)
    n_bins = int(bins.max()) + 1
    keep = solid & inside
    envelope = np.full(n_bins, -np.inf)
    np.maximum.at(envelope, bins[keep], d_m[keep].astype(float))
    region = inside & (d_m <= envelope[bins])
    envelope[~np.isfinite(envelope)] = np.nan
    return region, envelope, s0


def porosity_profile(solid, region, d_m, bin_m):
    """Porosity against distance from the wall.

    Parameters
    ----------
    solid, region : (n_b, n_a) bool
    d_m : (n_b, n_a) float
        Wall distance of each pixel, m.
    bin_m : float
        Bin width in d, m.

    Returns
    -------
    dict
        ``distance_m`` bin centres, ``porosity`` per bin, ``pixels`` and ``solid_pixels``
        (region pixels and solid ones per bin), lists over the bins from the wall up to the
        highest region pixel; bins without region pixels are left out (no NaN).
    """
    d = d_m[region]
    if d.size == 0:
        raise ValueError("the deposit region of the section is empty (no solid above the wall)")
    k = (d / bin_m).astype(np.int64)
    total = np.bincount(k)
    solid_count = np.bincount(k, weights=solid[region], minlength=total.size)
    used = np.flatnonzero(total)
    return {"distance_m": ((used + 0.5) * bin_m).tolist(),
            "porosity": (1.0 - solid_count[used] / total[used]).tolist(),
            "pixels": total[used].tolist(), "solid_pixels": solid_count[used].astype(int).tolist()}


def pool_profiles(profiles, bin_m):
    """Pool ``porosity_profile`` results of several sections (same bin width) bin by bin."""
    total, solid = {}, {}
    for prof in profiles:
        for d, n, n_solid in zip(prof["distance_m"], prof["pixels"], prof["solid_pixels"]):
            k = int(round(d / bin_m - 0.5))
            total[k] = total.get(k, 0) + n
            solid[k] = solid.get(k, 0) + n_solid
    bins = sorted(total)
    return {"distance_m": [(k + 0.5) * bin_m for k in bins],
            "porosity": [1.0 - solid[k] / total[k] for k in bins],
            "pixels": [total[k] for k in bins], "solid_pixels": [solid[k] for k in bins]}


def section_region(centres_m, radii_m, target, axis, value_m, window_m, px_m, s_range_m=None):
    """Image, wall coordinates and deposit region of one section (see ``deposit_region``).

    The envelope is taken per pixel-wide bin of s: image columns for a plate; for a tube, wedges
    one pixel wide at the deposit's outer edge (a pixel wide at the wall, they would span
    (R + H) / R pixels at the top, H the deposit's thickness, and coarsen the envelope there).

    Returns
    -------
    dict with ``solid``, ``region`` (bool images), ``s_m``, ``d_m`` (float32 images),
    ``envelope_m``, ``s0_m``, ``bin_m`` (bin width in s), ``disk_centres_m``, ``disk_radii_m``.
    """
    disk_c, disk_r, _ = section_disks(centres_m, radii_m, axis, value_m)
    solid = rasterise_disks(disk_c, disk_r, window_m, px_m)
    s, d = section_wall_coordinates(target, axis, value_m, window_m, px_m, solid.shape)
    bin_m = px_m
    if target["type"] == "tube":
        _, d_c = wall_coordinates(target, axis, value_m, disk_c[:, 0], disk_c[:, 1])
        outer = max(0.0, float(np.max(d_c + disk_r)))
        bin_m = px_m * target["radius"] / (target["radius"] + outer)
    region, envelope, s0 = deposit_region(solid, s, d, bin_m, s_range_m)
    return {"solid": solid, "region": region, "s_m": s, "d_m": d, "envelope_m": envelope,
            "s0_m": s0, "bin_m": bin_m, "disk_centres_m": disk_c, "disk_radii_m": disk_r}


def bulk_porosity(centres_m, radii_m, target, axis, values_m, s_range_m):
    """Bulk porosity of the deposit from parallel sections (Cavalieri, midpoint rule).

    Parameters
    ----------
    centres_m, radii_m : (n, 3), (n,) float
        The packing, m.
    target : dict
        Checked target.
    axis : {'x', 'y', 'z'}
    values_m : (k,) float
        Equally spaced section positions, the midpoints of k equal slabs of the analysed volume.
    s_range_m : (2,) floats
        The wall range, m.

    Returns
    -------
    dict
        ``porosity``, ``solid_volume_fraction``, ``sections`` (k) and ``region_area_m2`` (the
        sum of the sections' region areas). Each section's areas are exact
        (``exact_section_areas``): the error is the midpoint rule's alone.
    """
    solid = region = 0.0
    for value in values_m:
        if not plane_cuts(centres_m, radii_m, axis, value):
            continue  # a plane through no sphere (at most touching points) adds no area
        s, r = exact_section_areas(centres_m, radii_m, target, axis, float(value), s_range_m)
        solid, region = solid + s, region + r
    if region == 0.0:
        raise ValueError("no deposit region in any of the %d bulk sections" % len(values_m))
    fraction = min(solid / region, 1.0)   # a region full of solid: rounding must not pass 1
    return {"porosity": 1.0 - fraction, "solid_volume_fraction": fraction,
            "sections": len(values_m), "region_area_m2": region}


def lens_volumes(distance_m, r1_m, r2_m):
    """Volume of the intersection of two spheres at centre distance d (arrays), m^3.

    0 when they do not overlap; the smaller sphere's volume when one holds the other.
    """
    d, r1, r2 = (np.asarray(v, dtype=float) for v in (distance_m, r1_m, r2_m))
    small = np.minimum(r1, r2)
    out = np.zeros(np.broadcast(d, r1, r2).shape)
    nested = d <= np.abs(r1 - r2)
    out[nested] = 4.0 / 3.0 * np.pi * small[nested] ** 3
    lens = (d < r1 + r2) & ~nested
    dl, a, b = d[lens], r1[lens], r2[lens]
    out[lens] = (np.pi * (a + b - dl) ** 2
                 * (dl ** 2 + 2 * dl * b - 3 * b ** 2 + 2 * dl * a + 6 * b * a - 3 * a ** 2)
                 / (12.0 * dl))
    return out


def box_porosity(centres_m, radii_m, lo_m, hi_m):
    """Porosity of a box inside a packing: spheres counted by their centres.

    Parameters
    ----------
    centres_m, radii_m : (n, 3), (n,) float
    lo_m, hi_m : (3,) float
        Box corners, m; a centre in [lo, hi) counts.

    Returns
    -------
    float
        1 - (sum of the counted spheres' volumes - overlap lenses) / box volume; a lens counts
        half for each of its two spheres that is in the box.
    """
    lo, hi = np.asarray(lo_m, float), np.asarray(hi_m, float)
    if not np.all(hi > lo):
        raise ValueError("box %r..%r: every hi must exceed lo" % (list(lo), list(hi)))
    inside = np.all((centres_m >= lo) & (centres_m < hi), axis=1)
    solid = 4.0 / 3.0 * np.pi * float(np.sum(radii_m[inside] ** 3))
    i, j, dist = contact_pairs(centres_m, radii_m, rel_tol=0.0)
    weight = 0.5 * (inside[i].astype(float) + inside[j])
    solid -= float(np.sum(weight * lens_volumes(dist, radii_m[i], radii_m[j])))
    return 1.0 - solid / float(np.prod(hi - lo))


# --- exact areas of the deposit region ------------------------------------------------------


def _segment_area(x, r):
    """Integral of sqrt(r^2 - u^2) du from 0 to x (|x| <= r; arrays), m^2.

    Written with atan2 of the half-chord w = sqrt((r - x)(r + x)) rather than asin(x / r):
    near x = +-r the two terms then cancel as they should; asin of a rounded ratio near 1 errs
    by sqrt(1e-16), a 1e-8 relative error in the area.
    """
    x = np.clip(x, -r, r)
    w = np.sqrt(np.maximum((r - x) * (r + x), 0.0))
    return 0.5 * (x * w + r * r * np.arctan2(x, w))


def circle_crossings(centres_m, radii_m):
    """The points where the circles of overlapping disks cross, (k, 2), m."""
    from scipy.spatial import cKDTree

    if len(radii_m) < 2:
        return np.zeros((0, 2))
    pairs = cKDTree(centres_m).query_pairs(2.0 * float(radii_m.max()), output_type="ndarray")
    c1, c2 = centres_m[pairs[:, 0]], centres_m[pairs[:, 1]]
    r1, r2 = radii_m[pairs[:, 0]], radii_m[pairs[:, 1]]
    delta = c2 - c1
    dist = np.hypot(delta[:, 0], delta[:, 1])
    cross = (dist < r1 + r2) & (dist > np.abs(r1 - r2))
    c1, r1, r2, delta, dist = c1[cross], r1[cross], r2[cross], delta[cross], dist[cross]
    along = (dist ** 2 + r1 ** 2 - r2 ** 2) / (2.0 * dist)
    half = np.sqrt(np.maximum(r1 ** 2 - along ** 2, 0.0))
    unit = delta / dist[:, None]
    foot = c1 + along[:, None] * unit
    normal = np.column_stack([-unit[:, 1], unit[:, 0]]) * half[:, None]
    return np.vstack([foot + normal, foot - normal])


def envelope_integral(lo, hi, breaks, clip, height, integral):
    """Integral over ``clip`` of the upper envelope max(0, max_i h_i(x)) of arcs.

    Arc i is defined on [lo_i, hi_i]. Between consecutive points of ``breaks`` and the arcs'
    ends no two arcs cross and none crosses 0 (the caller's ``breaks`` hold every crossing),
    so one arc is on top over each piece: the one highest at the piece's middle.

    Parameters
    ----------
    lo, hi : (m,) float
    breaks : (k,) float
    clip : (float, float)
    height : callable(arc (p,) int, x (p,) float) -> (p,) float
    integral : callable(arc, x1, x2) -> integral of h_arc from x1 to x2

    Returns
    -------
    float
    """
    a, b = clip
    events = np.unique(np.clip(np.concatenate([lo, hi, breaks, [a, b]]), a, b))
    if len(events) < 2 or len(lo) == 0:
        return 0.0
    mids = 0.5 * (events[:-1] + events[1:])
    first = np.searchsorted(mids, lo)
    counts = np.maximum(np.searchsorted(mids, hi) - first, 0)
    arc = np.repeat(np.arange(len(lo)), counts)
    piece = first[arc] + (np.arange(arc.size) - (np.cumsum(counts) - counts)[arc])
    h = height(arc, mids[piece])
    order = np.lexsort((h, piece))
    arc, piece, h = arc[order], piece[order], h[order]
    top = np.append(piece[1:] != piece[:-1], True) & (h > 0.0)
    arc, piece = arc[top], piece[top]
    return float(np.sum(integral(arc, events[piece], events[piece + 1])))


def plate_region_areas(s_m, t_m, radii_m, s_range_m):
    """Solid and region areas of a plate's section, exact.

    Parameters
    ----------
    s_m, t_m : (m,) float
        Disk centres along the plate and in-plane distance above it, m.
    radii_m : (m,) float
    s_range_m : (float, float)

    Returns
    -------
    (float, float)
        The disks' union over s in the range and t >= 0; the area under their upper envelope
        over the range, m^2.
    """
    lo, hi = s_range_m
    xy = np.column_stack([s_m, t_m])
    solid = union_area(xy, radii_m, [[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0]], [-lo, hi, 0.0])
    floor = np.abs(t_m) < radii_m
    zero = np.sqrt(np.maximum(radii_m[floor] ** 2 - t_m[floor] ** 2, 0.0))
    breaks = np.concatenate([circle_crossings(xy, radii_m)[:, 0], s_m[floor] - zero,
                             s_m[floor] + zero])

    def height(k, x):
        return t_m[k] + np.sqrt(np.maximum(radii_m[k] ** 2 - (x - s_m[k]) ** 2, 0.0))

    def integral(k, x1, x2):
        r = radii_m[k]
        return (t_m[k] * (x2 - x1) + _segment_area(x2 - s_m[k], r)
                - _segment_area(x1 - s_m[k], r))

    region = envelope_integral(s_m - radii_m, s_m + radii_m, breaks, (lo, hi), height, integral)
    return solid, region


def tube_region_areas(theta, rho_m, radii_m, tube_radius_m, theta_range):
    """Solid and region areas of a tube's section, exact.

    Parameters
    ----------
    theta, rho_m : (m,) float
        Disk centres in polar coordinates about the tube's axis (rad, m).
    radii_m : (m,) float
    tube_radius_m : float
    theta_range : (float, float)
        Within [-pi, pi]; the whole turn when its length is 2 pi.

    Returns
    -------
    (float, float)
        The disks' union outside the tube within the angles; the area between the wall and
        the farthest point of solid on each ray from the axis, m^2.
    """
    R = tube_radius_m
    xy = np.column_stack([rho_m * np.cos(theta), rho_m * np.sin(theta)])
    lo, hi = theta_range
    if hi - lo >= 2.0 * math.pi * (1.0 - 1e-12):
        wedges = [None]
    else:
        # a wedge wider than a half turn is not convex: cut it in two halves that are
        cuts = np.linspace(lo, hi, 2 if hi - lo <= math.pi else 3)
        wedges = list(zip(cuts[:-1], cuts[1:]))
    solid = 0.0
    for wedge in wedges:
        normals = [] if wedge is None else [[math.sin(wedge[0]), -math.cos(wedge[0])],
                                            [-math.sin(wedge[1]), math.cos(wedge[1])]]
        solid += union_area(xy, radii_m, normals or None, [0.0] * len(normals) or None,
                            outside=((0.0, 0.0), R))
    # Rays from the axis: disk k (outside the axis, rho > r) spans theta_k +- asin(r / rho);
    # each disk is also placed a turn up and down, so that the range may wrap round.
    shift = np.repeat([-2.0 * math.pi, 0.0, 2.0 * math.pi], len(theta))
    th, rho, r = np.tile(theta, 3) + shift, np.tile(rho_m, 3), np.tile(radii_m, 3)
    span = np.arcsin(np.clip(r / np.maximum(rho, r), 0.0, 1.0))
    wall = np.vstack([circle_crossings(np.vstack([xy, [[0.0, 0.0]]]),
                                       np.append(radii_m, R)), circle_crossings(xy, radii_m)])
    angles = np.arctan2(wall[:, 1], wall[:, 0])
    breaks = np.concatenate([angles - 2.0 * math.pi, angles, angles + 2.0 * math.pi])

    def height(k, x):
        phi = x - th[k]
        return (rho[k] * np.cos(phi)
                + np.sqrt(np.maximum(r[k] ** 2 - (rho[k] * np.sin(phi)) ** 2, 0.0)) - R)

    def sector(k, phi):
        # (1/2) integral of (rho_far^2 - R^2) dphi, rho_far = p cos + sqrt(r^2 - p^2 sin^2)
        p = rho[k]
        return 0.5 * (0.5 * p * p * np.sin(2.0 * phi) + (r[k] ** 2 - R * R) * phi
                      + 2.0 * _segment_area(p * np.sin(phi), r[k]))

    def integral(k, x1, x2):
        return sector(k, x2 - th[k]) - sector(k, x1 - th[k])

    region = envelope_integral(th - span, th + span, breaks, (lo, hi), height, integral)
    return solid, region


def exact_section_areas(centres_m, radii_m, target, axis, value_m, s_range_m):
    """Solid and region areas of one section of the deposit, exact (m^2, m^2).

    The region is the one of ``section_region`` in the limit of a vanishing pixel: between
    the wall and the deposit's outer envelope over the wall range. Every solid point of the
    range above the wall lies in it, so the solid area is the disks' union over the range.
    """
    disk_c, disk_r, _ = section_disks(centres_m, radii_m, axis, value_m)
    s_c, d_c = wall_coordinates(target, axis, value_m, disk_c[:, 0], disk_c[:, 1])
    if target["type"] == "plate":
        # d is the distance from the plate in 3-D; in the plane it is d / |n in the plane|
        in_plane = math.sqrt(max(1.0 - float(target["normal"][AXES.index(axis)]) ** 2, 0.0))
        return plate_region_areas(s_c, d_c / in_plane, disk_r, s_range_m)
    R = target["radius"]
    return tube_region_areas(s_c / R, d_c + R, disk_r, R, (s_range_m[0] / R, s_range_m[1] / R))
