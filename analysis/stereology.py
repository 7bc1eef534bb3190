"""Stereology of sections: specific surface, mean chord lengths, contiguity.

Two estimators of the specific surface S_V (solid surface area per unit deposit volume, 1/m),
both exact for an isotropic structure (Underwood, Quantitative Stereology, 1970):

- from the perimeter per unit area of a section: S_V = (4 / pi) L_A, with L_A computed exactly
  from the section's disks (the arcs of their circles not covered by another disk);
- from intercept counts: S_V = 2 P_L, with P_L the number of solid/pore boundary crossings per
  unit length of test line, counted on the image rows and columns.

Chords are the runs of one phase along the test lines (rows and columns of the image): the mean
solid chord and the mean pore chord, in metres. Only complete chords count: a run cut by the
edge of the region or of the image is left out.

Contiguity (Gurland 1958) is the fraction of the particles' perimeter shared with other
particles: C = 2 L_ss / (2 L_ss + L_sp), with L_ss the length of particle-particle boundary (the
common chords of overlapping disks) and L_sp the solid-pore boundary (exposed arcs). It is 0 for
disks that merely touch, and grows with the overlaps (sintering, or DEM contact overlaps).
"""

import math

import numpy as np

# Test-line directions of the image: rows (along a) and columns (along b).
_DIRECTIONS = ("rows", "columns")


