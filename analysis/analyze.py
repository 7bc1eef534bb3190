"""The analysis of one run: its packing and scene.json in, analysis.json and figures out.

``analyze_run(run_dir)`` reads ``packing.csv`` (or any packing ``analysis.packing`` reads) and
``scene.json`` (its ``target`` says where the wall is), keeps the deposit (the spheres joined to
the target by chains of contacts, ``deposit_spheres``; the others are counted and left out), and
measures:

- on ``N_PLANES`` sections x = const, spread over the section length at least ``END_MARGIN_DMAX``
  largest diameters from its ends, over the wall range (a plate's width less that margin; the
  arc of a tube where its deposit is a layer): porosity of the deposit region, porosity against
  wall distance, stereology, the box-counting dimension of the pore contours, and the outer
  profile (plate: height above it along y; tube: radial extent against arc length; 0 on bare
  wall), sampled every pixel, with its box-counting and Higuchi dimensions;
- bulk 3-D porosity from ``N_BULK_SECTIONS`` equally spaced sections over the same x range;
- the mean coordination number of the particles in that x range.

Quantities measured on every plane are reported as the mean over the planes with the per-plane
values (a plane that cuts no sphere, or no deposit within the analysed width, is skipped and
listed with the reason). A fractal dimension is one fit of the planes together
(``pooled_contour_fit``, ``pooled_fit``), with each plane's own beside it, and is reported only
when the deposit and the fit pass the rules of docs/analysis.md (a decade of sizes, R^2, D >= 1,
thickness, cover); otherwise it is None with a ``status`` and a one-line ``note``.

Everything is written under temporary names and renamed at the end, so a failed analysis leaves
no half-written files.
"""

import dataclasses
import json
import math
import os

import numpy as np

from analysis import plots, porosity, stereology, surface
from analysis.boxcount import FractalFit, default_sizes, fit_power_law
from analysis.contours import contour_dimension, find_contours
from analysis.packing import connected_to, coordination_number, read_packing, subset
from analysis.profile import profile_dimension
from analysis.sections import (MAX_DEFAULT_SIDE, default_px, packing_window, plane_cuts,
                               section_disks)
from core.deposit_files import FIGURES

N_PLANES = 5
N_BULK_SECTIONS = 16
# Planes stay this many largest diameters from the ends of the section (and of the plate's
# width): the deposit there feels the end of the feed.
END_MARGIN_DMAX = 3.0
# Relative tolerance of a contact: distance <= (r_i + r_j)(1 + tol).
CONTACT_REL_TOL = 1e-3
# The deposit is the spheres joined to the target by chains of contacts; a sphere is in contact
# (with another or with the target) when the gap between the surfaces is at most this fraction
# of the smaller radius. Resting DEM grains overlap (gap < 0: every grain of the YADE reference
# deposit does); the slack admits coordinates rounded in an export (%.6g: 1e-6 relative) and
# codes whose contacts keep a small gap, and leaves out grains in flight, which are far off.
CONNECT_GAP_FRACTION = 0.05
SECTION_AXIS = "x"
# Pore-contour box sizes are fitted from CONTOUR_S_MIN_PX (above the 1-2 px of drawn curves and
# pixel steps, boxcount's own default) to the deposit's mean thickness / THICKNESS_PER_S_MAX:
# the contours fill a band that thick, and boxes approaching its thickness count the band
# (D -> 1 along it), not the contours (docs/fractal-dimension.md: stop near L/8 of the set's
# smaller extent, never fit s >= L/4).
CONTOUR_S_MIN_PX = 4
THICKNESS_PER_S_MAX = 8
# The smallest fitted scale of a deposit's dimensions is a length, not a pixel count: FIT_MIN_RMIN
# times the smallest particle radius (4 px at the default pixel r_min/10). Fitted from a fixed
# number of pixels instead, the band reached further below the grain size at every finer pixel
# and D fell with it: 1.61, 1.51, 1.43, 1.36, 1.31 at r_min/2.5 ... r_min/40 on a 20 000-sphere
# ballistic deposit (benchmarks/analysis_resolution.py). A pixel coarser than r_min/10 cannot
# resolve the band: the fit then starts at CONTOUR_S_MIN_PX (and k = 4 samples), noted.
FIT_MIN_RMIN = 0.4
# Higuchi's lags span a decade from HIGUCHI_MIN_RMIN r_min (lags 1-10 at the default pixel).
HIGUCHI_MIN_RMIN = 0.1
# Counted (and shown) beyond the fit: up to 4x its largest size, at least 64 px.
DISPLAY_SIZE_FACTOR = 4
DISPLAY_MIN_PX = 64
# A dimension is reported only from at least a decade of sizes (over less, a slope is mostly
# the bend between the regimes at either end) whose log-log points lie on a line. Over the
# 8 ladder sizes of a decade, counts bent at the middle from slope 1.1 to 1.3 give R^2 0.998,
# 1.0 to 1.4 0.993, 0.9 to 1.5 0.985: below 0.99 the two halves' slopes differ by ~0.45 or
# more, and no single D describes the range.
MIN_DECADES = 1.0
MIN_R2 = 0.99
# The outer profile is the deposit's surface only where deposit covers the wall: over the
# bare stretches (h = 0) it is the wall's straight line, and a profile mostly bare is a row
# of separate grains whose counts measure the grains' shape and spacing. A tenth bare at most.
MIN_PROFILE_COVER = 0.9
# Margin of the section figure round the deposit region, in largest diameters.
FIGURE_MARGIN_DMAX = 1.0


