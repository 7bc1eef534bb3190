"""Benchmark: the analysis's pixel size against its error and its run time (issue 5).

Two sweeps, each printed as a table and drawn as time against error:

1. Exact fractals (validation/fractals.py, the sets of benchmarks/fractal_accuracy.py) drawn on
   canvases of 1024, 2048 and 4096 px: |D - exact| and the time of the dimension's call
   (``box_count_dimension`` or ``contour_dimension``, best of two) per set and canvas.
2. A deposit analysed at pixel sizes r_min/2.5 ... r_min/40 (``analyze_run(px_m=...)``; the
   default is r_min/10): porosity, coordination-free section quantities and both fractal
   dimensions, each against the finest pixel (the most accurate setting), and the wall time
   of the whole analysis. The deposit is a run directory given with ``--run`` (any code's
   packing.csv + scene.json, e.g. a YADE deposit) or, by default, the 20 000-sphere ballistic
   plate deposit of benchmarks/analysis_speed.py.

Run (from the repository root)::

    .venv/bin/python -m benchmarks.analysis_resolution [--quick] [--run DIR]

``--quick``: canvases 1024 and 2048, a 3000-sphere deposit, pixels r_min/2.5 to r_min/20.
Writes docs/results/performance/analysis-resolution.json and .png (``--out-dir`` to change).
"""

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import time

import numpy as np

from analysis.analyze import analyze_run
from analysis.packing import ballistic_deposit, read_csv, write_csv
from benchmarks.analysis_speed import RADIUS_RANGE_M, TARGETS
from benchmarks.deposit_levers import save_figure
from benchmarks.fractal_accuracy import exact_sets, set_dimension
from core.jsonfile import write_json
from core.paths import REPO

# Pixel sizes as r_min / PX_DIVISOR; the last is the reference. 10 is the analysis's default.
PX_DIVISORS = (2.5, 5.0, 10.0, 20.0, 40.0)
PX_DIVISORS_QUICK = (2.5, 5.0, 10.0, 20.0)
CANVASES = (1024, 2048, 4096)
CANVASES_QUICK = (1024, 2048)
QUANTITIES = ("porosity", "bulk_porosity", "specific_surface_per_m", "fd_pore_contour",
              "fd_surface_profile")


def best_time(fn, repeat=2):
    """(result, best wall time s) of ``repeat`` calls: a stall of the shared machine in one
    call does not count."""
    best, result = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return result, best


def sweep_canvases(canvases):
    """One record per (set, canvas): exact D, measured D, |error|, time s."""
    rows = []
    for n in canvases:
        for name, exact, kind, image in exact_sets(n):
            fit, dt = best_time(lambda: set_dimension(kind, image))
            rows.append({"set": name, "canvas_px": n, "exact": exact, "D": fit.dimension,
                         "abs_error": abs(fit.dimension - exact), "time_s": dt})
            print("%5d px  %-62s |err| %.4f  %.3f s" % (n, name, rows[-1]["abs_error"], dt),
                  flush=True)
    return rows


def value_of(result, key):
    """A quantity of analysis.json: a number, a fit's dimension, or None where none is given."""
    v = result[key]
    return v.get("dimension") if isinstance(v, dict) else v


def sweep_pixels(run_dir, divisors):
    """Analyse ``run_dir`` at px = r_min / divisor (figures off); one record per pixel size."""
    r_min = float(read_csv(os.path.join(run_dir, "packing.csv")).radii_m.min())
    rows = []
    for f in divisors:
        px = r_min / f
        t0 = time.perf_counter()
        result = analyze_run(run_dir, px_m=px, figures=False)
        dt = time.perf_counter() - t0
        rows.append({"px_divisor": f, "px_m": px, "time_s": dt,
                     **{q: value_of(result, q) for q in QUANTITIES}})
        print("px r_min/%-4g %.3g um  %6.1f s  " % (f, px * 1e6, dt)
              + "  ".join("%s %s" % (q, _fmt(rows[-1][q])) for q in QUANTITIES), flush=True)
    ref = rows[-1]
    for row in rows:
        row["error_vs_finest"] = {q: (None if row[q] is None or ref[q] is None
                                      else abs(row[q] - ref[q])) for q in QUANTITIES}
    return rows


def _fmt(v, digits=4):
    return "none" if v is None else ("%.*g" % (digits, v))


def synthetic_run(tmp, n_particles):
    """A ballistic plate deposit written as a run directory (benchmarks/analysis_speed.py's)."""
    run = os.path.join(tmp, "ballistic_plate")
    os.makedirs(run)
    target = TARGETS["plate"]
    write_csv(os.path.join(run, "packing.csv"),
              ballistic_deposit(n_particles, RADIUS_RANGE_M, target, seed=1))
    with open(os.path.join(run, "scene.json"), "w") as fh:
        json.dump({"params": {"scene": "plate"}, "target": target}, fh)
    return run