def disk_boundaries(disk_centres_m, disk_radii_m):
    """Exposed perimeter and shared chords of a union of disks, exact.

    Parameters
    ----------
    disk_centres_m : (m, 2) float
    disk_radii_m : (m,) float

    Returns
    -------
    exposed_m : (m,) float
        Length of each disk's circle not inside another disk, m.
    shared_m : (m,) float
        Half the total length of the common chords of each disk with the disks it overlaps
        (each chord counted half for each of its two disks), m. Chords are not clipped by third
        disks; with small overlaps, as in DEM packings, those corrections are negligible.
    """
    from scipy.spatial import cKDTree

    m = len(disk_radii_m)
    exposed = 2.0 * np.pi * disk_radii_m.astype(float)
    shared = np.zeros(m)
    if m < 2:
        return exposed, shared
    pairs = cKDTree(disk_centres_m).query_pairs(2.0 * float(np.max(disk_radii_m)),
                                                output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    delta = disk_centres_m[j] - disk_centres_m[i]
    dist = np.hypot(delta[:, 0], delta[:, 1])
    ri, rj = disk_radii_m[i], disk_radii_m[j]
    overlap = dist < ri + rj
    i, j, delta, dist, ri, rj = (v[overlap] for v in (i, j, delta, dist, ri, rj))
    # Intervals of angle on circle `own` covered by disk `other`, both ways round each pair.
    own = np.concatenate([i, j])
    r_own, r_other = np.concatenate([ri, rj]), np.concatenate([rj, ri])
    d = np.concatenate([dist, dist])
    phi = np.concatenate([np.arctan2(delta[:, 1], delta[:, 0]),
                          np.arctan2(-delta[:, 1], -delta[:, 0])])
    swallowed = d + r_own <= r_other
    partial = (d + r_other > r_own) & ~swallowed
    exposed[own[swallowed]] = 0.0
    cos_half = (r_own[partial] ** 2 + d[partial] ** 2 - r_other[partial] ** 2) / (
        2.0 * r_own[partial] * d[partial])
    half = np.arccos(np.clip(cos_half, -1.0, 1.0))
    chord = 2.0 * r_own[partial] * np.sin(half)
    np.add.at(shared, own[partial], 0.5 * chord)
    covered = _covered_angle(own[partial], np.mod(phi[partial] - half, 2 * np.pi), 2 * half, m)
    alive = exposed > 0.0
    exposed[alive] = disk_radii_m[alive] * (2.0 * np.pi - covered[alive])
    return exposed, shared


def _covered_angle(owner, start, width, m):
    """Total angle covered by the union of arcs [start, start + width) per owner (m,), rad."""
    two_pi = 2.0 * np.pi
    # Split arcs that wrap past 2 pi, then sort by (owner, start) and sweep.
    wraps = start + width > two_pi
    owner = np.concatenate([owner, owner[wraps]])
    lo = np.concatenate([start, np.zeros(np.count_nonzero(wraps))])
    hi = np.concatenate([np.minimum(start + width, two_pi), start[wraps] + width[wraps] - two_pi])
    # Offsetting each owner's angles by 10 * owner (10 > 2 pi) keeps owners apart in one sweep.
    lo, hi = lo + 10.0 * owner, hi + 10.0 * owner
    order = np.lexsort((lo, owner))
    owner, lo, hi = owner[order], lo[order], hi[order]
    reach = np.maximum.accumulate(hi)
    before = np.concatenate([[-np.inf], reach[:-1]])
    first = np.concatenate([[True], owner[1:] != owner[:-1]])
    before[first] = -np.inf
    gain = hi - np.maximum(lo, before)
    return np.bincount(owner, weights=np.maximum(gain, 0.0), minlength=m)


def perimeter_stereology(disk_centres_m, disk_radii_m, counted, region_area_m2):
    """S_V from the exact perimeter, and contiguity, of the disks ``counted``.

    Parameters
    ----------
    disk_centres_m, disk_radii_m : (m, 2), (m,) float
        Every disk of the section (neighbours outside the region still cover arcs).
    counted : (m,) bool
        Disks that belong to the region (e.g. centre inside it): their perimeters are summed.
    region_area_m2 : float
        Area of the region, m^2.

    Returns
    -------
    dict
        ``perimeter_per_area_per_m`` (L_A), ``specific_surface_per_m`` (4/pi L_A) and
        ``contiguity`` (None when the counted disks have no boundary at all).
    """
    exposed, shared = disk_boundaries(disk_centres_m, disk_radii_m)
    l_sp = float(np.sum(exposed[counted]))
    l_ss = float(np.sum(shared[counted]))
    l_a = l_sp / region_area_m2
    total = 2.0 * l_ss + l_sp
    return {"perimeter_per_area_per_m": l_a, "specific_surface_per_m": 4.0 / math.pi * l_a,
            "contiguity": (2.0 * l_ss / total) if total > 0 else None}


def _runs(labels, region):
    """Runs of equal value along the last axis of an int8 image.

    Returns (value, length, left, right, in_region): each run's value and length in px, the
    values just before and after it (-2 at the image edge), and whether its first pixel is in
    ``region``.
    """
    n_rows, n = labels.shape
    padded = np.full((n_rows, n + 2), -2, dtype=np.int8)
    padded[:, 1:-1] = labels
    flat = padded.ravel()
    inside = np.zeros((n_rows, n + 2), dtype=bool)
    inside[:, 1:-1] = region
    change = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    starts, ends = change[:-1], change[1:]
    keep = flat[starts] != -2
    starts, ends = starts[keep], ends[keep]
    return flat[starts], ends - starts, flat[starts - 1], flat[ends], inside.ravel()[starts]


def intercept_stereology(solid, region, px_m):
    """Intercept counts and chord lengths on the image rows and columns.

    Parameters
    ----------
    solid, region : (n_b, n_a) bool
        Section image (solid True) and the deposit region.
    px_m : float
        Pixel side, m.

    Returns
    -------
    dict
        ``intercepts_per_m`` (P_L, both directions pooled), ``specific_surface_intercept_per_m``
        (2 P_L), ``mean_solid_chord_m`` and ``mean_pore_chord_m`` (None where no complete chord
        was found), and ``per_direction``: the same counts per direction.
    """
    # 1 solid (in the region or not: a particle cut by the region's side keeps its whole chord),
    # 0 pore in the region, -1 pore outside the region.
    labels = np.where(solid, np.int8(1), np.where(region, np.int8(0), np.int8(-1)))
    line_px = int(np.count_nonzero(region))
    if line_px == 0:
        raise ValueError("the deposit region of the section is empty (no solid above the wall)")
    counts = {}
    for name, image, inside in zip(_DIRECTIONS, (labels, labels.T), (region, region.T)):
        value, length, left, right, first_in = _runs(np.ascontiguousarray(image),
                                                     np.ascontiguousarray(inside))
        complete_solid = (value == 1) & first_in & (left != -2) & (right != -2)
        complete_pore = (value == 0) & (left == 1) & (right == 1)
        counts[name] = np.array([
            _crossings(image == 1, inside), line_px, np.count_nonzero(complete_solid),
            np.sum(length[complete_solid]), np.count_nonzero(complete_pore),
            np.sum(length[complete_pore])], dtype=np.int64)
    out = _chord_summary(sum(counts.values()), px_m)
    out["per_direction"] = {name: _chord_summary(c, px_m) for name, c in counts.items()}
    return out


def _crossings(solid, region):
    """Solid/non-solid boundaries between neighbours along the last axis, the solid side in the
    region (the deposit's outer surface counts: it is solid surface too)."""
    a, b = solid[:, :-1], solid[:, 1:]
    return int(np.count_nonzero(a & ~b & region[:, :-1]) + np.count_nonzero(~a & b & region[:, 1:]))


def _chord_summary(counts, px_m):
    """P_L, 2 P_L and mean chords from (crossings, line px, solid chords, solid px, pore chords,
    pore px)."""
    crossings, line_px, n_solid, solid_px, n_pore, pore_px = (int(c) for c in counts)
    p_l = crossings / (line_px * px_m)
    return {"intercepts_per_m": p_l, "specific_surface_intercept_per_m": 2.0 * p_l,
            "mean_solid_chord_m": solid_px * px_m / n_solid if n_solid else None,
            "mean_pore_chord_m": pore_px * px_m / n_pore if n_pore else None}
