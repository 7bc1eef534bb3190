"""The analysis of one run: its packing and scene.json in, analysis.json and figures out.

``analyze_run(run_dir)`` reads ``packing.csv`` (or any packing ``analysis.packing`` reads) and
``scene.json`` (its ``target`` says where the wall is), and measures:

- on ``N_PLANES`` sections x = const, spread over the section length at least ``END_MARGIN_DMAX``
  largest diameters from its ends: porosity of the deposit region, porosity against wall
  distance, stereology, the box-counting dimension of the pore contours, and the deposit's outer
  profile (plate: height above it along y; tube: radial extent against arc length) with its
  box-counting and Higuchi dimensions;
- bulk 3-D porosity from ``N_BULK_SECTIONS`` equally spaced sections over the same x range;
- the mean coordination number of the particles in that x range.

Quantities measured on every plane are reported as the mean over the planes with the per-plane
values (a plane that cuts no sphere, or no deposit within the analysed width, is skipped and
listed with the reason); a fractal dimension is reported as the full fit of the middle plane
(``to_dict`` of the FractalFit: dimension, ci95, fit range, counts) with the other planes'
dimensions beside it. A plane whose region has no pores reports that instead of a pore-contour
dimension.

Everything is written under temporary names and renamed at the end, so a failed analysis leaves
no half-written files.
"""

import json
import os

import numpy as np

from analysis import plots, porosity, stereology, surface
from analysis.contours import contour_dimension, find_contours
from analysis.packing import coordination_number, read_packing
from analysis.profile import profile_dimension
from analysis.sections import default_px, packing_window, plane_cuts

N_PLANES = 5
N_BULK_SECTIONS = 16
# Planes stay this many largest diameters from the ends of the section (and of the plate's
# width): the deposit there feels the end of the feed.
END_MARGIN_DMAX = 3.0
# The bulk sections use pixels this much coarser than the analysis planes: porosity is an area
# fraction, little changed by the pixel (20 000-sphere ballistic deposits: bulk porosity moved
# by 1e-5 on a plate, 1.4e-4 on a tube from px to 2 px, against plane-to-plane sd ~0.006).
BULK_PX_FACTOR = 2.0
# Relative tolerance of a contact: distance <= (r_i + r_j)(1 + tol).
CONTACT_REL_TOL = 1e-3
SECTION_AXIS = "x"
# Fewest samples of a gap-free outer profile for its dimension to be fitted.
MIN_PROFILE_SAMPLES = 16
FIGURES = ("section.png", "boxcount_pore_contour.png", "surface_profile.png",
           "boxcount_surface_profile.png", "porosity_vs_distance.png")


def load_run(run_dir):
    """Read and check a run directory: (packing, scene dict, checked target, packing path)."""
    if not os.path.isdir(run_dir):
        raise ValueError("%s: not a directory; expected a run directory with packing.csv and "
                         "scene.json" % run_dir)
    scene_path = os.path.join(run_dir, "scene.json")
    packing_path = os.path.join(run_dir, "packing.csv")
    for path in (packing_path, scene_path):
        if not os.path.isfile(path):
            raise ValueError("%s: missing; a run directory holds packing.csv and scene.json"
                             % path)
    try:
        with open(scene_path) as fh:
            scene = json.load(fh)
    except json.JSONDecodeError as exc:
        raise ValueError("%s line %d: not valid JSON (%s)" % (scene_path, exc.lineno, exc.msg))
    if not isinstance(scene, dict) or "target" not in scene:
        raise ValueError("%s: no 'target' key; scene.json must describe the target (type plate "
                         "or tube, with its geometry)" % scene_path)
    target = surface.check_target(scene["target"], where=scene_path)
    packing = read_packing(packing_path)
    return packing, scene, target, packing_path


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


def lateral_range(target, margin_m):
    """Range of s kept in a plate's sections: its width less ``margin`` at each side (m)."""
    if target["type"] != "plate":
        return None
    edges = surface.plate_edges(target)
    s = surface.wall_coordinates(target, SECTION_AXIS, edges[:, 0], edges[:, 1], edges[:, 2])[0]
    lo, hi = float(min(s)) + margin_m, float(max(s)) - margin_m
    if hi <= lo:
        raise ValueError("the plate (width %g m) is narrower than twice the edge margin %g m"
                         % (float(max(s) - min(s)), margin_m))
    return lo, hi