def plot(canvas_rows, pixel_rows, label, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    canvases = sorted({r["canvas_px"] for r in canvas_rows})
    summary = []
    for n, marker in zip(canvases, "os^D"):
        rows = [r for r in canvas_rows if r["canvas_px"] == n]
        a1.scatter([r["time_s"] for r in rows], [max(r["abs_error"], 1e-5) for r in rows],
                   marker=marker, label="%d px: each set" % n, alpha=0.3, s=14)
        summary.append((np.median([r["time_s"] for r in rows]),
                        np.median([r["abs_error"] for r in rows]),
                        np.max([r["abs_error"] for r in rows]), n))
    a1.plot([t for t, _, _, _ in summary], [m for _, m, _, _ in summary], "k-o",
            label="median time, median error")
    a1.plot([t for t, _, _, _ in summary], [x for _, _, x, _ in summary], "k--s",
            label="median time, largest error")
    for t, m, _, n in summary:
        a1.annotate("%d px" % n, (t, m), fontsize=8, textcoords="offset points", xytext=(5, -10))
    a1.axhline(0.01, color="0.5", ls="--", lw=0.8)
    a1.axhline(0.02, color="0.5", ls=":", lw=0.8)
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("time of one dimension (s)")
    a1.set_ylabel("|D - exact| (floored at 1e-5)")
    a1.set_title("Exact fractals (%d sets) at each canvas size\n(grey lines: bars 0.01 and 0.02)"
                 % len({r["set"] for r in canvas_rows}),
                 fontsize=10)
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3, which="both")
    for q, marker in zip(QUANTITIES, "os^Dv"):
        pts = [(r["time_s"], r["error_vs_finest"][q], r["px_divisor"]) for r in pixel_rows[:-1]
               if r["error_vs_finest"][q] is not None]
        if not pts:
            continue
        scale = 1.0 / abs(pixel_rows[-1][q]) if q == "specific_surface_per_m" else 1.0
        a2.plot([p[0] for p in pts], [max(p[1] * scale, 1e-6) for p in pts], marker=marker,
                label=q + (" (relative)" if scale != 1.0 else ""))
        for t, e, f in pts:
            a2.annotate("r/%g" % f, (t, max(e * scale, 1e-6)), fontsize=7,
                        textcoords="offset points", xytext=(4, 3))
    a2.set_xscale("log")
    a2.set_yscale("log")
    a2.set_xlabel("wall time of the whole analysis (s)")
    a2.set_ylabel("|value - value at the finest pixel| (floored at 1e-6)")
    a2.set_title("%s: pixel r_min/f against r_min/%g" % (label, pixel_rows[-1]["px_divisor"]),
                 fontsize=10)
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3, which="both")
    save_figure(fig, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer canvases, a smaller deposit")
    ap.add_argument("--run", metavar="DIR", help="a run directory to analyse instead of the "
                    "synthetic ballistic deposit")
    ap.add_argument("--particles", type=int, default=None,
                    help="spheres of the synthetic deposit (default 20000; 3000 with --quick)")
    ap.add_argument("--out-dir", default=os.path.join(REPO, "docs", "results", "performance"))
    args = ap.parse_args(argv)
    if args.run and not os.path.isfile(os.path.join(args.run, "packing.csv")):
        sys.exit("--run %s: no packing.csv there; give a run directory (packing.csv and "
                 "scene.json)" % args.run)
    start = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    print("machine: %s, %d cores; python %s; load %.1f" % (
        platform.platform(), os.cpu_count(), platform.python_version(), os.getloadavg()[0]))
    canvas_rows = sweep_canvases(CANVASES_QUICK if args.quick else CANVASES)
    n_particles = args.particles or (3000 if args.quick else 20000)
    with tempfile.TemporaryDirectory() as tmp:
        if args.run:
            # analyze_run writes analysis.json into the run: work on a copy
            run = os.path.join(tmp, "run")
            os.makedirs(run)
            for name in ("packing.csv", "scene.json"):
                shutil.copy(os.path.join(args.run, name), run)
            label = os.path.basename(os.path.normpath(args.run))
        else:
            run = synthetic_run(tmp, n_particles)
            label = "ballistic plate deposit, %d spheres" % n_particles
        pixel_rows = sweep_pixels(run, PX_DIVISORS_QUICK if args.quick else PX_DIVISORS)
    command = ["python -m benchmarks.analysis_resolution"] + list(argv or sys.argv[1:])
    result = {"command": " ".join(command),
              "date": start, "machine": "%s, %d cores" % (platform.platform(), os.cpu_count()),
              "deposit": label, "canvases": canvas_rows, "pixels": pixel_rows}
    os.makedirs(args.out_dir, exist_ok=True)
    stem = os.path.join(args.out_dir, "analysis-resolution")
    write_json(stem + ".json", result, sort_keys=False)
    plot(canvas_rows, pixel_rows, label, stem + ".png")
    print()
    print("| canvas (px) | sets | max abs error | median abs error | median time (s) |")
    print("|---|---|---|---|---|")
    for n in sorted({r["canvas_px"] for r in canvas_rows}):
        rows = [r for r in canvas_rows if r["canvas_px"] == n]
        err = [r["abs_error"] for r in rows]
        print("| %d | %d | %.4f | %.4f | %.3f |" % (n, len(rows), max(err), np.median(err),
                                                    np.median([r["time_s"] for r in rows])))
    print()
    print("| px | time (s) | " + " | ".join(QUANTITIES) + " |")
    print("|---|---|" + "---|" * len(QUANTITIES))
    for r in pixel_rows:
        cells = ["%s (%s)" % (_fmt(r[q]), _fmt(r["error_vs_finest"][q], 2)) for q in QUANTITIES]
        print("| r_min/%g = %.3g um | %.1f | %s |" % (r["px_divisor"], r["px_m"] * 1e6,
                                                     r["time_s"], " | ".join(cells)))
    print("wrote %s.json and %s.png" % (stem, stem))


if __name__ == "__main__":
    main()
