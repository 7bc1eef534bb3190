"""Benchmark: the active zone (freeze=true) against the full integration (freeze=false).

Two parts, each side by side in one run:

``scaling``: the CPU a deposited particle costs against the deposit's size. One growing deposit
per mode on one target; YADE's process logs its CPU time every ``--every`` particles while the
feed runs (settling after the last one is not counted), and the cost per particle at size N is
the slope of that CPU over the particles in (N / 1.25, N] (the marginal cost: what the N-th
particle costs, not the mean over the deposit, which hides growth). The plot is log-log with
the exponent b of cost ~ N^b fitted over the marked sizes. Targets: with the active zone, the
cost at 4500 particles at most 1.3 x the cost at 1000, and at 20 000 at most 1.5 x.

``paired``: the same deposits with and without the active zone (same seeds, parameters), the
statistics of the analysis (porosity, coordination, the pore-contour and surface-profile
dimensions) judged on 95 % intervals of the paired differences over the seeds, with the
tolerances fixed here before any run: porosity 0.01, coordination 0.1, dimensions 0.02
(benchmarks.deposit_levers.verdict: "within" only when the whole interval is).

    .venv/bin/python -m benchmarks.active_zone scaling [--quick] [--sizes 1000 2000 4500 ...]
        [--off-max 2000] [--set NAME=VALUE ...] [--reuse MODE:JSON ...]
        [--out docs/results/performance/active-zone-scaling.json]
    .venv/bin/python -m benchmarks.active_zone paired [--quick] [--particles 600] [--seeds 8]
        [--jobs 1] [--set NAME=VALUE ...] [--out docs/results/performance/active-zone-paired.json]

Both write a JSON and a PNG beside it. The scene: a plate 0.5 mm square, monodisperse 40 um
grains, stiffness_scale 0.01, feed_rate 2e5 per s (a dilute stream on this plate: scene.json's
inlet solid fraction), defaults otherwise; ``--set`` changes any of it.
"""

import argparse
import datetime
import json
import os
import sys

import numpy as np

from benchmarks.deposit_levers import (STATISTICS, difference_summary, fmt, folder_record,
                                       log_axes, machine, read_result, run_scenes, run_yade_json,
                                       save_figure, value_summary, verdict, work_directory,
                                       write_json_atomic)
from core import schema
from core.paths import REPO

SCENE = {"scene": "plate", "plate_width": 5e-4, "section_length": 5e-4, "d_min": 40e-6,
         "d_max": 40e-6, "stiffness_scale": 0.01, "feed_rate": 2e5, "vtk": False}
MODES = {"active_zone": {"freeze": True}, "full": {"freeze": False}}
# fixed before the runs (see the docstring)
TOLERANCE = {"porosity": 0.01, "coordination_number": 0.1, "fd_pore_contour": 0.02,
             "fd_surface_profile": 0.02, "fd_surface_profile_higuchi": 0.02}
SIZES = (1000, 2000, 4500, 10000, 20000)
WINDOW = 1.25  # the marginal cost at N: the CPU slope over particles in (N / WINDOW, N]
GROWING_WALL_S = 1e7  # a growing run's wall-time limit (s): four months

SCRIPT = r"""
import json, sys, time
sys.path[:0] = [%(scripts)r, %(repo)r]
import deposit
from yade import O
from core import schema
params = schema.resolve(json.loads(%(params)r))
every = %(every)d
log = []
d = deposit.Deposit(params)
insert = d.feed.insert
def logged_insert(*args):
    entered = insert(*args)
    n = d.counts["inserted"]
    if entered and n %% every == 0:
        in_yade = len(d.grains.ids)
        dynamic = in_yade - (len(d.zone.frozen) if d.zone else 0)
        log.append((d.grains.count(), n, time.process_time(), in_yade, dynamic,
                    O.interactions.countReal()))
        json.dump({"log": log, "done": False}, open(sys.argv[1], "w"))
    return entered
d.feed.insert = logged_insert
stop, wall, stats = d.run()
json.dump({"log": log, "done": True, "stop": stop, "cpu_s": time.process_time(),
           "counts": d.counts, "active_zone": d.zone.counts if d.zone else None,
           "coordination_number": stats["coordination_number"]}, open(sys.argv[1], "w"))
"""


def recorded_command(argv):
    """The command line as the result records it: without --keep's folder, a place on the
    machine that ran it."""
    args, out = list(argv), []
    while args:
        arg = args.pop(0)
        if arg == "--keep":
            del args[:1]
        elif not arg.startswith("--keep="):
            out.append(arg)
    return " ".join(["python -m benchmarks.active_zone"] + out)