def _plane(packing, target, x_m, window, px_m, s_range, bin_m):
    """Everything measured on one plane (and the arrays its figures need)."""
    sec = porosity.section_region(packing.centres_m, packing.radii_m, target, SECTION_AXIS, x_m,
                                  window, px_m, s_range)
    solid, region = sec["solid"], sec["region"]
    if not region.any():
        return None, "no deposit region: no solid above the wall within the analysed width"
    area_m2 = np.count_nonzero(region) * px_m ** 2
    s_c, _ = surface.wall_coordinates(target, SECTION_AXIS, x_m, sec["disk_centres_m"][:, 0],
                                      sec["disk_centres_m"][:, 1])
    counted = np.ones(len(s_c), bool) if s_range is None else (s_c >= s_range[0]) & (
        s_c <= s_range[1])
    out = {"x_m": float(x_m), "porosity": porosity.region_porosity(solid, region),
           "region_area_m2": float(area_m2),
           "porosity_vs_distance": porosity.porosity_profile(solid, region, sec["d_m"], bin_m)}
    out.update(stereology.perimeter_stereology(sec["disk_centres_m"], sec["disk_radii_m"],
                                               counted, area_m2))
    out.update(stereology.intercept_stereology(solid, region, px_m))
    pores = region & ~solid
    art = {"solid": solid, "region": region, "contours": []}
    if np.count_nonzero(pores):
        out["fd_pore_contour"] = _fit_or_reason(contour_dimension, pores, region=region)
        art["contours"] = find_contours(pores, region=region)
    else:
        out["fd_pore_contour"] = "no pores in the deposit region"
    s, h = surface.envelope_profile(sec["disk_centres_m"], sec["disk_radii_m"], target,
                                    SECTION_AXIS, x_m, px_m)
    lo, hi = 0, len(s)
    if s_range is not None:
        lo, hi = np.searchsorted(s, s_range[0]), np.searchsorted(s, s_range[1], side="right")
    run = surface.longest_covered_run(h, lo, hi)
    art.update(profile_s=s, profile_h=h, profile_run=run)
    out["profile_samples"] = run.stop - run.start
    for key, method in (("fd_surface_profile", "boxcount"),
                        ("fd_surface_profile_higuchi", "higuchi")):
        if run.stop - run.start < MIN_PROFILE_SAMPLES:
            out[key] = ("the outer profile's longest gap-free part has %d samples, fewer than %d"
                        % (run.stop - run.start, MIN_PROFILE_SAMPLES))
        else:
            out[key] = _fit_or_reason(profile_dimension, s[run], h[run], method=method)
    return out, art


