"""The target's wall in a section, and the deposit's outer boundary as a profile.

Every position in a section is given two wall coordinates, both in metres:

- ``d``: distance from the target surface, outwards (plate: along its normal; tube: radial
  distance from the axis minus the radius);
- ``s``: position along the wall in the section (plate: along ``normal x section axis``, which
  is +y for a plate facing +z cut by x-planes; tube: arc length ``R theta`` on the tube's
  surface, theta measured from the top (+z) towards +y, in [-pi R, pi R)).

The target is the ``target`` mapping of scene.json: ``{"type": "plate", "point", "normal",
"x_range", "y_range"}`` or ``{"type": "tube", "axis_point", "axis_dir", "radius", "x_range"}``.
Sections of a tube must be perpendicular to its axis, and the tube's axis horizontal.

The outer boundary (the envelope) at s is the largest d of solid on the ray from the wall at s:
for a plate the deposit's height above it, for a tube its radial extent above the wall, and 0
where the ray meets no solid (the boundary is the bare wall there). It is computed exactly from
the section's disks, sampled every ``step`` along the wall over the part of it analysed: a
plate's width less its edge margins, a tube's sector that holds deposit (``deposit_sector``,
narrowed to where the deposit is a layer: ``layer_arc``).
"""

import math

import numpy as np

from analysis.sections import AXES, chord_pairs

_UP = np.array([0.0, 0.0, 1.0])


def _unit(vector, what):
    v = np.asarray(vector, dtype=float)
    norm = float(np.linalg.norm(v)) if v.shape == (3,) else 0.0
    if not (math.isfinite(norm) and norm > 0.0):
        raise ValueError("target %s %r: expected three finite numbers, not all zero"
                         % (what, vector))
    return v / norm


def check_target(target, where="scene.json"):
    """Validate a target mapping; return it with numpy vectors. Raise ValueError naming the key."""
    if not isinstance(target, dict) or target.get("type") not in ("plate", "tube"):
        raise ValueError("%s: 'target' must be a mapping with type 'plate' or 'tube', got %r"
                         % (where, target if not isinstance(target, dict) else target.get("type")))
    keys = (("point", "normal", "x_range", "y_range") if target["type"] == "plate"
            else ("axis_point", "axis_dir", "radius", "x_range"))
    missing = [k for k in keys if k not in target]
    if missing:
        raise ValueError("%s: %s target lacks %s; a %s target needs %s" % (
            where, target["type"], ",".join(missing), target["type"], ",".join(keys)))
    out = dict(target)
    try:
        for key in keys:
            value = np.asarray(target[key], dtype=float)
            size = 1 if key == "radius" else (2 if key.endswith("_range") else 3)
            if value.size != size or not np.all(np.isfinite(value)):
                raise ValueError
            out[key] = float(value) if key == "radius" else value.reshape(size)
    except (TypeError, ValueError):
        raise ValueError("%s: target %s=%r: expected %s finite number(s)"
                         % (where, key, target[key], size)) from None
    for key in keys:
        if key.endswith("_range") and not out[key][0] < out[key][1]:
            raise ValueError("%s: target %s=%r: expected [lo, hi] with lo < hi"
                             % (where, key, target[key]))
    if out["type"] == "plate":
        out["normal"] = _unit(out["normal"], "normal")
    else:
        out["axis_dir"] = _unit(out["axis_dir"], "axis_dir")
        if out["radius"] <= 0.0:
            raise ValueError("%s: target radius=%g m: must be > 0" % (where, out["radius"]))
        if abs(out["axis_dir"][2]) > 1e-9:
            raise ValueError("%s: tube axis_dir %r: the tube axis must be horizontal (z = 0)"
                             % (where, target["axis_dir"]))
    return out