def grow(params, every, work, name):
    """Run one growing deposit of ``params``; return its record: ``log`` rows (particles in the
    domain, particles inserted, CPU s of the YADE process, particles in YADE, dynamic ones,
    real contacts) every ``every`` insertions."""
    # not the mode's bare name: the script's folder comes first on sys.path
    return run_yade_json(SCRIPT % {"scripts": os.path.join(REPO, "yade_scripts"), "repo": REPO,
                                   "params": json.dumps(params), "every": every},
                         work, "grow_%s" % name, "active_zone.py")


def marginal_curve(log):
    """(sizes, CPU s per particle) at every log row past the first window: the marginal cost
    along the whole run, as marginal_costs computes it at the marked sizes."""
    sizes = [row[0] for row in log if row[0] >= WINDOW * log[0][0]] if log else []
    costs = marginal_costs(log, sizes)
    return [s for s in sizes if costs[s]], [costs[s] for s in sizes if costs[s]]


def marginal_costs(log, sizes):
    """CPU s per particle at each size of ``sizes``: the least-squares slope of CPU over the
    particles in the domain for the log rows in (N / WINDOW, N]; None where fewer than 2 rows
    lie there (the run did not reach N)."""
    n = np.array([row[0] for row in log], dtype=float)
    cpu = np.array([row[2] for row in log], dtype=float)
    out = {}
    for size in sizes:
        rows = (n > size / WINDOW) & (n <= size)
        out[size] = (float(np.polyfit(n[rows], cpu[rows], 1)[0])
                     if rows.sum() >= 2 and np.ptp(n[rows]) > 0 else None)
    return out


def power_law(costs):
    """Exponent b of cost ~ N^b fitted in log-log over the sizes with a cost, or None."""
    pairs = [(s, c) for s, c in costs.items() if c]
    if len(pairs) < 2:
        return None
    return float(np.polyfit(np.log([p[0] for p in pairs]), np.log([p[1] for p in pairs]), 1)[0])