def load_run(run_dir):
    """Read and check a run directory: (packing, scene dict, checked target, packing path)."""
    if not os.path.isdir(run_dir):
        raise ValueError("%s: not a directory; expected a run directory with packing.csv and "
                         "scene.json" % run_dir)
    scene_path = os.path.join(run_dir, "scene.json")
    packing_path = os.path.join(run_dir, "packing.csv")
    missing = [path for path in (packing_path, scene_path) if not os.path.isfile(path)]
    told = "%s: missing; a run directory holds packing.csv and scene.json"
    # a folder with scene.json and no packing may be a failed run, told as such below
    if missing and missing != [packing_path]:
        raise ValueError(told % missing[0])
    try:
        with open(scene_path) as fh:
            scene = json.load(fh)
    except json.JSONDecodeError as exc:
        raise ValueError("%s line %d: not valid JSON (%s)" % (scene_path, exc.lineno, exc.msg))
    # a run stopped as unstable keeps its last state there, and no packing
    if isinstance(scene, dict) and scene.get("stop_reason") == "unstable":
        raise ValueError("%s is a failed run (unstable: %s), not a deposit; see %s"
                         % (run_dir, scene.get("unstable", {}).get("message"), scene_path))
    if missing:
        raise ValueError(told % packing_path)
    if not isinstance(scene, dict) or "target" not in scene:
        raise ValueError("%s: no 'target' key; scene.json must describe the target (type plate "
                         "or tube, with its geometry)" % scene_path)
    target = surface.check_target(scene["target"], where=scene_path)
    packing = read_packing(packing_path)
    return packing, scene, target, packing_path


def deposit_spheres(packing, target, where):
    """The spheres of the deposit: those joined to the target by chains of contacts.

    Returns (the deposit's Packing, the ids of the spheres left out (k,) int). A sphere touches
    the target, or another sphere, when the gap is at most ``CONNECT_GAP_FRACTION`` of the
    (smaller) radius; ValueError, naming ``where``, when no sphere touches the target.
    """
    gaps = surface.target_gaps(target, packing.centres_m, packing.radii_m)
    on_target = gaps <= CONNECT_GAP_FRACTION * packing.radii_m
    if not on_target.any():
        k = int(np.argmin(gaps / packing.radii_m))
        raise ValueError("%s: no particle touches the %s of scene.json (the nearest, id %d, is "
                         "%.3g m off it; a contact is a gap <= %g radius): the target and the "
                         "packing do not match" % (where, target["type"], packing.ids[k],
                                                   gaps[k], CONNECT_GAP_FRACTION))
    keep = connected_to(packing.centres_m, packing.radii_m, on_target, CONNECT_GAP_FRACTION)
    return subset(packing, keep), packing.ids[~keep]


def _id_list(ids, shown=10):
    """'3, 17, 60' or '3, 17, ... (+40 more)'."""
    text = ", ".join(str(int(i)) for i in ids[:shown])
    return text + (", ... (+%d more)" % (len(ids) - shown) if len(ids) > shown else "")


def plane_positions(x_range_m, d_max_m, n):
    """n planes evenly spread over x_range shrunk by END_MARGIN_DMAX d_max at each end.

    Returns (positions (n,), margin used m): where the range is too short for the margin, the
    margin shrinks to a quarter of the range.
    """
    x0, x1 = x_range_m
    margin = min(END_MARGIN_DMAX * d_max_m, 0.25 * (x1 - x0))
    lo, hi = x0 + margin, x1 - margin
    return lo + (np.arange(n) + 0.5) * (hi - lo) / n, margin


def section_window(packing, target):
    """Window (y0, y1, z0, z1) of the x-sections, m: the packing's extent, and for a plate the
    plate's width and surface too (a tube's spheres rest on it, so its top is inside already)."""
    w = packing_window(packing.centres_m, packing.radii_m, SECTION_AXIS)
    if target["type"] == "tube":
        return w
    edges = surface.plate_edges(target)
    return (min(w[0], edges[:, 1].min()), max(w[1], edges[:, 1].max()),
            min(w[2], edges[:, 2].min()), max(w[3], edges[:, 2].max()))


