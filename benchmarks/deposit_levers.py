"""Benchmark: the lean scene (lean=true) against the straightforward one (lean=false).

The same small tube deposits (same seeds; stiffness_scale 0.01 by default, so they fit a few
minutes) are run both ways, one after the other on one core; the table gives wall time, time per deposited
particle, throughput, and the deposit statistics (porosity, coordination number, pore-contour and
surface-profile dimension) of each, with the lean scene's difference from the straightforward
scene as mean and seed-to-seed spread. A straightforward run that does not finish within
``--max-wall`` seconds is stopped there (stop_reason wall_time_limit) and compared by throughput
only. Run:

    .venv/bin/python benchmarks/deposit_levers.py [--quick] [--particles N] [--seeds 3]
        [--stiffness-scale 0.01] [--max-wall S] [--out docs/performance/levers.json]
"""

import argparse
import datetime
import json
import math
import os
import platform
import resource
import statistics
import tempfile

from analysis.analyze import analyze_run
from fouling.errors import UserError
from fouling.rundeposit import run_deposit

STATISTICS = ("porosity", "coordination_number", "fd_pore_contour", "fd_surface_profile")


def machine():
    """One line naming the machine, for the committed results."""
    return "%s, %d cores, python %s" % (platform.platform(), os.cpu_count(),
                                        platform.python_version())


def write_json_atomic(path, data):
    """Write ``data`` to ``path`` through a temporary name (nothing half-written)."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
    os.replace(tmp, path)


def children_cpu_s():
    """CPU time (user + system, s) of this process' finished children: the YADE runs.

    Reported beside wall time because a YADE run waits in O.run's polling between steps, so
    its wall time is not all computation."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def log_axes(ax, xlabel, ylabel, title):
    """Log-log axes with their labels and a small title."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)


def save_figure(fig, path):
    """Save a matplotlib figure as PNG through a temporary name, and close it."""
    import matplotlib.pyplot as plt
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    os.replace(tmp, path)


def deposit_record(params, work_dir):
    """Run one deposit and analyse it; return its times, counts and statistics.

    A run stopped at a time or feed limit (exit code 3) keeps its files and is recorded with its
    stop reason; the statistics of an unfinished or too sparse deposit are None with the
    analysis' reason in ``analysis_note``.
    """
    out = tempfile.mkdtemp(prefix="run-", dir=work_dir)
    cpu_before = children_cpu_s()
    try:
        scene = run_deposit(params, out, force=True)
    except UserError as exc:
        if exc.exit_code != 3:
            raise
        with open(os.path.join(out, "scene.json")) as f:
            scene = json.load(f)
    record = {"stop_reason": scene["stop_reason"], "wall_time_s": scene["wall_time_s"],
              "sim_time_s": scene["sim_time_s"], "steps": scene["steps"], "dt_s": scene["dt"],
              "fed": scene["counts"]["fed"], "deposited": scene["counts"]["deposited"],
              "max_overlap_over_radius": scene["contacts"]["max_overlap_over_radius"],
              "freezing": scene.get("freezing"), "cpu_time_s": children_cpu_s() - cpu_before}
    record["wall_s_per_deposited"] = (record["wall_time_s"] / record["deposited"]
                                      if record["deposited"] else None)
    record["cpu_s_per_deposited"] = (record["cpu_time_s"] / record["deposited"]
                                     if record["deposited"] else None)
    record["deposited_per_wall_s"] = record["deposited"] / record["wall_time_s"]
    record["deposited_per_sim_s"] = record["deposited"] / record["sim_time_s"]
    if scene["stop_reason"] != "rest":
        record.update({k: None for k in STATISTICS})
        record["analysis_note"] = "not analysed: stopped at %s" % scene["stop_reason"]
        return record
    return add_statistics(record, out)


def add_statistics(record, run_dir):
    """Fill ``record`` with the STATISTICS of the packing in ``run_dir`` (analyze_run, default
    settings); None with the analysis' reason in ``analysis_note`` where it refuses. Returns it."""
    record.update({k: None for k in STATISTICS})
    try:
        result = analyze_run(run_dir, figures=False)
    except ValueError as exc:
        record["analysis_note"] = str(exc)
        return record
    record["porosity"] = result["porosity"]
    record["coordination_number"] = result["coordination_number"]
    for key in ("fd_pore_contour", "fd_surface_profile"):
        record[key] = result[key]["dimension"]
    return record


