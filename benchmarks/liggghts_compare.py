"""Benchmark: time-to-deposit of the lean YADE scene against a straightforward LIGGGHTS 3.8 run.

The same scene and parameters (benchmarks/liggghts/deck.py writes the LIGGGHTS deck from the
schema), one after the other on one core, for each seed: LIGGGHTS inserting n particles at the
inlet plane far upstream and integrating every step until those that stay are at rest (the
same kinetic-energy rule), then YADE's lean deposit of n particles (YADE feeds until n are
present), stopped at a multiple of LIGGGHTS' CPU time if it has not come to rest by then. The default scene is the one both codes model the same way (``EQUAL_PHYSICS``): a
horizontal plate under a flow along gravity, no adhesion, no twisting resistance, restitution
0.3 (the lowest LIGGGHTS' hertz dashpot reaches with the model's damping is 0.214). The table
gives wall and CPU time, steps and steps per CPU second of each, then the deposit statistics of
both packings through the same analysis (``analysis.analyze.analyze_run``; the LIGGGHTS dump
becomes a packing.csv with a scene.json naming the target). Run:

    .venv/bin/python -m benchmarks.liggghts_compare [--quick] [--particles 100] [--seeds 1 2]
        [--stiffness-scale 1] [--max-sim-time 0.1] [--yade-wall-factor 4]
        [--set NAME=VALUE ...] [--keep DIR] [--out docs/results/performance/liggghts.json]
"""

import argparse
import datetime
import json
import os
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

from analysis.packing import read_liggghts_dump
from benchmarks.deposit_levers import (STATISTICS, add_statistics, children_cpu_s,
                                       deposit_record, machine, write_json_atomic)
from benchmarks.liggghts.deck import derived, target_description, write_deck
from core import schema
from core.errors import UserError

# The scene both codes model the same way (docs/performance.md, "LIGGGHTS 3.8"): a plate facing a
# flow along gravity, where particles settle under gravity; no adhesion (LIGGGHTS has no DMT),
# no twisting resistance (LIGGGHTS has none); restitution 0.3, within the range LIGGGHTS'
# hertz dashpot can give the model's damping; 0.1 m/s (near the stagnation point) so that the
# rebounds (2 e v / g of flight) and the rolling the rolling resistance stops (~v / (0.14 g))
# last milliseconds, not tens of them, for codes that integrate every step at 5e-10 s.
EQUAL_PHYSICS = {"scene": "plate", "surface_energy": 0.0, "twisting_resistance": 0.0,
                 "restitution": 0.3, "inlet_speed": 0.1}

STOP_LINE = re.compile(r"^STOP time (\S+) atoms (\d+) ke (\S+) bound (\S+)", re.M)
STEP_LINE = re.compile(r"^\s*(\d+)\s+\S+\s+\d+\s+\S+\s*$", re.M)
LOOP_LINE = re.compile(r"^Loop time of (\S+) on")


def packing_run_dir(dump_path, target, out_dir):
    """Write ``out_dir``/packing.csv (id,x,y,z,r, %.17g) from the last snapshot of a LIGGGHTS
    dump, and a scene.json naming the target, so analyze_run reads it like a YADE run."""
    packing = read_liggghts_dump(dump_path)
    os.makedirs(out_dir, exist_ok=True)
    rows = np.column_stack([np.arange(len(packing.radii_m)), packing.centres_m, packing.radii_m])
    np.savetxt(os.path.join(out_dir, "packing.csv"), rows, fmt="%.17g", delimiter=",",
               header="id,x,y,z,r", comments="")
    with open(os.path.join(out_dir, "scene.json"), "w") as f:
        json.dump({"target": target, "source": "LIGGGHTS 3.8 dump %s" % dump_path}, f, indent=1)
    return len(packing.radii_m)


def log_warnings(text):
    """Each distinct WARNING of a LIGGGHTS log (its first non-blank line of text) and how often
    it appears: {message: count}."""
    lines, found = text.splitlines(), {}
    for k, line in enumerate(lines):
        if not line.startswith("WARNING"):
            continue
        message = line[len("WARNING:"):].strip()
        for follow in lines[k + 1:k + 3]:
            if message:
                break
            message = follow.strip()
        found[message] = found.get(message, 0) + 1
    return found