def wall_range(packing, target, margin_m):
    """The part of the wall first analysed, (s_lo, s_hi) in m: a plate's width less ``margin``
    at each side; the sector of a tube that its spheres shade (``surface.deposit_sector``),
    which ``analyze_run`` then narrows to where the deposit is a layer (``_tube_layer``)."""
    if target["type"] == "tube":
        return surface.deposit_sector(target, SECTION_AXIS, packing.centres_m, packing.radii_m)
    edges = surface.plate_edges(target)
    s = surface.wall_coordinates(target, SECTION_AXIS, edges[:, 0], edges[:, 1], edges[:, 2])[0]
    lo, hi = float(min(s)) + margin_m, float(max(s)) - margin_m
    if hi <= lo:
        raise ValueError("the plate (width %g m) is narrower than twice the edge margin %g m"
                         % (float(max(s) - min(s)), margin_m))
    return lo, hi


def _tube_layer(cuts, sector, min_thickness_m, smooth_m):
    """Narrow a tube's sector to the arc where its deposit is a layer (``surface.layer_arc``:
    the planes' mean profile, smoothed over ``smooth``, at least ``min_thickness`` thick);
    the planes' profiles are cut to it in place. Returns the arc (s_lo, s_hi), m."""
    s = cuts[0]["profile_s_m"]
    step = s[1] - s[0] if len(s) > 1 else sector[1] - sector[0]
    keep = surface.layer_arc(np.array([c["profile_h_m"] for c in cuts]), min_thickness_m,
                             int(round(smooth_m / step)))
    if keep.stop - keep.start == len(s):
        return sector
    for c in cuts:
        c["profile_s_m"], c["profile_h_m"] = c["profile_s_m"][keep], c["profile_h_m"][keep]
    return float(s[keep.start] - 0.5 * step), float(s[keep.stop - 1] + 0.5 * step)


def contour_box_sizes(thickness_px, s_min_px=CONTOUR_S_MIN_PX):
    """Box sizes counted on the pore contours and which of them are fitted.

    Parameters
    ----------
    thickness_px : float
        The deposit's mean thickness, px.
    s_min_px : float
        The smallest fitted box size, px (``fit_lower_bounds``).

    Returns
    -------
    sizes : (k,) int
        Ladder sizes (``boxcount.default_sizes``) from 2 px up to ``DISPLAY_SIZE_FACTOR`` times
        the largest fitted size (at least ``DISPLAY_MIN_PX``): the counts around the fit are
        shown.
    fit_mask : (k,) bool
        ``s_min_px <= s <= thickness / THICKNESS_PER_S_MAX``.
    """
    s_max = thickness_px / THICKNESS_PER_S_MAX
    sizes = default_sizes(max(DISPLAY_SIZE_FACTOR * s_max, DISPLAY_MIN_PX), 1)
    sizes = sizes[sizes >= 2]  # 1-px boxes count the curve's pixels, nothing of its shape
    return sizes, (sizes >= s_min_px - 1e-9) & (sizes <= s_max)


def fit_lower_bounds(r_min_m, px_m):
    """The smallest fitted scales at pixel ``px_m`` for smallest radius ``r_min_m`` (both m).

    Returns
    -------
    dict
        ``contour_s_min_px`` (float, px): FIT_MIN_RMIN r_min, at least CONTOUR_S_MIN_PX;
        ``profile_k_min`` (int, samples): the same length for the profile's box count, at
        least 4; ``higuchi_k`` ((int, int), samples): HIGUCHI_MIN_RMIN r_min (at least 1) to
        ten times it; ``coarse`` (bool): the pixel is too coarse for the band (the bounds are
        then the pixel minima, longer than the band's).
    """
    per_px = r_min_m / px_m
    k_higuchi = max(1, int(round(HIGUCHI_MIN_RMIN * per_px)))
    return {"contour_s_min_px": max(float(CONTOUR_S_MIN_PX), FIT_MIN_RMIN * per_px),
            "profile_k_min": max(4, int(round(FIT_MIN_RMIN * per_px))),
            "higuchi_k": (k_higuchi, 10 * k_higuchi),
            "coarse": FIT_MIN_RMIN * per_px < CONTOUR_S_MIN_PX - 1e-9}


def coarse_pixel_warning(px_m, r_min_m, window_m, default):
    """The one-line warning for a pixel too coarse for the fit bands (``fit_lower_bounds``)."""
    fine = r_min_m / (CONTOUR_S_MIN_PX / FIT_MIN_RMIN)
    why = ("the default pixel is coarsened so the %.3g x %.3g mm window is at most %d px a side"
           % ((window_m[1] - window_m[0]) * 1e3, (window_m[3] - window_m[2]) * 1e3,
              MAX_DEFAULT_SIDE) if default else "--px was given")
    return ("px = %.3g um is coarser than r_min/%g = %.3g um (%s): the fits start at %d px = "
            "%.3g um instead of %g r_min = %.3g um, so the dimensions are not comparable with "
            "those of other deposits; give --px %.3g or less"
            % (px_m * 1e6, r_min_m / fine, fine * 1e6, why, CONTOUR_S_MIN_PX,
               CONTOUR_S_MIN_PX * px_m * 1e6, FIT_MIN_RMIN, FIT_MIN_RMIN * r_min_m * 1e6, fine))