def plate_edges(target):
    """The two edge points (2, 3) of a plate across its width, in the plane x = point's x, m.

    ``y_range`` is taken along the plate's in-plane cross axis c: ``in_plane_axes[1]`` when the
    target gives it (the deposit script does, for plates tilted against an inclined flow), else
    +y projected on the plate; the edge at y is ``point + (y - point . c) c``.
    """
    n = target["normal"]
    if "in_plane_axes" in target:
        c = _unit(target["in_plane_axes"][1], "in_plane_axes[1]")
    else:
        c = np.array([0.0, 1.0, 0.0]) - n[1] * n
        if np.linalg.norm(c) < 1e-9:
            raise ValueError("plate normal %r is along y: give in_plane_axes to say along what "
                             "y_range runs" % list(n))
        c = c / np.linalg.norm(c)
    p = target["point"]
    return np.array([p + (y - float(p @ c)) * c for y in target["y_range"]])



def target_gaps(target, centres_m, radii_m):
    """Gap between each sphere's surface and the target's surface, (n,) m (< 0: overlap).

    The target is finite: a plate is the rectangle of its ``x_range`` (along its first in-plane
    axis, ``in_plane_axes[0]`` or x projected on it) and ``y_range`` (along its cross axis, as
    ``plate_edges``), a tube the side of its cylinder over ``x_range`` along its axis; the
    distance is from a sphere's centre to the nearest point of that surface.
    """
    c = np.asarray(centres_m, float)
    if target["type"] == "plate":
        n = target["normal"]
        edges = plate_edges(target)
        cross = (edges[1] - edges[0]) / np.linalg.norm(edges[1] - edges[0])
        first = (_unit(target["in_plane_axes"][0], "in_plane_axes[0]")
                 if "in_plane_axes" in target else np.eye(3)[0] - n[0] * n)
        first = first / np.linalg.norm(first)
        along = [c @ first, c @ cross]
        ranges = [target["x_range"], target["y_range"]]
        off = [np.maximum(np.maximum(lo - u, u - hi), 0.0) for u, (lo, hi) in zip(along, ranges)]
        normal = (c - target["point"]) @ n
        return np.sqrt(off[0] ** 2 + off[1] ** 2 + normal ** 2) - radii_m
    axis = target["axis_dir"]
    rel = c - target["axis_point"]
    radial = np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1) - target["radius"]
    u = c @ axis
    lo, hi = target["x_range"]
    off = np.maximum(np.maximum(lo - u, u - hi), 0.0)
    return np.sqrt(off ** 2 + radial ** 2) - radii_m


def _frame(target, axis):
    """(origin (3,), e_s (3,), e_d (3,)) for a plate; (axis point, up, side) for a tube."""
    e_axis = np.eye(3)[AXES.index(axis)]
    if target["type"] == "plate":
        e_s = np.cross(target["normal"], e_axis)
        if np.linalg.norm(e_s) < 1e-9:
            raise ValueError("plane %s=const is parallel to the plate: cut the plate with a plane "
                             "containing its normal" % axis)
        return target["point"], e_s / np.linalg.norm(e_s), target["normal"]
    if abs(abs(float(target["axis_dir"] @ e_axis)) - 1.0) > 1e-9:
        raise ValueError("plane %s=const is not perpendicular to the tube axis %r: cut the tube "
                         "across its axis" % (axis, list(target["axis_dir"])))
    side = np.cross(_UP, target["axis_dir"])
    return target["axis_point"], _UP, side / np.linalg.norm(side)


def wall_coordinates(target, axis, value_m, a_m, b_m):
    """Wall coordinates (s, d) of in-plane points (a, b) of the section ``axis = value``.

    Parameters
    ----------
    target : dict
        Checked target (``check_target``).
    axis : {'x', 'y', 'z'}
    value_m : float
    a_m, b_m : arrays of one broadcastable shape
        In-plane coordinates, m (for an image, pass a (1, n_a) row and an (n_b, 1) column).

    Returns
    -------
    s_m, d_m : arrays of the broadcast shape
        Along-wall position and distance from the wall, m.
    """
    k = AXES.index(axis)
    ia, ib = [i for i in range(3) if i != k]
    origin, e1, e2 = _frame(target, axis)
    rel_k = value_m - origin[k]
    da = np.asarray(a_m) - origin[ia]
    db = np.asarray(b_m) - origin[ib]
    u = rel_k * e1[k] + da * e1[ia] + db * e1[ib]
    v = rel_k * e2[k] + da * e2[ia] + db * e2[ib]
    if target["type"] == "plate":
        return u, v
    radius = target["radius"]
    # For a tube e1 is up and e2 the side; the axis component drops out (e1, e2 are normal to it).
    return radius * np.arctan2(v, u), np.hypot(u, v) - radius