def liggghts_record(params, work_dir):
    """Write the deck, run LIGGGHTS in ``work_dir`` and analyse its packing; return a record."""
    values = write_deck(work_dir, params)
    cpu_before, start = children_cpu_s(), time.time()
    with open(os.path.join(work_dir, "run.log"), "w") as log:
        code = subprocess.call(["liggghts", "-in", "in.deposit"], cwd=work_dir, stdout=log,
                               stderr=subprocess.STDOUT)
    wall, cpu = time.time() - start, children_cpu_s() - cpu_before
    with open(os.path.join(work_dir, "run.log")) as f:
        text = f.read()
    stop = STOP_LINE.search(text)
    if code != 0 or stop is None:
        raise UserError("LIGGGHTS failed (exit %d); see %s" % (code,
                                                              os.path.join(work_dir, "run.log")))
    sim_time, atoms, ke, bound = float(stop[1]), int(stop[2]), float(stop[3]), float(stop[4])
    steps = max(int(m) for m in STEP_LINE.findall(text))
    loop_s = sum(float(m[1]) for m in map(LOOP_LINE.match, text.splitlines()) if m)
    run_dir = os.path.join(work_dir, "packing")
    p = schema.resolve(params)
    deposited = packing_run_dir(os.path.join(work_dir, "post", "deposit.dump"),
                                target_description(p, values), run_dir)
    record = {"stop_reason": "rest" if ke <= bound else "sim_time_limit", "wall_time_s": wall,
              "cpu_time_s": cpu, "loop_time_s": loop_s, "sim_time_s": sim_time, "steps": steps,
              "dt_s": values["dt_s"], "fed": p["n_particles"], "atoms_at_stop": atoms,
              "deposited": deposited,
              "kinetic_energy_over_rest_bound": ke / bound,
              "steps_per_cpu_s": steps / cpu,
              "cpu_s_per_deposited": cpu / deposited if deposited else None,
              "liggghts_restitution": values["liggghts_restitution"],
              "cohesion_energy_density_j_m3": values["cohesion_energy_density_j_m3"],
              "warnings": log_warnings(text)}
    return add_statistics(record, run_dir)


def compare_seed(params, work, keep, yade_wall_factor):
    """LIGGGHTS, then YADE lean, on ``params``; return {"yade_lean":, "liggghts":, ratios}.

    LIGGGHTS runs first so that YADE's wall-time limit can be ``yade_wall_factor`` times the
    CPU time LIGGGHTS took: a YADE run stopped there, not at rest, still bounds the ratio
    (its CPU time is then a lower bound of its time-to-deposit)."""
    lig_dir = os.path.join(work, "liggghts-seed%d" % params["seed"])
    lig = liggghts_record(params, lig_dir)
    print("seed %d LIGGGHTS:  %s, %d deposited of %d fed, %d steps, wall %.1f s, cpu %.1f s, "
          "phi %s" % (params["seed"], lig["stop_reason"], lig["deposited"], lig["fed"],
                      lig["steps"], lig["wall_time_s"], lig["cpu_time_s"], lig["porosity"]),
          flush=True)
    if keep:
        dest = os.path.join(keep, "seed%d" % params["seed"])
        if os.path.exists(dest):
            shutil.rmtree(dest)
        shutil.copytree(lig_dir, dest)
    # resolved: deposit_record names its run from the lean and freeze switches
    yade_params = schema.resolve(dict(params, max_wall_time=max(60.0, yade_wall_factor
                                                                * lig["cpu_time_s"])))
    yade_work = os.path.join(work, "yade-seed%d" % params["seed"])
    os.makedirs(yade_work)
    yade = deposit_record(yade_params, yade_work)
    if yade["stop_reason"] != "rest":
        # the packing as it was at the stop (deposit_record's only run directory), so that a
        # reader can set it beside LIGGGHTS' at rest
        (run_name,) = os.listdir(yade_work)
        run_dir = os.path.join(yade_work, run_name)
        yade["at_stop_not_at_rest"] = add_statistics({}, run_dir)
    yade["steps_per_cpu_s"] = yade["steps"] / yade["cpu_time_s"]
    print("seed %d YADE lean: %s, %d deposited of %d fed, %d steps, wall %.1f s, cpu %.1f s, "
          "phi %s" % (params["seed"], yade["stop_reason"], yade["deposited"], yade["fed"],
                      yade["steps"], yade["wall_time_s"], yade["cpu_time_s"], yade["porosity"]),
          flush=True)
    both_rest = yade["stop_reason"] == "rest" and lig["stop_reason"] == "rest"
    return {"seed": params["seed"], "yade_lean": yade, "liggghts": lig,
            "yade_max_wall_time_s": yade_params["max_wall_time"], "both_at_rest": both_rest,
            # with YADE stopped at its limit and LIGGGHTS at rest this is an upper bound
            "cpu_liggghts_over_yade": lig["cpu_time_s"] / yade["cpu_time_s"],
            "cpu_per_deposited_liggghts_over_yade": (
                lig["cpu_s_per_deposited"] / yade["cpu_s_per_deposited"]
                if lig["cpu_s_per_deposited"] and yade["cpu_s_per_deposited"] else None),
            "steps_per_cpu_s_liggghts_over_yade": lig["steps_per_cpu_s"] / yade["steps_per_cpu_s"]}