def plot_scaling(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for mode, style in (("active_zone", "o-"), ("full", "s--")):
        record = result["modes"][mode]
        costs = {int(k): v for k, v in record["marginal_cpu_s"].items() if v}
        line = ax.plot(*marginal_curve(record["log"]), "-", lw=0.7, alpha=0.6)[0]
        if costs:
            b = record["exponent"]
            ax.plot(list(costs), list(costs.values()), style, color=line.get_color(),
                    label="%s (b = %s)" % (mode.replace("_", " "),
                                           "-" if b is None else "%.2f" % b))
    log_axes(ax, "particles in the deposit N", "CPU per deposited particle at N (s)",
             "marginal cost per particle (line: along the run; marks: the sizes fitted)")
    ax.legend(fontsize=8)
    save_figure(fig, path)


def scaling(args, base):
    sizes = [int(s) for s in args.sizes]
    limits = {"active_zone": max(sizes), "full": args.off_max}
    result = {"command": recorded_command(sys.argv[1:]),
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": machine(), "params": base, "window": WINDOW, "modes": {}}
    reused = {}
    for path in args.reuse:
        mode, _, file = path.rpartition(":")
        if mode not in MODES:
            raise SystemExit("active_zone.py: error: --reuse %s: MODE:JSON with MODE one of %s"
                             % (path, ", ".join(MODES)))
        reused[mode] = read_result(file, "active_zone.py")
    with work_directory(args.keep, "active-zone-") as work:
        for mode, settings in MODES.items():
            # no wall-time limit that matters: a growing run is stopped by its size alone
            params = schema.resolve(dict(base, n_particles=limits[mode],
                                         max_wall_time=GROWING_WALL_S, **settings))
            record = reused.get(mode) or grow(params, args.every, work, mode)
            record["params"] = params
            costs = marginal_costs(record["log"], sizes)
            record.update(marginal_cpu_s=costs, exponent=power_law(costs))
            result["modes"][mode] = record
            print("%s: %s; exponent %s" % (mode, ", ".join(
                "%d: %s" % (s, "-" if c is None else "%.3g s" % c) for s, c in costs.items()),
                record["exponent"]), flush=True)
            write_json_atomic(args.out, result)
    zone = result["modes"]["active_zone"]["marginal_cpu_s"]
    first = zone.get(sizes[0])
    result["ratios_to_first_size"] = {s: (c / first if c and first else None)
                                      for s, c in zone.items()}
    full = result["modes"]["full"]["marginal_cpu_s"]
    result["full_over_zone"] = {s: (full[s] / zone[s] if full.get(s) and zone.get(s) else None)
                                for s in sizes}
    write_json_atomic(args.out, result)
    plot_scaling(result, os.path.splitext(args.out)[0] + ".png")
    print("active zone, cost over the cost at %d: %s" % (sizes[0], result["ratios_to_first_size"]))
    print("full over active zone: %s" % result["full_over_zone"])


def paired(args, base):
    base = dict(base, n_particles=args.particles)
    scenes = {mode: dict(settings) for mode, settings in MODES.items()}
    if args.from_kept:
        runs = kept_runs(args.from_kept, args.seeds)
    else:
        with work_directory(args.keep, "active-zone-paired-") as work:
            runs = run_scenes(base, list(MODES), range(1, args.seeds + 1), work, jobs=args.jobs,
                              scenes=scenes)
    diffs = difference_summary(runs["active_zone"], runs["full"], STATISTICS)
    judged = {}
    for key in STATISTICS:
        half, text = verdict(diffs[key], TOLERANCE.get(key))
        judged[key] = dict(diffs[key], ci_half=half, verdict=text, tolerance=TOLERANCE.get(key))
        print("%-27s active zone - full: %-30s 95%% half-width %s: %s"
              % (key, fmt(diffs[key]), "-" if half is None else "%.3g" % half, text))
    cpu = {mode: value_summary(runs[mode], "cpu_time_s") for mode in MODES}
    speedups = [f["cpu_time_s"] / z["cpu_time_s"] for z, f in zip(runs["active_zone"], runs["full"])
                if z.get("cpu_time_s") and f.get("cpu_time_s")]
    result = {"command": recorded_command(sys.argv[1:]),
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": machine(), "params": base, "runs": runs, "differences": judged,
              "cpu_time_s": cpu, "cpu_speedup_per_seed": speedups}
    write_json_atomic(args.out, result)
    print("CPU full / active zone per seed: %s" % ", ".join("%.2f" % s for s in speedups))


def kept_runs(folder, seeds):
    """{mode: [record per seed]} of the seeds 1..``seeds`` whose runs of both modes finished in
    ``folder`` (a paired run's --keep folder, <mode>-seed<N>), analysed now."""
    runs = {mode: [] for mode in MODES}
    for seed in range(1, seeds + 1):
        folders = [os.path.join(folder, "%s-seed%d" % (mode, seed)) for mode in MODES]
        if all(os.path.isfile(os.path.join(f, "scene.json")) for f in folders):
            for mode, f in zip(MODES, folders):
                runs[mode].append(dict(folder_record(f), seed=seed))
    return runs


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("part", choices=("scaling", "paired"))
    parser.add_argument("--quick", action="store_true",
                        help="scaling to 300 particles (full to 200); paired: 60 particles, "
                        "2 seeds")
    parser.add_argument("--sizes", nargs="*", default=SIZES, help="scaling: the sizes marked")
    parser.add_argument("--off-max", type=int, default=2000,
                        help="scaling: the full integration's deposit size (it costs ~N^2)")
    parser.add_argument("--every", type=int, default=50, help="scaling: log every N insertions")
    parser.add_argument("--reuse", nargs="*", default=[], metavar="MODE:JSON",
                        help="scaling: take a mode's growing run from the raw log JSON a run of "
                        "this benchmark keeps (--keep DIR/grow_MODE.json; one stopped early counts "
                        "up to where it got) instead of running it")
    parser.add_argument("--particles", type=int, default=600, help="paired: deposit size")
    parser.add_argument("--seeds", type=int, default=8, help="paired: seeds 1..N")
    parser.add_argument("--jobs", type=int, default=1, help="paired: runs at a time")
    parser.add_argument("--from-kept", metavar="DIR",
                        help="paired: judge the seeds whose runs of both modes finished in DIR "
                        "(a paired run's --keep folder) instead of running")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a schema parameter on top of the scene (repeatable)")
    parser.add_argument("--keep", metavar="DIR", help="keep the runs' files in DIR")
    parser.add_argument("--out", default=None, help="JSON result")
    args = parser.parse_args()
    try:
        base = dict(SCENE, **dict(schema.parse_assignment(text) for text in args.set))
        schema.resolve(base)
    except schema.ParamError as exc:
        raise SystemExit("active_zone.py: error: %s" % exc)
    if args.quick:
        args.sizes, args.off_max, args.every = [150, 300], 200, 10
        args.particles, args.seeds = 60, 2
    if args.out is None:
        args.out = "docs/results/performance/active-zone-%s%s.json" % (
            args.part, "-quick" if args.quick else "")
    (scaling if args.part == "scaling" else paired)(args, base)


if __name__ == "__main__":
    main()