def wall_points(target, axis, value_m, s_m):
    """In-plane points (a, b) of the wall (d = 0) at positions ``s`` of the section, m.

    The inverse of ``wall_coordinates`` on the wall: returns (k, 2) for s of shape (k,).
    """
    k = AXES.index(axis)
    ia, ib = [i for i in range(3) if i != k]
    origin, e1, e2 = _frame(target, axis)
    s = np.asarray(s_m, dtype=float)
    if target["type"] == "plate":
        u, v = s, np.zeros_like(s)
    else:
        u, v = target["radius"] * np.cos(s / target["radius"]), target["radius"] * np.sin(
            s / target["radius"])
    rel_k = value_m - origin[k]
    # (u, v) = rel_k (e1[k], e2[k]) + M (da, db): solve for the in-plane offsets
    m = np.array([[e1[ia], e1[ib]], [e2[ia], e2[ib]]])
    rhs = np.stack([u - rel_k * e1[k], v - rel_k * e2[k]])
    da, db = np.linalg.solve(m, rhs)
    return np.column_stack([origin[ia] + da, origin[ib] + db])


def deposit_sector(target, axis, centres_m, radii_m):
    """The arc of a tube's wall that holds deposit: (s_lo, s_hi), arc length on the wall, m.

    Each sphere shades the angles theta_c +- asin(r / rho_c) seen from the axis (rho_c: its
    centre's distance from the axis); the sector is the smallest arc holding every shadow, the
    complement of the largest angle no sphere shades. Where that arc would cross the bottom of
    the tube (theta = +-pi, where s wraps), or no angle is free of deposit, the sector is the
    whole circumference [-pi R, pi R).

    Parameters
    ----------
    target : dict
        Checked tube target.
    axis : {'x', 'y', 'z'}
        The section axis (the tube's).
    centres_m : (n, 3) float
    radii_m : (n,) float

    Returns
    -------
    (float, float)
    """
    k = AXES.index(axis)
    ia, ib = [i for i in range(3) if i != k]
    s_c, d_c = wall_coordinates(target, axis, centres_m[:, k], centres_m[:, ia], centres_m[:, ib])
    radius = target["radius"]
    theta_c = s_c / radius
    half = np.arcsin(np.clip(radii_m / np.maximum(d_c + radius, radii_m), 0.0, 1.0))
    lo, hi = theta_c - half, theta_c + half
    order = np.argsort(lo)
    lo, hi = lo[order], np.maximum.accumulate(hi[order])
    # Free angles: between the reach so far and the next shadow's start, and round the back
    # from the last reach to the first start.
    gaps = np.append(lo[1:] - hi[:-1], lo[0] + 2.0 * math.pi - hi[-1])
    best = int(np.argmax(gaps))
    whole = (-math.pi * radius, math.pi * radius)
    if gaps[best] <= 0.0 or best < len(gaps) - 1:
        # no free angle, or the largest one lies inside [-pi, pi): the deposit wraps the bottom
        return whole
    if lo[0] < -math.pi or hi[-1] >= math.pi:
        return whole
    return float(lo[0] * radius), float(hi[-1] * radius)