def _fit_or_reason(estimator, *args, **options):
    """The estimator's FractalFit, or the one-line reason it gives for not fitting (a str)."""
    try:
        return estimator(*args, **options)
    except ValueError as exc:
        return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def _fd_summary(planes, key, middle):
    """The middle plane's fit (to_dict) with every plane's dimension; or why there is none."""
    fits = [p[key] for p in planes]
    per_plane = [{"x_m": p["x_m"], "dimension": None, "note": f} if isinstance(f, str) else
                 {"x_m": p["x_m"], "dimension": float(f.dimension),
                  "ci95": [float(c) for c in f.ci95]} for p, f in zip(planes, fits)]
    known = [f.dimension for f in fits if not isinstance(f, str)]
    fit = fits[middle]
    if isinstance(fit, str):
        out = {"dimension": None, "ci95": None, "note": fit + " (middle plane)"}
    else:
        out = fit.to_dict()
    out.update(plane_x_m=planes[middle]["x_m"], per_plane=per_plane,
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
    radii = packing.radii_m
    d_max = 2.0 * float(radii.max())
    planes_x, margin = plane_positions(target["x_range"], d_max, N_PLANES)
    window = section_window(packing, target)
    px = default_px(window, float(radii.min())) if px_m is None else float(px_m)
    s_range = lateral_range(target, margin)
    bin_m = float(np.mean(radii))

    planes, arts, skipped = [], [], []
    for x in planes_x:
        out, art = None, "cuts no sphere"
        if plane_cuts(packing.centres_m, radii, SECTION_AXIS, x):
            out, art = _plane(packing, target, float(x), window, px, s_range, bin_m)
        if out is None:
            skipped.append({"x_m": float(x), "reason": art})
        else:
            planes.append(out)
            arts.append(art)
    if not planes:
        raise ValueError("%s: none of the %d planes x = %s mm has deposit to analyse (%s)"
                         % (packing_path, N_PLANES, ", ".join("%.4g" % (x * 1e3) for x in planes_x),
                            skipped[0]["reason"]))
    # Figures and the reported fits come from the analysed plane nearest the middle.
    middle = int(np.argmin([abs(p["x_m"] - float(np.mean(planes_x))) for p in planes]))

    bulk_x, _ = plane_positions(target["x_range"], d_max, N_BULK_SECTIONS)
    bulk = porosity.bulk_porosity(packing.centres_m, radii, target, SECTION_AXIS, bulk_x, window,
                                  BULK_PX_FACTOR * px, s_range)
    x_lo, x_hi = planes_x[0] - 0.5 * (planes_x[1] - planes_x[0]), planes_x[-1] + 0.5 * (
        planes_x[1] - planes_x[0])
    s_c, _ = surface.wall_coordinates(target, SECTION_AXIS, packing.centres_m[:, 0],
                                      packing.centres_m[:, 1], packing.centres_m[:, 2])
    counted = (packing.centres_m[:, 0] >= x_lo) & (packing.centres_m[:, 0] <= x_hi)
    if s_range is not None:
        counted &= (s_c >= s_range[0]) & (s_c <= s_range[1])

    result = {
        "run_dir": os.path.abspath(run_dir),
        "packing": os.path.basename(packing_path),
        "particles": len(packing),
        "target": target["type"],
        "analysed": {"section_axis": SECTION_AXIS, "planes_x_m": [p["x_m"] for p in planes],
                     "planes_skipped": skipped,
                     "end_margin_m": margin, "px_m": px, "window_m": list(window),
                     "region": ("between the target surface and the deposit's outer envelope"
                                + ("" if s_range is None else
                                   ", plate position s in [%g, %g] m" % s_range)),
                     "lateral_range_m": None if s_range is None else list(s_range),
                     "bulk_sections_x_m": [float(x) for x in bulk_x],
                     "bulk_px_m": BULK_PX_FACTOR * px, "distance_bin_m": bin_m},
        "porosity": float(np.mean([p["porosity"] for p in planes])),
        "porosity_sd": (float(np.std([p["porosity"] for p in planes], ddof=1))
                        if len(planes) > 1 else None),
        "porosity_per_plane": [p["porosity"] for p in planes],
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
        "fd_pore_contour": _fd_summary(planes, "fd_pore_contour", middle),
        "fd_surface_profile": _fd_summary(planes, "fd_surface_profile", middle),
        "fd_surface_profile_higuchi": _fd_summary(planes, "fd_surface_profile_higuchi", middle),
        "coordination_number": coordination_number(packing.centres_m, radii, CONTACT_REL_TOL,
                                                   counted),
        "coordination": {"rel_tol": CONTACT_REL_TOL, "particles_counted":
                         int(np.count_nonzero(counted)),
                         "x_range_m": [float(x_lo), float(x_hi)]},
    }
    _write_outputs(run_dir, result, arts[middle] if figures else None, planes[middle], target, px,
                   window)
    return result


def _write_outputs(run_dir, result, art, plane, target, px, window):
    """Write the figures and analysis.json under temporary names, then rename them all."""
    tmp = {}
    try:
        if art is not None:
            tmp = {name: os.path.join(run_dir, ".%s.tmp%d" % (name, os.getpid()))
                   for name in FIGURES}
            _draw(tmp, art, plane, result, target, px, window)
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


def _draw(tmp, art, plane, result, target, px, window):
    """Draw the middle plane's figures into the paths of ``tmp`` (a name is dropped when its
    figure has nothing to show)."""
    where = "plane x = %.4g mm" % (plane["x_m"] * 1e3)
    plots.plot_section(art["solid"], art["region"], art["contours"], window, px,
                       tmp["section.png"], "Section %s, porosity %.3f" % (where,
                                                                          plane["porosity"]))
    for key, name, title, unit in (
            ("fd_pore_contour", "boxcount_pore_contour.png", "Pore contours", px),
            ("fd_surface_profile", "boxcount_surface_profile.png", "Outer profile", 1.0)):
        if isinstance(plane[key], str):
            del tmp[name]
        else:
            plots.plot_boxcount(plane[key], unit, tmp[name], "%s box counting, %s"
                                % (title, where))
    if target["type"] == "plate":
        labels = ("position along the plate s", "deposit height above the plate")
    else:
        labels = ("arc length along the tube surface s", "radial extent above the wall")
    dims = ", ".join("%s = %s" % (label, "%.3f" % plane[key].dimension
                                  if not isinstance(plane[key], str) else "none")
                     for label, key in (("D_box", "fd_surface_profile"),
                                        ("D_Higuchi", "fd_surface_profile_higuchi")))
    plots.plot_profile(art["profile_s"], art["profile_h"], tmp["surface_profile.png"],
                       "Deposit outer profile, %s; %s" % (where, dims), *labels,
                       fitted=art["profile_run"])
    prof = result["porosity_vs_distance"]
    plots.plot_porosity_profile(prof["distance_m"], prof["porosity"],
                                tmp["porosity_vs_distance.png"],
                                "Porosity against wall distance, %d planes pooled"
                                % len(result["analysed"]["planes_x_m"]))