def print_table(runs):
    print("\n| quantity | " + " | ".join("YADE lean s%d | LIGGGHTS s%d" % (r["seed"], r["seed"])
                                         for r in runs) + " |")
    print("|---|" + "---|---|" * len(runs))
    for key in ("stop_reason", "deposited", "fed", "steps", "sim_time_s", "wall_time_s",
                "cpu_time_s", "steps_per_cpu_s", "cpu_s_per_deposited") + STATISTICS:
        print("| %s | %s |" % (key, " | ".join("%s | %s" % (r["yade_lean"][key], r["liggghts"][key])
                                               for r in runs)))
    for r in runs:
        print("seed %d: CPU LIGGGHTS / YADE lean %.3g (per deposited %s), both at rest: %s"
              % (r["seed"], r["cpu_liggghts_over_yade"],
                 r["cpu_per_deposited_liggghts_over_yade"], r["both_at_rest"]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="20 particles, seed 1")
    parser.add_argument("--particles", type=int, default=None)
    parser.add_argument("--seeds", type=int, nargs="+", default=None)
    parser.add_argument("--stiffness-scale", type=float, default=1.0)
    parser.add_argument("--max-sim-time", type=float, default=0.1,
                        help="simulated-time limit of both runs, s")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a schema parameter over EQUAL_PHYSICS (repeatable)")
    parser.add_argument("--yade-wall-factor", type=float, default=4.0,
                        help="YADE's wall-time limit as a multiple of LIGGGHTS' CPU time")
    parser.add_argument("--keep", default=None, help="copy the LIGGGHTS run directories here")
    parser.add_argument("--out", default="docs/results/performance/liggghts.json")
    args = parser.parse_args()
    if shutil.which("liggghts") is None:
        raise SystemExit("liggghts is not installed (apt-get install -y liggghts)")
    n = args.particles or (20 if args.quick else 100)
    seeds = args.seeds or ([1] if args.quick else [1, 2])
    params = dict(EQUAL_PHYSICS, n_particles=n, vtk=False,
                  stiffness_scale=args.stiffness_scale, max_sim_time=args.max_sim_time)
    try:
        params.update(schema.parse_assignment(a) for a in args.set)
        derived(schema.resolve(dict(params, seed=seeds[0])))  # refuse before any run
    except schema.ParamError as exc:
        raise SystemExit("liggghts_compare.py: error: %s" % exc)
    runs = []
    with tempfile.TemporaryDirectory(prefix="liggghts-") as work:
        for seed in seeds:
            runs.append(compare_seed(dict(params, seed=seed), work, args.keep,
                                     args.yade_wall_factor))
    result = {"command": "python -m benchmarks.liggghts_compare --particles %d --seeds %s "
                         "--stiffness-scale %g --max-sim-time %g --yade-wall-factor %g%s"
                         % (n, " ".join(map(str, seeds)), args.stiffness_scale,
                            args.max_sim_time, args.yade_wall_factor,
                            "".join(" --set " + a for a in args.set)),
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": machine(), "params": params, "runs": runs}
    write_json_atomic(args.out, result)
    print_table(runs)
    print("written", args.out)


if __name__ == "__main__":
    main()