def difference_summary(records, reference_records, keys=STATISTICS):
    """Mean and sample SD over seeds of (record - reference) for each statistic.

    Seeds where either side has no value are left out; ``n`` says how many were used.
    """
    out = {}
    for key in keys:
        diffs = [a[key] - b[key] for a, b in zip(records, reference_records)
                 if a[key] is not None and b[key] is not None]
        out[key] = {"mean": statistics.mean(diffs) if diffs else None,
                    "sd": statistics.stdev(diffs) if len(diffs) > 1 else None, "n": len(diffs)}
    return out


def value_summary(records, key):
    """Mean and sample SD over seeds of one recorded quantity (None values left out)."""
    values = [r[key] for r in records if r[key] is not None]
    return {"mean": statistics.mean(values) if values else None,
            "sd": statistics.stdev(values) if len(values) > 1 else None, "n": len(values)}


def fmt(summary, digits=4):
    """'mean +- sd (n)' text of a value_summary / difference_summary entry."""
    if summary["mean"] is None:
        return "-"
    sd = "" if summary["sd"] is None else " +- %.*g" % (digits, summary["sd"])
    return "%.*g%s (n=%d)" % (digits, summary["mean"], sd, summary["n"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="15 particles, 40 s wall limit")
    parser.add_argument("--particles", type=int, default=None)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--max-wall", type=float, default=None,
                        help="wall-time limit of each run, s (default 240, quick 40)")
    parser.add_argument("--stiffness-scale", type=float, default=0.01)
    parser.add_argument("--out", default="docs/performance/levers.json")
    args = parser.parse_args()
    n = args.particles or (15 if args.quick else 30)
    max_wall = args.max_wall or (40.0 if args.quick else 240.0)
    base = {"scene": "tube", "n_particles": n, "stiffness_scale": args.stiffness_scale,
            "vtk": False, "max_wall_time": max_wall}
    runs = {"lean": [], "straightforward": []}
    with tempfile.TemporaryDirectory(prefix="levers-") as work:
        for seed in range(1, args.seeds + 1):
            for name, lean in (("lean", True), ("straightforward", False)):
                rec = deposit_record(dict(base, seed=seed, lean=lean), work)
                rec["seed"] = seed
                runs[name].append(rec)
                print("%-15s seed %d: %s, %d/%d deposited, wall %.1f s, cpu %.1f s, sim %.3g s, "
                      "phi %s" % (name, seed, rec["stop_reason"], rec["deposited"], rec["fed"],
                                  rec["wall_time_s"], rec["cpu_time_s"], rec["sim_time_s"],
                                  rec["porosity"]), flush=True)
    lean, plain = runs["lean"], runs["straightforward"]
    speed = {key: {"lean": value_summary(lean, key), "straightforward": value_summary(plain, key)}
             for key in ("wall_time_s", "cpu_time_s", "wall_s_per_deposited",
                        "cpu_s_per_deposited", "deposited_per_wall_s",
                         "deposited_per_sim_s")}
    ratios = {key: [p[key] / q[key] for p, q in zip(plain, lean) if p[key] and q[key]]
              for key in ("wall_s_per_deposited", "cpu_s_per_deposited")}
    result = {
        "command": "benchmarks/deposit_levers.py" + (" --quick" if args.quick else "") +
                   " --particles %d --seeds %d --max-wall %g --stiffness-scale %g"
                   % (n, args.seeds, max_wall, args.stiffness_scale),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": machine(), "base_params": base, "runs": runs, "speed": speed,
        "speedup_per_deposited": {key: {"values": r, "geometric_mean": (math.exp(statistics.mean(
            math.log(x) for x in r)) if r else None)} for key, r in ratios.items()},
        "lean_minus_straightforward": difference_summary(lean, plain),
        "values": {k: {"lean": value_summary(lean, k), "straightforward": value_summary(plain, k)}
                   for k in STATISTICS},
    }
    write_json_atomic(args.out, result)
    print("\n| quantity | lean | straightforward | lean - straightforward |")
    print("|---|---|---|---|")
    for key in speed:
        print("| %s | %s | %s | |" % (key, fmt(speed[key]["lean"]),
                                       fmt(speed[key]["straightforward"])))
    for key in STATISTICS:
        print("| %s | %s | %s | %s |" % (key, fmt(result["values"][key]["lean"]),
                                          fmt(result["values"][key]["straightforward"]),
                                          fmt(result["lean_minus_straightforward"][key])))
    print("speed-up per deposited particle (straightforward/lean):", ratios)
    print("written", args.out)


if __name__ == "__main__":
    main()
