"""Accuracy and speed of the box-counting and profile dimensions on sets of known dimension.

Usage (from the repository root, with the project's venv)::

    .venv/bin/python benchmarks/fractal_accuracy.py [--quick] [--no-porespy] [--ablation]

Every exact set of validation/fractals.py is drawn at 4096 px (1024 px with ``--quick``), on the
pixel grid and off it (shifted by fractions of a pixel, rotated, scaled), and measured three ways
in one run: ``analysis.boxcount.box_count_dimension`` with its defaults; a naive count (one grid
at the image origin, box sizes 2**k from 2 px to extent/8, OLS); and porespy 3.2.0's
``metrics.boxcount`` with its default sizes, its counts fitted by OLS over all its sizes with a
nonzero count (porespy returns local slopes, not a fitted D). porespy runs in its own venv, built
from benchmarks/requirements-porespy.lock on first use, one image at a time (saved as .npy), and
its call alone is timed; our box count of the same image is timed just before and just after
it. The speed-up is porespy's time (best of PORESPY_REPEAT calls) over ours (best of 2 x
OURS_REPEAT calls), and the smallest speed-up over all images is reported. Profiles (Weierstrass-Mandelbrot and fBm, 16384 samples, 5 realisations) go
through both profile estimators.

Writes docs/fractal-accuracy.json and docs/fractal-accuracy.png and prints the table.
"""

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from analysis.boxcount import box_count_dimension  # noqa: E402
from analysis.contours import contour_dimension, draw_contours, find_contours  # noqa: E402
from analysis.profile import profile_dimension  # noqa: E402
from validation import fractals as F  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
PORESPY_LOCK = os.path.join(ROOT, "benchmarks", "requirements-porespy.lock")
PORESPY_VENV = os.path.join(os.path.expanduser("~"), ".cache", "fouling", "porespy-venv")
# Both sides are timed as the best of repeated calls on the same image in the same run, so that
# a stall of the shared machine in one call does not move the ratio.
PORESPY_REPEAT = 3
OURS_REPEAT = 5
# Digit sets are sampled at pixel centres: their finest cell is kept >= 1.4 px (finer cells
# are not drawn but aliased). Curves and polygons are drawn with segments below a pixel, so
# the digital line holds every scale the pixels can show.
FINEST_PX = 1.4

PORESPY_RUNNER = r"""
import json, sys, time
import numpy as np
import porespy
porespy.settings.tqdm["disable"] = True
repeat = int(sys.argv[1])
for line in sys.stdin:
    im = np.load(line.strip())
    dt = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        r = porespy.metrics.boxcount(im)
        dt = min(dt, time.perf_counter() - t)
    print(json.dumps({"sizes": [int(s) for s in r.size], "counts": [int(c) for c in r.count],
                      "time_s": dt}), flush=True)
"""


def _level(size_px, scale):
    """Digit-set level whose cells are >= FINEST_PX."""
    return int(math.floor(math.log(size_px / FINEST_PX) / math.log(scale)))


def _fine(size_px, scale):
    """Curve level whose segments (size_px / scale**level) are below a pixel."""
    return int(math.floor(math.log(size_px) / math.log(scale))) + 1


def _closed(vertices):
    """The polygon's vertices with the first repeated at the end."""
    return np.append(vertices, vertices[:1])


