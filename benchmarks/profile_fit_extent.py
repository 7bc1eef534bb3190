"""Benchmark: how large a deposit the surface profile's box-count dimension needs.

The analysis reports the profile's box-count D only from a fit over a decade of sizes whose
log-log points lie on a line (R^2 >= 0.99, docs/analysis.md); on thin DEM deposits it is
refused (docs/performance.md). This runs the analysis, with its
defaults, on synthetic ballistic deposits (analysis.packing.ballistic_deposit: spheres of the
deposits' diameters, 30-60 um, falling straight down and sticking at first contact) on plates of
``--widths`` across the flow and a 0.25 mm section, ``--particles`` each, ``--seeds`` seeds, and
tabulates thickness, profile fit status and R^2, beside the Higuchi D. No YADE; under a minute
(``--quick``: one width, two sizes, one seed).

    .venv/bin/python -m benchmarks.profile_fit_extent \
        --out docs/results/performance/profile-fit-extent.json
"""

import argparse
import datetime
import json
import os
import sys
import tempfile

from analysis.analyze import analyze_run
from analysis.packing import ballistic_deposit, write_csv
from benchmarks.deposit_levers import machine, write_json_atomic

RADIUS_RANGE_M = (15e-6, 30e-6)  # the schema's default diameters, 30-60 um
SECTION_LENGTH_M = 2.5e-4


def plate(width_m):
    """A plate target (scene.json form) ``width_m`` across the flow, SECTION_LENGTH_M along x."""
    return {"type": "plate", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
            "x_range": [0.0, SECTION_LENGTH_M], "y_range": [-width_m / 2, width_m / 2]}


def profile_record(width_m, n, seed, work):
    """Analyse one synthetic deposit; its thickness, porosity and the profile's fits."""
    target = plate(width_m)
    run = os.path.join(work, "w%g-n%d-s%d" % (width_m, n, seed))
    os.makedirs(run)
    write_csv(os.path.join(run, "packing.csv"),
              ballistic_deposit(n, RADIUS_RANGE_M, target, seed=seed))
    with open(os.path.join(run, "scene.json"), "w") as f:
        json.dump({"params": {"scene": "plate"}, "target": target}, f)
    result = analyze_run(run, figures=False)
    box = result["fd_surface_profile"]
    refused = box.get("refused_fit") or {}  # a refused fit keeps its data, R^2 among it
    return {"width_m": width_m, "particles": n, "seed": seed,
            "mean_thickness_m": result["analysed"]["mean_thickness_m"],
            "porosity": result["porosity"], "box_status": box["status"],
            "box_dimension": box["dimension"], "box_r2": box.get("r2", refused.get("r2")),
            "box_note": box["note"],
            "higuchi_dimension": result["fd_surface_profile_higuchi"]["dimension"]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--widths", type=float, nargs="+", default=[3e-3, 6e-3],
                        help="plate widths across the flow, m (default 3e-3 6e-3)")
    parser.add_argument("--particles", type=int, nargs="+", default=[1500, 3000, 6000])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--quick", action="store_true",
                        help="one width (3 mm), 1500 and 3000 particles, one seed")
    parser.add_argument("--out", default="docs/results/performance/profile-fit-extent.json")
    args = parser.parse_args()
    if args.quick:
        args.widths, args.particles, args.seeds = [3e-3], [1500, 3000], 1
    if min(args.widths) <= 2 * SECTION_LENGTH_M or min(args.particles) < 1 or args.seeds < 1:
        raise SystemExit("profile_fit_extent.py: error: --widths: allowed > %g m; --particles, "
                         "--seeds: allowed integers >= 1" % (2 * SECTION_LENGTH_M))
    print("| width mm | particles | seed | thickness um | porosity | profile box count | R^2 "
          "| Higuchi D |")
    print("|---|---|---|---|---|---|---|---|")
    records = []
    with tempfile.TemporaryDirectory(prefix="profile-extent-") as work:
        for width in args.widths:
            for n in args.particles:
                for seed in range(1, args.seeds + 1):
                    r = profile_record(width, n, seed, work)
                    records.append(r)
                    print("| %g | %d | %d | %.0f | %.3f | %s | %s | %s |" % (
                        1e3 * width, n, seed, 1e6 * r["mean_thickness_m"], r["porosity"],
                        r["box_status"] if r["box_dimension"] is None
                        else "%.3f" % r["box_dimension"],
                        "-" if r["box_r2"] is None else "%.4f" % r["box_r2"],
                        "-" if r["higuchi_dimension"] is None
                        else "%.3f" % r["higuchi_dimension"]), flush=True)
    write_json_atomic(args.out, {
        "command": " ".join(["python -m benchmarks.profile_fit_extent"] + sys.argv[1:]),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": machine(), "radius_range_m": RADIUS_RANGE_M,
        "section_length_m": SECTION_LENGTH_M, "records": records})
    print("written", args.out)


if __name__ == "__main__":
    main()
