"""Porosity of a deposit: in a section, against distance from the wall, and in bulk (3-D).

The deposit region of a section is the set of points between the target's surface and the
deposit's outer envelope: a point at along-wall position s and wall distance d belongs to it when
0 <= d <= H(s), H(s) being the largest wall distance of solid at that s (the envelope, per bin of
s). Pores under an overhang are inside; the free space above the envelope is not. Porosity is
the pore fraction of that region.

Bulk 3-D porosity integrates sections over the axis normal to them (Cavalieri): solid and region
areas of equally spaced parallel sections (midpoint rule) give their volumes up to a common
factor, and phi = 1 - V_solid / V_region. A 3-D column under the deposit's height map is the
same column as in the section that contains it, so this is the porosity under the 3-D envelope.

``box_porosity`` is the classic estimator for a box inside a packing: the volume of the spheres
whose centres lie in the box (less the lens volumes of overlapping pairs) over the box volume;
exact for a lattice whose box holds whole cells.
"""

import numpy as np

from analysis.packing import contact_pairs
from analysis.sections import (check_window, pixel_centres, plane_cuts, rasterise_disks,
                               section_disks)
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


def region_porosity(solid, region):
    """Pore fraction of ``region`` (bool images of one shape); ValueError if the region is empty."""
    n = int(np.count_nonzero(region))
    if n == 0:
        raise ValueError("the deposit region of the section is empty (no solid above the wall)")
    return 1.0 - np.count_nonzero(solid & region) / n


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


def bulk_porosity(centres_m, radii_m, target, axis, values_m, window_m, px_m, s_range_m=None):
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
    window_m, px_m, s_range_m
        As for ``section_region``.

    Returns
    -------
    dict
        ``porosity``, ``solid_volume_fraction``, ``sections`` (k) and ``region_area_m2`` (the
        sum of the sections' region areas).
    """
    check_window(window_m, px_m)
    solid_px = region_px = 0
    for value in values_m:
        if not plane_cuts(centres_m, radii_m, axis, value):
            continue  # a plane through no sphere (at most touching points) adds no area
        sec = section_region(centres_m, radii_m, target, axis, float(value), window_m, px_m,
                             s_range_m)
        region_px += int(np.count_nonzero(sec["region"]))
        solid_px += int(np.count_nonzero(sec["solid"] & sec["region"]))
    if region_px == 0:
        raise ValueError("no deposit region in any of the %d bulk sections" % len(values_m))
    return {"porosity": 1.0 - solid_px / region_px, "solid_volume_fraction": solid_px / region_px,
            "sections": len(values_m), "region_area_m2": region_px * px_m ** 2}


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