def layer_arc(h_m, min_thickness_m, smooth_samples):
    """The samples of a profile where the deposit forms a layer: a slice into ``h_m``'s columns.

    The planes' profiles are averaged, smoothed over ``smooth_samples`` (a moving mean, edges
    held), and the arc kept is the run of samples round the thickest point where that mean
    is at least ``min_thickness``. When no sample reaches it, or the run is narrower than twice
    the smoothing (a lump of a few grains on a patchy layer, not a layer), the whole range is
    kept. Measured: a 300-particle monolayer on a 4 mm tube gave a 7.5 um arc holding no sphere
    centre; the demo's tube_gam03 deposits of sessions 8 and 9 gave arcs of 85 and 60 um (1.4
    and 1.0 d_max) and porosities 0.41 and 0.55 there, and 0.461 and 0.458 over the whole range.

    Parameters
    ----------
    h_m : (k, n) float
        k profiles on one grid of n samples along the wall, m.
    min_thickness_m : float
    smooth_samples : int

    Returns
    -------
    slice
    """
    mean = np.mean(np.atleast_2d(h_m), axis=0)
    width = max(1, min(int(smooth_samples), len(mean)))
    kernel = np.ones(width) / width
    padded = np.pad(mean, (width // 2, width - 1 - width // 2), mode="edge")
    smooth = np.convolve(padded, kernel, mode="valid")
    thick = smooth >= min_thickness_m
    if not thick.any():
        return slice(0, len(mean))
    peak = int(np.argmax(np.where(thick, smooth, -np.inf)))
    thin = np.flatnonzero(~thick)
    lo = int(thin[thin < peak].max()) + 1 if np.any(thin < peak) else 0
    hi = int(thin[thin > peak].min()) if np.any(thin > peak) else len(mean)
    if hi - lo < 2 * width:
        return slice(0, len(mean))
    return slice(lo, hi)


def envelope_profile(disk_centres_m, disk_radii_m, target, axis, value_m, step_m, s_range_m):
    """The outer boundary of target and deposit in a section, sampled every ``step`` along s.

    Parameters
    ----------
    disk_centres_m : (m, 2) float
        Section disks' centres (a, b), m (``sections.section_disks``).
    disk_radii_m : (m,) float
    target : dict
        Checked target.
    axis : {'x', 'y', 'z'}
    value_m : float
        The section plane.
    step_m : float
        Sample spacing along the wall, m (for a tube, arc length on its surface).
    s_range_m : (2,) floats
        The part of the wall sampled, m: samples at ``s_lo + (k + 1/2) step`` for k < n,
        n = floor((s_hi - s_lo) / step). A tube's whole circumference [-pi R, pi R) wraps
        round, with n = ceil(2 pi R / step) and the step shortened to 2 pi R / n; a sector
        (``deposit_sector``) does not wrap.

    Returns
    -------
    s_m : (n,) float
        Sample positions along the wall, m.
    h_m : (n,) float
        Largest distance from the wall of solid on the ray at s, m; 0 where the ray meets no
        disk: there the outer boundary is the bare wall.
    """
    s_lo, s_hi = (float(v) for v in s_range_m)
    periodic = (target["type"] == "tube"
                and s_hi - s_lo >= 2.0 * math.pi * target["radius"] - step_m)
    if periodic:
        # round the whole tube: n samples exactly a turn apart, so index n wraps to 0
        n = max(8, int(math.ceil((s_hi - s_lo) / step_m)))
        step_m = (s_hi - s_lo) / n
    else:
        n = int(math.floor((s_hi - s_lo) / step_m + 1e-9))
    if n < 1:
        raise ValueError("the wall range [%g, %g] m is shorter than one sample step %g m"
                         % (s_lo, s_hi, step_m))
    s_c, d_c = wall_coordinates(target, axis, value_m, disk_centres_m[:, 0],
                                disk_centres_m[:, 1])
    if target["type"] == "plate":
        disk, k, ds = chord_pairs(s_c, disk_radii_m, s_lo, step_m, n)
        top = d_c[disk] + np.sqrt(np.maximum(disk_radii_m[disk] ** 2 - ds ** 2, 0.0))
    else:
        radius = target["radius"]
        rho_c = d_c + radius
        # A ray from the axis at angle theta meets the disk where |rho_c sin(theta - theta_c)|
        # < r; disks lie outside the tube, so rho_c > r and that is |theta - theta_c| < asin(r/rho).
        half = np.arcsin(np.clip(disk_radii_m / np.maximum(rho_c, disk_radii_m), 0.0, 1.0))
        disk, k, dth = chord_pairs(s_c / radius, half, s_lo / radius, step_m / radius, n,
                                   periodic=periodic)
        across = rho_c[disk] * np.sin(dth)
        top = (rho_c[disk] * np.cos(dth)
               + np.sqrt(np.maximum(disk_radii_m[disk] ** 2 - across ** 2, 0.0)) - radius)
    h = np.zeros(n)
    np.maximum.at(h, k, top)
    return s_lo + (np.arange(n) + 0.5) * step_m, h
