"""Benchmark: freezing buried resting particles (freeze=true, default) against freeze=false.

The same lean tube deposits (same seeds) are run both ways, one after the other on one core, at
each deposit size; the table gives steps, CPU time and steps per CPU second of the YADE
process, how many particles were frozen (and thawed again by impacts), and the deposit
statistics of each with the frozen run's difference from the unfrozen one. A small tube
(1 mm diameter, 0.3 mm section) makes a deposit several particle layers thick from a few hundred
particles, so particles get buried; stiffness_scale 0.01 keeps each run within minutes on the
shared 2-core machine. Run:

    .venv/bin/python benchmarks/freezing.py [--quick] [--particles 400 1000] [--seeds 2]
        [--out docs/performance/freezing.json]
"""

import argparse
import datetime
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from deposit_levers import (STATISTICS, deposit_record, difference_summary, fmt,  # noqa: E402
                            machine, value_summary, write_json_atomic)

from fouling.errors import UserError  # noqa: E402

SCENE = {"scene": "tube", "tube_diameter": 1e-3, "section_length": 3e-4, "stiffness_scale": 0.01,
         "vtk": False}
SPEED = ("steps", "cpu_time_s", "steps_per_cpu_s", "cpu_s_per_deposited")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="150 particles, one seed")
    parser.add_argument("--particles", type=int, nargs="+", default=None)
    parser.add_argument("--seeds", type=int, default=None)
    parser.add_argument("--max-wall", type=float, default=1800.0,
                        help="wall-time limit of each run, s")
    parser.add_argument("--out", default="docs/performance/freezing.json")
    args = parser.parse_args()
    sizes = args.particles or ([150] if args.quick else [400, 1000])
    seeds = args.seeds or (1 if args.quick else 2)
    sizes_out = []
    with tempfile.TemporaryDirectory(prefix="freezing-") as work:
        for n in sizes:
            runs = {"freeze": [], "no_freeze": []}
            for seed in range(1, seeds + 1):
                for name, freeze in (("freeze", True), ("no_freeze", False)):
                    params = dict(SCENE, n_particles=n, seed=seed, freeze=freeze,
                                  max_wall_time=args.max_wall)
                    try:
                        rec = deposit_record(params, work)
                    except UserError as exc:  # recorded, and the other runs still made
                        rec = dict({k: None for k in SPEED + STATISTICS}, error=str(exc),
                                   stop_reason="failed")
                        runs[name].append(dict(rec, seed=seed))
                        print("%4d %-9s seed %d: failed: %s" % (n, name, seed, exc), flush=True)
                        continue
                    rec.update(seed=seed, steps_per_cpu_s=rec["steps"] / rec["cpu_time_s"])
                    runs[name].append(rec)
                    print("%4d %-9s seed %d: %s, %d deposited, %d steps, cpu %.1f s, "
                          "%.0f steps/cpu s, frozen at end %s, phi %s"
                          % (n, name, seed, rec["stop_reason"], rec["deposited"], rec["steps"],
                             rec["cpu_time_s"], rec["steps_per_cpu_s"],
                             rec["freezing"]["frozen_at_end"], rec["porosity"]), flush=True)
            on, off = runs["freeze"], runs["no_freeze"]
            sizes_out.append({
                "n_particles": n, "runs": runs,
                "speed": {k: {"freeze": value_summary(on, k), "no_freeze": value_summary(off, k)}
                          for k in SPEED},
                "cpu_ratio_no_freeze_over_freeze": [b["cpu_time_s"] / a["cpu_time_s"]
                                                    for a, b in zip(on, off)
                                                    if a["cpu_time_s"] and b["cpu_time_s"]],
                "values": {k: {"freeze": value_summary(on, k), "no_freeze": value_summary(off, k)}
                           for k in STATISTICS},
                "freeze_minus_no_freeze": difference_summary(on, off)})
    result = {"command": "benchmarks/freezing.py" + (" --quick" if args.quick else "")
              + " --particles %s --seeds %d" % (" ".join(map(str, sizes)), seeds),
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": machine(), "scene": SCENE, "sizes": sizes_out}
    write_json_atomic(args.out, result)
    print("\n| particles | quantity | freeze | no freeze | freeze - no freeze |")
    print("|---|---|---|---|---|")
    for size in sizes_out:
        for key in SPEED:
            print("| %d | %s | %s | %s | |" % (size["n_particles"], key,
                                             fmt(size["speed"][key]["freeze"]),
                                             fmt(size["speed"][key]["no_freeze"])))
        for key in STATISTICS:
            print("| %d | %s | %s | %s | %s |" % (size["n_particles"], key,
                                                fmt(size["values"][key]["freeze"]),
                                                fmt(size["values"][key]["no_freeze"]),
                                                fmt(size["freeze_minus_no_freeze"][key])))
        print("| %d | CPU ratio no freeze / freeze | %s | | |"
              % (size["n_particles"], ", ".join("%.2f" % r for r in
                                                size["cpu_ratio_no_freeze_over_freeze"])))
    print("written", args.out)


if __name__ == "__main__":
    main()
