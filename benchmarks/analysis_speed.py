"""Time the whole analysis (analyze_run) of synthetic deposits of 20 000 spheres.

The deposits are random sequential ballistic deposits (analysis.packing.ballistic_deposit):
spheres of diameter 30-60 um fall straight down onto a plate or a tube and stick at their first
contact. Each is written as a run directory (packing.csv + scene.json) in a temporary folder and
analysed with the default settings, as `fouling analyze` would; the table gives the wall time of
each step. Run:

    .venv/bin/python -m benchmarks.analysis_speed [--particles 20000] [--repeat 1]
"""

import argparse
import json
import os
import platform
import tempfile
import time

from analysis.analyze import analyze_run
from analysis.packing import ballistic_deposit, write_csv

TARGETS = {
    "plate": {"type": "plate", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
              "x_range": [0.0, 1e-3], "y_range": [-1e-3, 1e-3]},
    "tube": {"type": "tube", "axis_point": [0.0, 0.0, 0.0], "axis_dir": [1.0, 0.0, 0.0],
             "radius": 1e-3, "x_range": [0.0, 1e-3]},
}
RADIUS_RANGE_M = (15e-6, 30e-6)


def _dimension(fit):
    """D to 3 decimals, or "none (status)" where the analysis reports none."""
    return "none (%s)" % fit["status"] if fit["dimension"] is None else "%.3f" % fit["dimension"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=20000)
    parser.add_argument("--repeat", type=int, default=1, help="analyses per deposit (best kept)")
    args = parser.parse_args()
    print("machine: %s, %d cores; python %s" % (platform.platform(), os.cpu_count(),
                                               platform.python_version()))
    print("| target | particles | deposit made (s) | analyze_run best of %d (s) | px (um) | "
          "section (px) | porosity | D pore contour | D profile (box) |" % args.repeat)
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, target in TARGETS.items():
            t0 = time.perf_counter()
            packing = ballistic_deposit(args.particles, RADIUS_RANGE_M, target, seed=1)
            made = time.perf_counter() - t0
            run = os.path.join(tmp, name)
            os.makedirs(run)
            write_csv(os.path.join(run, "packing.csv"), packing)
            with open(os.path.join(run, "scene.json"), "w") as fh:
                json.dump({"params": {"scene": name}, "target": target}, fh)
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                result = analyze_run(run)
                times.append(time.perf_counter() - t0)
            w = result["analysed"]["window_m"]
            px = result["analysed"]["px_m"]
            print("| %s | %d | %.2f | %.2f | %.2f | %dx%d | %.4f | %s | %s |" % (
                name, len(packing), made, min(times), px * 1e6, round((w[1] - w[0]) / px),
                round((w[3] - w[2]) / px), result["porosity"],
                _dimension(result["fd_pore_contour"]), _dimension(result["fd_surface_profile"])))


if __name__ == "__main__":
    main()