def exact_sets(n):
    """(name, exact D, kind, image) for every test set drawn in an n x n canvas; kind is "set"
    (default options), "contour" (contour_dimension) or "frame" (window="frame"). Rows marked
    "new" were added in session 2 with the pixel-offset fit already chosen (their results were
    seen when the fit's stop was set); "unseen": added after every rule was fixed."""
    def curve(verts, size, shift=(0.0, 0.0), angle=0.0, connectivity=4):
        return F.draw_polyline((n, n), F.to_pixels(verts, n, size, shift, angle), connectivity)

    def region(verts, size, shift=(0.0, 0.0), angle=0.0):
        return F.fill_polygon((n, n), F.to_pixels(verts, n, size, shift, angle))

    off = dict(shift_px=(3.3, -7.1), angle_deg=17.0)
    c_grid = int(math.floor(math.log(n) / math.log(3)))
    t_grid = int(round(math.log2(n)))
    koch_off = F.koch_vertices(_fine(0.8 * n, 3))
    snowflake = F.snowflake_vertices(_fine(0.95 * n, 3))
    island = F.minkowski_island_vertices(_fine(0.7 * n, 4))
    rows = [
        ("Sierpinski carpet, grid", F.DIM_CARPET, "set", F.sierpinski_carpet(c_grid)),
        ("Sierpinski carpet, grid, window='frame'", F.DIM_CARPET, "frame",
         F.sierpinski_carpet(c_grid)),
        ("Sierpinski carpet, off grid", F.DIM_CARPET, "set", F.sierpinski_carpet(
            _level(0.83 * n, 3), canvas_px=n, size_px=0.83 * n, **off)),
        # a window cut out of a larger carpet, shifted and rotated: what a section is
        ("Sierpinski carpet, off grid, window inside it, window='frame'", F.DIM_CARPET, "frame",
         F.sierpinski_carpet(_level(1.3 * n, 3), canvas_px=n, size_px=1.3 * n, **off)),
        ("Sierpinski triangle, grid", F.DIM_TRIANGLE, "set", F.sierpinski_triangle(t_grid)),
        ("Sierpinski triangle, off grid", F.DIM_TRIANGLE, "set", F.sierpinski_triangle(
            _level(0.8 * n, 2), canvas_px=n, size_px=0.8 * n, shift_px=(5.5, 2.25),
            angle_deg=-23.0)),
        ("Vicsek, off grid", F.DIM_VICSEK, "set", F.vicsek(
            _level(0.85 * n, 3), canvas_px=n, size_px=0.85 * n, shift_px=(2.5, 1.7),
            angle_deg=31.0)),
        ("Cantor dust, off grid (new)", F.DIM_CANTOR_DUST, "set", F.cantor_dust(
            _level(0.7 * n, 3), canvas_px=n, size_px=0.7 * n, shift_px=(-4.6, 8.2),
            angle_deg=-11.0)),
        ("carpet of base 4, off grid (new, unseen)", F.DIM_CARPET_4, "set", F.carpet_4(
            _level(0.75 * n, 4), canvas_px=n, size_px=0.75 * n, shift_px=(1.9, -3.4),
            angle_deg=9.0)),
        ("Koch curve", F.DIM_KOCH, "set",
         curve(F.koch_vertices(_fine(0.95 * n, 3)), 0.95 * n)),
        ("Koch curve, off grid", F.DIM_KOCH, "set", curve(koch_off, 0.8 * n, (7.3, 3.1), 13.0)),
        ("Koch curve, off grid, 8-connected", F.DIM_KOCH, "set",
         curve(koch_off, 0.8 * n, (7.3, 3.1), 13.0, 8)),
        ("quadratic Koch curve, off grid", F.DIM_QUADRATIC_KOCH, "set",
         curve(F.quadratic_koch_vertices(_fine(0.8 * n, 4)), 0.8 * n, (1.3, 4.4), 8.0)),
        ("quadratic Koch curve type 1, off grid (new)", F.DIM_QUADRATIC_KOCH_1, "set",
         curve(F.quadratic_koch1_vertices(_fine(0.85 * n, 3)), 0.85 * n, (-2.7, 5.3), -19.0)),
        ("Koch curve of 75 degrees, off grid (new, unseen)", F.koch_angle_dimension(75.0), "set",
         curve(F.koch_angle_vertices(_fine(0.85 * n, 2.0 + 2.0 * math.cos(math.radians(75.0))),
                                     75.0), 0.85 * n, (4.1, -6.3), 29.0)),
        ("Koch snowflake, contour", F.DIM_KOCH, "contour",
         region(snowflake, 0.95 * n, (0.3, 0.7), 7.0)),
        # the same outline drawn as a closed polyline, not filled and traced: what the fill
        # at pixel centres and the tracing lose
        ("Koch snowflake, outline drawn", F.DIM_KOCH, "set",
         curve(_closed(snowflake), 0.95 * n, (0.3, 0.7), 7.0)),
        ("Minkowski island, contour (new)", F.DIM_QUADRATIC_KOCH, "contour",
         region(island, 0.7 * n, (6.1, -2.9), 23.0)),
        ("Minkowski island, outline drawn (new)", F.DIM_QUADRATIC_KOCH, "set",
         curve(_closed(island), 0.7 * n, (6.1, -2.9), 23.0)),
        ("circle edge", 1.0, "set", curve(F.circle_vertices(8 * n), 0.9 * n, (0.3, 0.2))),
        ("disk, contour", 1.0, "contour",
         region(F.circle_vertices(8 * n), 0.9 * n, (0.3, 0.2))),
        ("filled disk", 2.0, "set", region(F.circle_vertices(8 * n), 0.9 * n, (0.3, 0.2))),
        ("filled square, rotated", 2.0, "set",
         region(F.square_vertices(), 0.6 * n, (0.3, 0.2), 27.0)),
    ]
    return rows


