"""Benchmark: time-to-deposit of the lean YADE scene against a straightforward LIGGGHTS 3.8 run.

The same tube scene and parameters (benchmarks/liggghts/deck.py writes the LIGGGHTS deck from
the schema), one after the other on one core: YADE's lean deposit of n particles, and LIGGGHTS
inserting n particles at the inlet plane far upstream and integrating every step until the
deposit is at rest (the same kinetic-energy rule). The table gives wall and CPU time, steps, and
CPU time per deposited particle of each, then the deposit statistics of both packings through
the same analysis (``analysis.analyze.analyze_run``; the LIGGGHTS dump becomes a packing.csv
with a scene.json naming the tube). Run:

    .venv/bin/python benchmarks/liggghts_compare.py [--quick] [--particles 100]
        [--stiffness-scale 0.01] [--out docs/performance/liggghts.json]
"""

import argparse
import datetime
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from deposit_levers import (STATISTICS, add_statistics, children_cpu_s,  # noqa: E402
                            deposit_record, machine, write_json_atomic)
from liggghts.deck import write_deck  # noqa: E402

from analysis.packing import read_liggghts_dump  # noqa: E402
from fouling.errors import UserError  # noqa: E402

STOP_LINE = re.compile(r"^STOP time (\S+) atoms (\d+) ke (\S+) bound (\S+)", re.M)
STEP_LINE = re.compile(r"^\s*(\d+)\s+\S+\s+\d+\s+\S+\s*$", re.M)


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


def liggghts_record(params, work_dir):
    """Write the deck, run LIGGGHTS in ``work_dir`` and analyse its packing; return a record."""
    derived = write_deck(work_dir, params)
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
    sim_time, ke, bound = float(stop[1]), float(stop[3]), float(stop[4])
    steps = max(int(m) for m in STEP_LINE.findall(text))
    target = {"type": "tube", "axis_point": [0.0, 0.0, 0.0], "axis_dir": [1.0, 0.0, 0.0],
              "radius": derived["tube_radius_m"], "x_range": [0.0, derived["section_length_m"]]}
    run_dir = os.path.join(work_dir, "packing")
    deposited = packing_run_dir(os.path.join(work_dir, "post", "deposit.dump"), target, run_dir)
    record = {"stop_reason": "rest" if ke <= bound else "sim_time_limit", "wall_time_s": wall,
              "cpu_time_s": cpu, "sim_time_s": sim_time, "steps": steps, "dt_s": derived["dt_s"],
              "fed": params["n_particles"], "deposited": deposited,
              "cpu_s_per_deposited": cpu / deposited if deposited else None,
              "wall_s_per_deposited": wall / deposited if deposited else None,
              "cohesion_energy_density_j_m3": derived["cohesion_energy_density_j_m3"]}
    return add_statistics(record, run_dir)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="20 particles")
    parser.add_argument("--particles", type=int, default=None)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--stiffness-scale", type=float, default=0.01)
    parser.add_argument("--max-sim-time", type=float, default=0.02,
                        help="simulated-time limit of both runs, s")
    parser.add_argument("--keep", default=None, help="copy the LIGGGHTS run directory here")
    parser.add_argument("--out", default="docs/performance/liggghts.json")
    args = parser.parse_args()
    if shutil.which("liggghts") is None:
        raise SystemExit("liggghts is not installed (apt-get install -y liggghts)")
    n = args.particles or (20 if args.quick else 100)
    params = {"scene": "tube", "n_particles": n, "seed": args.seed, "vtk": False,
              "stiffness_scale": args.stiffness_scale, "max_sim_time": args.max_sim_time}
    with tempfile.TemporaryDirectory(prefix="liggghts-") as work:
        yade = deposit_record(dict(params), work)
        print("YADE lean: %s, %d deposited of %d fed, %d steps, wall %.1f s, cpu %.1f s, phi %s"
              % (yade["stop_reason"], yade["deposited"], yade["fed"], yade["steps"],
                 yade["wall_time_s"], yade["cpu_time_s"], yade["porosity"]), flush=True)
        lig_dir = os.path.join(work, "liggghts")
        lig = liggghts_record(params, lig_dir)
        print("LIGGGHTS:  %s, %d deposited of %d fed, %d steps, wall %.1f s, cpu %.1f s, phi %s"
              % (lig["stop_reason"], lig["deposited"], lig["fed"], lig["steps"],
                 lig["wall_time_s"], lig["cpu_time_s"], lig["porosity"]), flush=True)
        if args.keep:
            if os.path.exists(args.keep):
                shutil.rmtree(args.keep)
            shutil.copytree(lig_dir, args.keep)
    ratio = (lig["cpu_s_per_deposited"] / yade["cpu_s_per_deposited"]
             if lig["cpu_s_per_deposited"] and yade["cpu_s_per_deposited"] else None)
    result = {"command": "benchmarks/liggghts_compare.py --particles %d --seed %d "
                         "--stiffness-scale %g" % (n, args.seed, args.stiffness_scale),
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": machine(), "params": params, "yade_lean": yade, "liggghts": lig,
              "cpu_per_deposited_liggghts_over_yade": ratio}
    write_json_atomic(args.out, result)
    print("\n| quantity | YADE lean | LIGGGHTS straightforward |")
    print("|---|---|---|")
    for key in ("stop_reason", "deposited", "fed", "steps", "sim_time_s", "wall_time_s",
                "cpu_time_s", "cpu_s_per_deposited") + STATISTICS:
        print("| %s | %s | %s |" % (key, yade[key], lig[key]))
    print("CPU per deposited particle, LIGGGHTS / YADE lean: %s" % ratio)
    print("written", args.out)


if __name__ == "__main__":
    main()
