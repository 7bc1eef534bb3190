"""Benchmark: freezing buried resting particles (freeze=true) against freeze=false (default).

The same lean tube deposits (same seeds) are run both ways, one after the other on one core, at
each deposit size; the table gives steps, CPU time and steps per CPU second of the YADE
process, how many particles were frozen (and thawed again by impacts), and the deposit
statistics of each with the frozen run's difference from the unfrozen one. A small tube
(1 mm diameter, 0.3 mm section) makes a deposit several particle layers thick from a few hundred
particles, so particles get buried; stiffness_scale 0.01 keeps each run within minutes on the
shared 2-core machine. A second part (benchmarks/freezing_steps.py) times the deposits' check on
blocks of n^3 resting spheres with their lowest layers frozen or buried, which is what freezing
saves in a deposit that many particles deep. ``--set NAME=VALUE`` changes the deposits' scene,
e.g. ``--set stiffness_scale=1 --set section_length=5e-4`` for the studies' tube rows. Run:

    .venv/bin/python -m benchmarks.freezing [--quick] [--particles 400 1000] [--seeds 2]
        [--block-sides 10 16] [--set NAME=VALUE ...] [--keep DIR]
        [--out docs/results/performance/freezing.json]
        (an empty list skips a part)
"""

import argparse
import datetime
import json
import os

from benchmarks.deposit_levers import (STATISTICS, deposit_record, difference_summary, fmt,
                                       machine, save_figure, value_summary, work_directory,
                                       write_json_atomic)

from core import schema, yadelaunch  # noqa: E402
from core.errors import UserError  # noqa: E402

SCENE = {"scene": "tube", "tube_diameter": 1e-3, "section_length": 3e-4, "stiffness_scale": 0.01,
         "vtk": False}
SPEED = ("steps", "cpu_time_s", "steps_per_cpu_s", "cpu_s_per_deposited")
BLOCK_FRACTIONS = ("0.5", "0.8", "0.9")
BLOCK_SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "freezing_steps.py")


def block_costs(sides, checks, work_dir):
    """Rows of freezing_steps.py (CPU s per step by fraction frozen/buried) for each block side."""
    rows = []
    for n in sides:
        out = os.path.join(work_dir, "block-%d.json" % n)
        yadelaunch.run(BLOCK_SCRIPT, [out, n, checks] + list(BLOCK_FRACTIONS), check=True,
                       capture_output=True)
        with open(out) as f:
            block = json.load(f)["rows"]
        base = block[0]["cpu_s_per_step"]
        for row in block:
            row["speedup_over_dynamic"] = base / row["cpu_s_per_step"]
            print("%6d particles: %4.2f of layers %-7s %6d contacts %.3g ms/step, speed-up %.2f"
                  % (row["particles"], row["fraction_of_layers"], row["mode"], row["contacts"],
                     1e3 * row["cpu_s_per_step"], row["speedup_over_dynamic"]), flush=True)
        rows += block
    return rows


def plot_blocks(rows, path):
    """Speed-up of a check over all-dynamic against the fraction of layers frozen or buried."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for n in sorted({r["particles"] for r in rows}):
        for mode, style in (("buried", "o-"), ("frozen", "s--")):
            pts = [(0.0, 1.0)] + [(r["chosen"] / r["particles"], r["speedup_over_dynamic"])
                                  for r in rows if r["particles"] == n and r["mode"] == mode]
            ax.plot(*zip(*pts), style, label="%d spheres, %s" % (n, mode))
    ax.set_xlabel("fraction of the block's spheres frozen / buried (lowest layers)")
    ax.set_ylabel("speed-up of a deposit check")
    ax.set_yscale("log")
    ax.set_title("freezing: cost of a check on a resting block", fontsize=10)
    ax.legend(fontsize=8)
    save_figure(fig, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="150 particles, one seed")
    parser.add_argument("--particles", type=int, nargs="*", default=None)
    parser.add_argument("--seeds", type=int, default=None)
    parser.add_argument("--max-wall", type=float, default=1800.0,
                        help="wall-time limit of each run, s")
    parser.add_argument("--block-sides", type=int, nargs="*", default=None,
                        help="sides n of the n^3 blocks timed (default 10 16, quick 6)")
    parser.add_argument("--block-checks", type=int, default=5)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="change a parameter of the deposits' scene (repeatable)")
    parser.add_argument("--keep", metavar="DIR",
                        help="keep every run's files in DIR (default: a temporary directory)")
    parser.add_argument("--out", default="docs/results/performance/freezing.json")
    args = parser.parse_args()
    try:
        scene = dict(SCENE, **dict(schema.parse_assignment(a) for a in args.set))
    except schema.ParamError as exc:
        parser.error(str(exc))
    sides = args.block_sides if args.block_sides is not None else ([6] if args.quick else [10, 16])
    sizes = args.particles if args.particles is not None else ([150] if args.quick else [400, 1000])
    seeds = args.seeds or (1 if args.quick else 2)
    sizes_out = []
    with work_directory(args.keep, "freezing-") as work:
        blocks = block_costs(sides, args.block_checks, work)
        for n in sizes:
            runs = {"freeze": [], "no_freeze": []}
            for seed in range(1, seeds + 1):
                for name, freeze in (("freeze", True), ("no_freeze", False)):
                    params = dict(scene, n_particles=n, seed=seed, freeze=freeze,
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
    result = {"command": "python -m benchmarks.freezing" + (" --quick" if args.quick else "")
              + " --particles %s --seeds %d --block-sides %s --block-checks %d"
              % (" ".join(map(str, sizes)), seeds, " ".join(map(str, sides)), args.block_checks)
              + "".join(" --set " + a for a in args.set),
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": machine(), "scene": scene, "sizes": sizes_out, "blocks": blocks}
    write_json_atomic(args.out, result)
    if blocks:
        plot_blocks(blocks, os.path.splitext(args.out)[0] + ".png")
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