def naive_dimension(image):
    """One grid at the origin, sizes 2**k from 2 px to extent/8, OLS (the common recipe)."""
    rows = np.flatnonzero(image.any(axis=1))
    cols = np.flatnonzero(image.any(axis=0))
    extent = max(rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1)
    sizes = [2 ** k for k in range(1, 31) if 2 ** k <= extent / 8]
    # a plain power law (no pixel offset): the recipe as commonly used
    return box_count_dimension(image, sizes=sizes, placement="grid",
                               max_offset_px=0).dimension


def ols_dimension(sizes, counts):
    s = np.asarray(sizes, float)
    c = np.asarray(counts, float)
    ok = c > 0
    if ok.sum() < 2:
        return float("nan")
    return float(-np.polyfit(np.log(s[ok]), np.log(c[ok]), 1)[0])


def porespy_python():
    """The porespy venv's python, built from the lock file when missing (None if it fails)."""
    py = os.path.join(PORESPY_VENV, "bin", "python")
    if not os.path.exists(py):
        print("building the porespy venv in %s (once)" % PORESPY_VENV, flush=True)
        try:
            subprocess.run(["/usr/bin/python3", "-m", "venv", PORESPY_VENV], check=True)
            subprocess.run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check",
                            "-r", PORESPY_LOCK], check=True)
        except (subprocess.CalledProcessError, OSError) as exc:
            print("porespy venv could not be built: %s" % exc)
            return None
    return py