def judge_fit(fit):
    """("ok", None) when a fit means something, else (status, the one-line reason).

    A dimension is reported only when its fitted sizes span at least ``MIN_DECADES`` decades,
    the log-log points lie on a line (R^2 >= ``MIN_R2``) and it is at least 1 (the box-counting
    dimension of a curve or a graph; below it the count sees isolated pieces, not a curve).
    """
    fitted = np.asarray(fit.sizes, float)[np.asarray(fit.fit_mask, bool)]
    decades = math.log10(fitted.max() / fitted.min())
    if decades < MIN_DECADES - 1e-9:
        return "too_few_scales", ("the fitted sizes span %.2f decades, fewer than %g"
                                  % (decades, MIN_DECADES))
    if fit.r2 < MIN_R2:
        return "poor_fit", ("the log-log points are not on a line: R^2 = %.4f < %g (D would be "
                            "%.3f)" % (fit.r2, MIN_R2, fit.dimension))
    if fit.dimension < 1.0:
        return "below_one", ("D = %.3f is below 1, the dimension of any curve: the boxes see "
                             "isolated pieces, not a contour" % fit.dimension)
    return "ok", None


def _plane_disks(packing, x_m, target, s_range, px_m):
    """The disks of one plane and its outer profile over the analysed wall range."""
    disk_c, disk_r, _ = section_disks(packing.centres_m, packing.radii_m, SECTION_AXIS, x_m)
    s, h = surface.envelope_profile(disk_c, disk_r, target, SECTION_AXIS, x_m, px_m, s_range)
    return {"x_m": float(x_m), "disk_centres_m": disk_c, "disk_radii_m": disk_r,
            "profile_s_m": s, "profile_h_m": h}