class PorespyRunner:
    """porespy.metrics.boxcount in its own venv, one image at a time (None-safe: ``start``
    returns None when the venv cannot be built)."""

    def __init__(self, py, tmp):
        self.tmp = tmp
        runner = os.path.join(tmp, "runner.py")
        with open(runner, "w") as f:
            f.write(PORESPY_RUNNER)
        self.proc = subprocess.Popen([py, runner, str(PORESPY_REPEAT)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)

    @classmethod
    def start(cls, tmp):
        py = porespy_python()
        return None if py is None else cls(py, tmp)

    def measure(self, image):
        """{sizes, counts, time_s} of porespy's default box count of ``image``."""
        path = os.path.join(self.tmp, "image.npy")
        np.save(path, image)
        self.proc.stdin.write(path + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def timed(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t)
    return result, best


def profile_rows(n_samples, realisations):
    rows = []
    for family in ("Weierstrass-Mandelbrot", "fBm (Davies-Harte)"):
        for dim in (1.2, 1.3, 1.5, 1.7):
            est = {"boxcount": [], "higuchi": []}
            for seed in range(realisations):
                rng = np.random.default_rng(seed)
                h = (F.weierstrass_mandelbrot(n_samples, dim, rng) if family.startswith("W")
                     else F.fbm(n_samples, dim, rng))
                x = np.arange(n_samples, dtype=float)
                for method in est:
                    est[method].append(profile_dimension(x, h, method=method).dimension)
            rows.append({"profile": family, "exact": dim, "samples": n_samples,
                         "realisations": realisations,
                         **{m: {"mean": float(np.mean(v)), "sd": float(np.std(v, ddof=1)),
                                "bias": float(np.mean(v) - dim)} for m, v in est.items()}})
    return rows


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sets = results["sets"]
    names = [r["set"] for r in sets]
    y = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(8, 0.42 * len(names) + 1.5))
    ax.axvspan(-0.01, 0.01, color="0.9", label="±0.01")
    ax.scatter([r["D"] - r["exact"] for r in sets], y, marker="o", label="this project",
               zorder=3)
    ax.scatter([r["naive_2k_D"] - r["exact"] for r in sets], y, marker="x",
               label="naive 2^k, one grid")
    if all("porespy_D" in r for r in sets):
        ax.scatter([r["porespy_D"] - r["exact"] for r in sets], y, marker="^",
                   label="porespy 3.2.0 default (OLS)")
    ax.set_yticks(y, names, fontsize=8)
    ax.invert_yaxis()
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlim(-0.15, 0.15)
    ax.set_xlabel("D estimated - D exact (points beyond ±0.15 are off the axis)")
    ax.set_title("Box-counting dimension at %d px (%s)" % (results["canvas_px"],
                                                          results["date"][:10]), fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def measure_set(name, exact, kind, image, counted, ps):
    """One row: our fit of ``image``, the naive count and porespy (``ps``, or None) of the
    image porespy gets (``counted``: the drawn contour for contour rows). Our box count of it is
    timed just before and just after porespy's, so both see the machine's load of the moment."""
    if kind == "contour":
        fn = (lambda: contour_dimension(image))
    elif kind == "frame":
        fn = (lambda: box_count_dimension(image, window="frame"))
    else:
        fn = (lambda: box_count_dimension(image))
    fit, dt = timed(fn, OURS_REPEAT)

    def count():
        # the box count alone on the image porespy gets (for contour rows: without tracing)
        return timed(lambda: box_count_dimension(counted), OURS_REPEAT)[1]

    count_dt = count()
    row = {"set": name, "exact": exact, "of": kind, "D": fit.dimension,
           "abs_error": abs(fit.dimension - exact), "ci95": list(fit.ci95),
           "offset_sd": fit.offset_sd, "pixel_offset": fit.pixel_offset,
           "fit_range": fit.to_dict()["fit_range"], "time_s": dt,
           "naive_2k_D": naive_dimension(counted)}
    if ps is not None:
        r = ps.measure(counted)
        count_dt = min(count_dt, count())
        row.update(porespy_D=ols_dimension(r["sizes"], r["counts"]), porespy_time_s=r["time_s"],
                   speedup_vs_porespy=r["time_s"] / count_dt)
    row["count_time_s"] = count_dt
    print("%-36s %.4f  D %.4f  |err| %.4f  %.3f s" % (name, exact, fit.dimension,
                                                        abs(fit.dimension - exact), dt),
          flush=True)
    return row


def ablation(n):
    """D - exact of the sets session 1 missed, at their session-1 drawing level and now, under
    the session-1 fit (plain power law, extent/16), the dilation law to extent/16 and the
    dilation law to extent/32 (the default). Prints a markdown table; writes nothing."""
    def drawn(verts, size, shift, angle, contour):
        xy = F.to_pixels(verts, n, size, shift, angle)
        if not contour:
            return F.draw_polyline((n, n), xy)
        region = F.fill_polygon((n, n), xy)
        return draw_contours(region.shape, find_contours(region), inside=region)

    rows = []
    for name, exact, make, scale, size, shift, angle, contour in [
            ("quadratic Koch curve, off grid", F.DIM_QUADRATIC_KOCH, F.quadratic_koch_vertices,
             4, 0.8 * n, (1.3, 4.4), 8.0, False),
            ("Koch curve, off grid", F.DIM_KOCH, F.koch_vertices, 3, 0.8 * n, (7.3, 3.1), 13.0,
             False),
            ("Koch snowflake, contour", F.DIM_KOCH, F.snowflake_vertices, 3, 0.95 * n,
             (0.3, 0.7), 7.0, True)]:
        for level in (_level(size, scale), _fine(size, scale)):
            rows.append(("%s, level %d" % (name, level), exact, "object",
                         drawn(make(level), size, shift, angle, contour)))
    for name, exact, kind, image in exact_sets(n):
        if name.startswith(("Sierpinski", "Vicsek")):
            rows.append((name, exact, "frame" if kind == "frame" else "object", image))
    print("| set | plain power law, to extent/16 | dilation law, to extent/16 | "
          "dilation law, to extent/32 |")
    print("|---|---|---|---|")
    for name, exact, window, image in rows:
        d = [box_count_dimension(image, window=window, **options).dimension - exact
             for options in ({"fit_stop": 16, "max_offset_px": 0}, {"fit_stop": 16}, {})]
        print("| %s | %+.4f | %+.4f | %+.4f |" % (name, *d))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1024-px sets, 4096-sample profiles")
    ap.add_argument("--no-porespy", action="store_true", help="skip the porespy comparison")
    ap.add_argument("--ablation", action="store_true",
                    help="only print what each session-2 change did to the session-1 misses")
    args = ap.parse_args(argv)
    n = 1024 if args.quick else 4096
    if args.ablation:
        ablation(n)
        return 0
    sets = exact_sets(n)
    # the naive count and porespy see the image we count: the drawn contour for contour rows
    counted = {name: image if kind != "contour" else
               draw_contours(image.shape, find_contours(image), inside=image)
               for name, _, kind, image in sets}
    measured = []
    with tempfile.TemporaryDirectory() as tmp:
        ps = None if args.no_porespy else PorespyRunner.start(tmp)
        for name, exact, kind, image in sets:
            measured.append(measure_set(name, exact, kind, image, counted[name], ps))
        if ps is not None:
            ps.close()
    results = {
        "command": "benchmarks/fractal_accuracy.py" + (" --quick" if args.quick else ""),
        "machine": "%s, %d cores, %s" % (platform.platform(), os.cpu_count(),
                                        platform.python_version()),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "canvas_px": n,
        "sets": measured,
        "profiles": profile_rows(4096 if args.quick else 16384, 5),
    }
    if all("speedup_vs_porespy" in r for r in measured):
        slowest = min(measured, key=lambda r: r["speedup_vs_porespy"])
        results["speedup_min"] = {"set": slowest["set"],
                                  "speedup": slowest["speedup_vs_porespy"]}
    print()
    print("| set | exact | D | abs err | time s | count s | naive 2^k D (err) | "
          "porespy D (err) | porespy s | speed-up |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in measured:
        ps = ("%.4f (%.3f) | %.2f | %.0fx" % (r["porespy_D"], abs(r["porespy_D"] - r["exact"]),
                                              r["porespy_time_s"], r["speedup_vs_porespy"])
              if "porespy_D" in r else "- | - | -")
        print("| %s | %.4f | %.4f | %.4f | %.3f | %.3f | %.4f (%.3f) | %s |"
              % (r["set"], r["exact"], r["D"], r["abs_error"], r["time_s"], r["count_time_s"],
                 r["naive_2k_D"], abs(r["naive_2k_D"] - r["exact"]), ps))
    print()
    print("| profile | exact | boxcount mean (bias), sd | higuchi mean (bias), sd |")
    print("|---|---|---|---|")
    for r in results["profiles"]:
        print("| %s | %.1f | %s | %s |" % (r["profile"], r["exact"], *[
            "%.4f (%+.4f), %.4f" % (r[m]["mean"], r[m]["bias"], r[m]["sd"])
            for m in ("boxcount", "higuchi")]))
    if "speedup_min" in results:
        print("\nsmallest speed-up over porespy: %.1fx (%s); box counts %.3f-%.3f s"
              % (results["speedup_min"]["speedup"], results["speedup_min"]["set"],
                 min(r["count_time_s"] for r in measured),
                 max(r["count_time_s"] for r in measured)))
    docs = os.path.join(ROOT, "docs")
    os.makedirs(docs, exist_ok=True)
    suffix = "-quick" if args.quick else ""
    out = os.path.join(docs, "fractal-accuracy%s.json" % suffix)
    with open(out + ".tmp", "w") as f:
        json.dump(results, f, indent=1)
    os.replace(out + ".tmp", out)
    plot(results, os.path.join(docs, "fractal-accuracy%s.png" % suffix))
    print("\nwrote %s and its .png" % out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