def _plane(packing, target, cut, window, px_m, s_range, bin_m, sizes, fit_mask, bounds):
    """Everything measured on one plane (and the arrays its figures need)."""
    x_m = cut["x_m"]
    sec = porosity.section_region(packing.centres_m, packing.radii_m, target, SECTION_AXIS, x_m,
                                  window, px_m, s_range)
    solid, region = sec["solid"], sec["region"]
    solid_m2, area_m2 = porosity.exact_section_areas(packing.centres_m, packing.radii_m, target,
                                                     SECTION_AXIS, x_m, s_range)
    if area_m2 == 0.0:
        return None, "no deposit region: no solid above the wall within the analysed width"
    if not region.any():
        return None, ("the deposit region (%.3g um^2) holds no pixel centre at px = %.3g um"
                      % (area_m2 * 1e12, px_m * 1e6))
    s_c, _ = surface.wall_coordinates(target, SECTION_AXIS, x_m, sec["disk_centres_m"][:, 0],
                                      sec["disk_centres_m"][:, 1])
    counted = (s_c >= s_range[0]) & (s_c <= s_range[1])
    # min: rounding (1e-16) must not make a region full of solid slightly negative in porosity
    out = {"x_m": x_m, "porosity": 1.0 - min(solid_m2 / area_m2, 1.0), "region_area_m2": area_m2,
           "mean_thickness_m": float(np.mean(cut["profile_h_m"])),
           "porosity_vs_distance": porosity.porosity_profile(solid, region, sec["d_m"], bin_m)}
    out.update(stereology.perimeter_stereology(sec["disk_centres_m"], sec["disk_radii_m"],
                                               counted, area_m2))
    out.update(stereology.intercept_stereology(solid, region, px_m))
    pores = region & ~solid
    art = {"solid": solid, "region": region, "contours": []}
    if np.count_nonzero(pores):
        # None: counted only (too few scales for a fit, fd_summary says so)
        out["fd_pore_contour"] = (None if fit_mask.sum() < 3 else
                                  _fit_or_reason(contour_dimension, pores, region=region,
                                                 sizes=sizes[fit_mask]))
        art["contours"] = find_contours(pores, region=region)
        rows, cols = np.flatnonzero(region.any(axis=1)), np.flatnonzero(region.any(axis=0))
        crop = np.s_[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
        art["pooled_masks"] = (pores[crop], region[crop])
    else:
        out["fd_pore_contour"] = "no pores in the deposit region"
    s, h = cut["profile_s_m"], cut["profile_h_m"]
    art.update(profile_s=s, profile_h=h)
    out["profile_samples"] = len(s)
    out["fd_surface_profile"] = _fit_or_reason(profile_dimension, s, h, method="boxcount",
                                               k_min=bounds["profile_k_min"])
    k_lo, k_hi = bounds["higuchi_k"]
    out["fd_surface_profile_higuchi"] = _fit_or_reason(profile_dimension, s, h,
                                                       method="higuchi", k_min=k_lo, k_max=k_hi)
    return out, art


def side_by_side(images, gap):
    """2-D bool images laid left to right, ``gap`` empty columns apart, padded at the bottom
    to the tallest: (max h, sum w + gap (k - 1)) bool."""
    height = max(im.shape[0] for im in images)
    out = np.zeros((height, sum(im.shape[1] for im in images) + gap * (len(images) - 1)), bool)
    col = 0
    for im in images:
        out[:im.shape[0], col:col + im.shape[1]] = im
        col += im.shape[1] + gap
    return out


def pooled_contour_fit(masks, sizes, fit_mask):
    """Box counts of the planes' pore contours together, and their fit.

    The planes' (pores, region) pairs are laid side by side more than the largest box apart,
    so no box meets two: the mean count over placements of the whole is the sum of the
    planes' (the count of the planes together), and box counting fits it as it fits one image.

    Parameters
    ----------
    masks : list of ((h, w) bool, (h, w) bool)
        Each plane's pores and deposit region (cropped to the region).
    sizes : (k,) int
        Box sizes to count, px.
    fit_mask : (k,) bool
        The fitted ones; fewer than 3: no fit.

    Returns
    -------
    FractalFit or str
        The fit (its counts at every size of ``sizes`` that box counting accepts, ``fit_mask``
        marking the fitted), or, with no fit, the counts alone (``fit_mask`` all False) or
        the one-line reason there are none.
    """
    gap = int(sizes.max()) + 1
    pores = side_by_side([m[0] for m in masks], gap)
    region = side_by_side([m[1] for m in masks], gap)
    counted = _fit_or_reason(contour_dimension, pores, region=region, sizes=sizes, n_offsets=0)
    if fit_mask.sum() < 3:
        return counted if isinstance(counted, str) else dataclasses.replace(
            counted, fit_mask=np.zeros(len(sizes), bool))
    fit = _fit_or_reason(contour_dimension, pores, region=region, sizes=sizes[fit_mask])
    if isinstance(fit, str) or isinstance(counted, str):
        return fit  # the counts beyond the fit are shown only when they could be counted
    return dataclasses.replace(fit, sizes=counted.sizes, counts=counted.counts,
                               fit_mask=fit_mask.copy(),
                               method="%s; %d planes side by side" % (fit.method, len(masks)))


def _fit_or_reason(estimator, *args, **options):
    """The estimator's FractalFit, or the one-line reason it gives for not fitting (a str)."""
    try:
        return estimator(*args, **options)
    except ValueError as exc:
        return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def pooled_fit(fits):
    """One fit of the box counts averaged over planes (the same sizes on every plane).

    The mean count over k sections is the count of the k sections laid side by side, divided
    by k: the dimension of the sections together, steadier than any one of them.

    Parameters
    ----------
    fits : list of FractalFit
        The planes' fits, with equal ``sizes`` and ``fit_mask``.

    Returns
    -------
    FractalFit
        ``offset_sd`` is the planes' mean (a single plane's count moves that much with the
        grid; the mean count moves less).
    """
    counts = np.mean([f.counts for f in fits], axis=0)
    mask = np.asarray(fits[0].fit_mask, bool)
    dim, ci, r2 = fit_power_law(fits[0].sizes, counts, mask)
    return FractalFit(dimension=dim, ci95=ci, r2=r2, sizes=np.asarray(fits[0].sizes),
                      counts=counts, fit_mask=mask,
                      offset_sd=float(np.mean([f.offset_sd for f in fits])),
                      method="%s; counts averaged over %d planes" % (fits[0].method, len(fits)))


def fd_summary(planes, key, pooled=None, refused=None):
    """The JSON entry of one dimension: the planes' pooled fit, judged, and every plane's.

    Parameters
    ----------
    planes : list of dict
        The planes' results; ``planes[i][key]`` is a FractalFit, the reason there is none
        (str), or None when it was counted but not fitted (``refused`` says why).
    key : str
    pooled : FractalFit or str, optional
        The planes' fit together (``pooled_contour_fit``); default ``pooled_fit`` of theirs.
    refused : (str, str), optional
        (status, note): the deposit is unfit for this dimension whatever the fit (too thin
        for a decade of box sizes, too sparse a cover); the fits are kept under refused_fit.

    Returns
    -------
    dict
        ``status`` ("ok" or why not), ``note`` (None or the reason), ``dimension`` and
        ``ci95`` (None unless ok), the pooled fit's keys (``FractalFit.to_dict``) at the top
        level when ok or under ``refused_fit`` when not, ``planes_pooled``, ``per_plane`` and
        ``dimension_mean``, ``dimension_sd`` over the planes whose own fit is ok.
    """
    per_plane, fits = [], []
    for p in planes:
        f = p[key]
        entry = {"x_m": p["x_m"], "dimension": None, "ci95": None}
        if isinstance(f, str):
            entry.update(status="no_fit", note=f)
        elif refused:
            entry.update(status=refused[0], note=refused[1])
            if f is not None:
                entry["r2"] = float(f.r2)
                fits.append(f)
        else:
            status, note = judge_fit(f)
            entry.update(status=status, note=note, r2=float(f.r2))
            if status == "ok":
                entry.update(dimension=float(f.dimension), ci95=[float(c) for c in f.ci95])
            fits.append(f)
        per_plane.append(entry)
    counted = [e for e in per_plane if e["status"] != "no_fit"]
    if pooled is None:
        pooled = (_fit_or_reason(pooled_fit, fits) if fits else
                  "no plane has a fit (%s)" % per_plane[0]["note"])
    out = {"status": "no_fit", "note": pooled if isinstance(pooled, str) else None,
           "dimension": None, "ci95": None}
    if refused and counted:
        out["status"], out["note"] = refused
    elif not isinstance(pooled, str):
        out["status"], out["note"] = judge_fit(pooled)
    if out["status"] == "ok":
        out.update(pooled.to_dict())
    elif not isinstance(pooled, str):
        out["refused_fit"] = (pooled.to_dict() if np.any(pooled.fit_mask) else
                              {"sizes": [float(s) for s in pooled.sizes],
                               "counts": [float(c) for c in pooled.counts]})
    known = [e["dimension"] for e in per_plane if e["dimension"] is not None]
    out.update(planes_pooled=len(counted), per_plane=per_plane,
               dimension_mean=float(np.mean(known)) if known else None,
               dimension_sd=float(np.std(known, ddof=1)) if len(known) > 1 else None)
    return out


def _mean(planes, key):
    values = [p[key] for p in planes if p[key] is not None]
    return float(np.mean(values)) if values else None


def analyze_run(run_dir, px_m=None, figures=True):
    """Analyse one run directory; write analysis.json (and figures) into it; return the dict.

    Parameters
    ----------
    run_dir : str
        Holds packing.csv and scene.json.
    px_m : float, optional
        Pixel size of the sections, m; default ``sections.default_px`` (r_min / 10, the image at
        most 4096 px a side).
    figures : bool
        Write the PNG figures (``FIGURES``).

    Returns
    -------
    dict
        What analysis.json holds (see docs/analysis.md).
    """
    packing, scene, target, packing_path = load_run(run_dir)
    read = packing
    packing, loose = deposit_spheres(packing, target, packing_path)
    warnings = []
    if loose.size:
        warnings.append("%d particle(s) not connected to the deposit on the target left out "
                        "(ids %s): no chain of contacts (gap <= %g of the smaller radius) joins "
                        "them to the target" % (loose.size, _id_list(loose), CONNECT_GAP_FRACTION))
    radii = packing.radii_m
    d_max = 2.0 * float(radii.max())
    planes_x, margin = plane_positions(target["x_range"], d_max, N_PLANES)
    window = section_window(packing, target)
    px = default_px(window, float(radii.min())) if px_m is None else float(px_m)
    s_range = wall_range(packing, target, margin)
    bin_m = float(np.mean(radii))

    cuts, skipped = [], []
    for x in planes_x:
        if plane_cuts(packing.centres_m, radii, SECTION_AXIS, x):
            cuts.append(_plane_disks(packing, float(x), target, s_range, px))
        else:
            skipped.append({"x_m": float(x), "reason": "cuts no sphere"})
    if target["type"] == "tube" and cuts:
        s_range = _tube_layer(cuts, s_range, 2.0 * float(np.mean(radii)), d_max)
    # One fit range for every plane, from their mean thickness, so their counts pool.
    thickness_m = float(np.mean([np.mean(c["profile_h_m"]) for c in cuts])) if cuts else 0.0
    bounds = fit_lower_bounds(float(radii.min()), px)
    if bounds["coarse"]:
        warnings.append(coarse_pixel_warning(px, float(radii.min()), window, px_m is None))
    s_min_px = bounds["contour_s_min_px"]
    sizes, fit_mask = contour_box_sizes(thickness_m / px, s_min_px)
    thin = None
    top = float(sizes[fit_mask].max()) if fit_mask.any() else 0.0
    if fit_mask.sum() < 3 or top < 10 ** MIN_DECADES * s_min_px:
        thin = ("too_few_scales", "the deposit's mean thickness %.3g um is %.0f px: the box "
                "sizes from %.3g px up to thickness/%d = %.1f px (%s) span less than %g decade"
                % (thickness_m * 1e6, thickness_m / px, s_min_px, THICKNESS_PER_S_MAX,
                   thickness_m / px / THICKNESS_PER_S_MAX,
                   "largest %d px" % top if top else "none", MIN_DECADES))
    cover = float(np.mean([np.mean(c["profile_h_m"] > 0.0) for c in cuts])) if cuts else 0.0
    sparse = porosity_note = None
    if cover < MIN_PROFILE_COVER:
        covers = ("the deposit covers %.0f%% of the analysed wall, less than %.0f%%: "
                  % (100 * cover, 100 * MIN_PROFILE_COVER))
        sparse = ("sparse_cover", covers + "its outer profile is separate grains on the bare "
                  "wall, not a deposit surface")
        porosity_note = covers + ("its porosity is that of separate grains on the bare wall, "
                                  "not of a deposit layer")
        warnings.append("porosity: " + porosity_note)
    planes, arts = [], []
    for cut in cuts:
        out, art = _plane(packing, target, cut, window, px, s_range, bin_m, sizes,
                          np.zeros_like(fit_mask) if thin else fit_mask, bounds)
        if out is None:
            skipped.append({"x_m": cut["x_m"], "reason": art})
        else:
            planes.append(out)
            arts.append(art)
    if not planes:
        reason = skipped[0]["reason"] if skipped else "no plane"
        raise ValueError("%s: none of the %d planes x = %s mm has deposit to analyse (%s)"
                         % (packing_path, N_PLANES, ", ".join("%.4g" % (x * 1e3) for x in planes_x),
                            reason))
    skipped.sort(key=lambda s: s["x_m"])
    masks = [art["pooled_masks"] for art in arts if "pooled_masks" in art]
    pooled_contours = (pooled_contour_fit(masks, sizes, np.zeros_like(fit_mask) if thin
                                          else fit_mask)
                       if masks else "no pores in the deposit region of any plane")
    # Figures come from the analysed plane nearest the middle.
    middle = int(np.argmin([abs(p["x_m"] - float(np.mean(planes_x))) for p in planes]))

    bulk_x, _ = plane_positions(target["x_range"], d_max, N_BULK_SECTIONS)
    bulk = porosity.bulk_porosity(packing.centres_m, radii, target, SECTION_AXIS, bulk_x,
                                  s_range)
    x_lo, x_hi = planes_x[0] - 0.5 * (planes_x[1] - planes_x[0]), planes_x[-1] + 0.5 * (
        planes_x[1] - planes_x[0])
    s_c, _ = surface.wall_coordinates(target, SECTION_AXIS, packing.centres_m[:, 0],
                                      packing.centres_m[:, 1], packing.centres_m[:, 2])
    counted = ((packing.centres_m[:, 0] >= x_lo) & (packing.centres_m[:, 0] <= x_hi)
               & (s_c >= s_range[0]) & (s_c <= s_range[1]))

    result = {
        "run_dir": os.path.abspath(run_dir),
        "packing": os.path.basename(packing_path),
        "particles": len(packing),
        "particles_in_file": len(read),
        "particles_not_connected": int(loose.size),
        "not_connected_ids": [int(i) for i in loose],
        "target": target["type"],
        "warnings": warnings,
        "analysed": {"section_axis": SECTION_AXIS, "planes_x_m": [p["x_m"] for p in planes],
                     "planes_skipped": skipped,
                     "end_margin_m": margin, "px_m": px, "window_m": list(window),
                     "region": "between the target surface and the deposit's outer envelope, "
                               "wall position s in [%g, %g] m" % s_range,
                     "wall_range_m": list(s_range),
                     "mean_thickness_m": thickness_m,
                     "profile_samples": len(cuts[0]["profile_s_m"]),
                     "profile_cover": cover,
                     "mean_thickness_per_plane_m": [p["mean_thickness_m"] for p in planes],
                     "contour_fit_px": [s_min_px, thickness_m / px / THICKNESS_PER_S_MAX],
                     "fit_lower_bounds_m": {
                         "contour": s_min_px * px, "profile": bounds["profile_k_min"] * px,
                         "higuchi": [k * px for k in bounds["higuchi_k"]]},
                     "pixel_coarser_than_fit_band": bounds["coarse"],
                     "fit_rules": {"min_decades": MIN_DECADES, "min_r2": MIN_R2,
                                   "min_dimension": 1.0},
                     "bulk_sections_x_m": [float(x) for x in bulk_x],
                     "distance_bin_m": bin_m},
        "porosity": float(np.mean([p["porosity"] for p in planes])),
        "porosity_sd": (float(np.std([p["porosity"] for p in planes], ddof=1))
                        if len(planes) > 1 else None),
        "porosity_per_plane": [p["porosity"] for p in planes],
        "porosity_status": "ok" if porosity_note is None else "sparse_cover",
        "porosity_note": porosity_note,
        "porosity_vs_distance": porosity.pool_profiles(
            [p["porosity_vs_distance"] for p in planes], bin_m),
        "bulk_porosity": bulk["porosity"],
        "bulk": bulk,
        "specific_surface_per_m": _mean(planes, "specific_surface_per_m"),
        "specific_surface_intercept_per_m": _mean(planes, "specific_surface_intercept_per_m"),
        "perimeter_per_area_per_m": _mean(planes, "perimeter_per_area_per_m"),
        "intercepts_per_m": _mean(planes, "intercepts_per_m"),
        "mean_solid_chord_m": _mean(planes, "mean_solid_chord_m"),
        "mean_pore_chord_m": _mean(planes, "mean_pore_chord_m"),
        "contiguity": _mean(planes, "contiguity"),
        "chords_per_direction": {
            name: {key: _mean([p["per_direction"][name] for p in planes], key)
                   for key in ("intercepts_per_m", "mean_solid_chord_m", "mean_pore_chord_m")}
            for name in planes[0]["per_direction"]},
        "fd_pore_contour": fd_summary(planes, "fd_pore_contour", pooled_contours, thin),
        "fd_surface_profile": fd_summary(planes, "fd_surface_profile", refused=sparse),
        "fd_surface_profile_higuchi": fd_summary(planes, "fd_surface_profile_higuchi",
                                                 refused=sparse),
        "coordination_number": coordination_number(packing.centres_m, radii, CONTACT_REL_TOL,
                                                   counted),
        "coordination": {"rel_tol": CONTACT_REL_TOL, "particles_counted":
                         int(np.count_nonzero(counted)),
                         "x_range_m": [float(x_lo), float(x_hi)]},
    }
    _write_outputs(run_dir, result, arts[middle] if figures else None, planes[middle], target, px,
                   window, d_max)
    return result


def _write_outputs(run_dir, result, art, plane, target, px, window, d_max):
    """Write the figures and analysis.json under temporary names, then rename them all."""
    tmp = {}
    try:
        if art is not None:
            tmp = {name: os.path.join(run_dir, ".%s.tmp%d" % (name, os.getpid()))
                   for name in FIGURES}
            _draw(tmp, art, plane, result, target, px, window, d_max)
        result["figures"] = sorted(tmp)
        tmp["analysis.json"] = os.path.join(run_dir, ".analysis.json.tmp%d" % os.getpid())
        with open(tmp["analysis.json"], "w") as fh:
            json.dump(result, fh, indent=1, allow_nan=False)
            fh.write("\n")
    except BaseException:
        for path in tmp.values():
            if os.path.exists(path):
                os.remove(path)
        raise
    for name, path in tmp.items():
        os.replace(path, os.path.join(run_dir, name))


def figure_view(region, window, px, margin_m):
    """The part of a section a figure shows: the region's bounding box plus ``margin``, m."""
    rows, cols = np.flatnonzero(region.any(axis=1)), np.flatnonzero(region.any(axis=0))
    a0, b0 = window[0], window[2]
    return (a0 + cols[0] * px - margin_m, a0 + (cols[-1] + 1) * px + margin_m,
            b0 + rows[0] * px - margin_m, b0 + (rows[-1] + 1) * px + margin_m)


def _wall_line(target, x_m):
    """The wall's trace in the section x = x_m, (k, 2) in-plane points, m, and its name."""
    if target["type"] == "tube":
        s = target["radius"] * np.linspace(-math.pi, math.pi, 1441)
        name = "tube wall"
    else:
        edges = surface.plate_edges(target)
        s = surface.wall_coordinates(target, SECTION_AXIS, edges[:, 0], edges[:, 1],
                                     edges[:, 2])[0]
        name = "plate"
    return surface.wall_points(target, SECTION_AXIS, x_m, s), name


def _fd_text(entry):
    """'D = 1.234' or 'no D (status)' for a figure's title."""
    if entry["dimension"] is None:
        return "no D (%s)" % entry["status"]
    return "D = %.3f" % entry["dimension"]


def _draw(tmp, art, plane, result, target, px, window, d_max):
    """Draw the figures into the paths of ``tmp``: the middle plane's section and profile, the
    pooled box counts (a name is dropped when its figure has nothing to show)."""
    where = "plane x = %.4g mm" % (plane["x_m"] * 1e3)
    wall, wall_name = _wall_line(target, plane["x_m"])
    plots.plot_section(art["solid"], art["region"], art["contours"], window, px,
                       tmp["section.png"], "Section %s, porosity %.3f; pore contours %s"
                       % (where, plane["porosity"], _fd_text(result["fd_pore_contour"])),
                       wall_m=wall, view_m=figure_view(art["region"], window, px,
                                                       FIGURE_MARGIN_DMAX * d_max),
                       key=plots.SECTION_KEY + ", black: " + wall_name)
    n_planes = len(result["analysed"]["planes_x_m"])
    for key, name, title, unit in (
            ("fd_pore_contour", "boxcount_pore_contour.png", "Pore contours", px),
            ("fd_surface_profile", "boxcount_surface_profile.png", "Outer profile", 1.0)):
        entry = result[key]
        if entry["dimension"] is None and "refused_fit" not in entry:
            del tmp[name]
            continue
        plots.plot_boxcount(entry if entry["dimension"] is not None else entry["refused_fit"],
                            unit, tmp[name], "%s box counting, %d planes pooled" % (
                                title, n_planes), note=entry["note"])
    if target["type"] == "plate":
        labels = ("position along the plate s", "deposit height above the plate")
    else:
        labels = ("arc length along the tube surface s", "radial extent above the wall")
    plots.plot_profile(art["profile_s"], art["profile_h"], tmp["surface_profile.png"],
                       "Deposit outer profile, %s; %d planes pooled: box %s, Higuchi %s" % (
                           where, n_planes, _fd_text(result["fd_surface_profile"]),
                           _fd_text(result["fd_surface_profile_higuchi"])), *labels)
    prof = result["porosity_vs_distance"]
    plots.plot_porosity_profile(prof["distance_m"], prof["porosity"],
                                tmp["porosity_vs_distance.png"],
                                "Porosity against wall distance, %d planes pooled" % n_planes)
