"""Benchmark: where one deposit's CPU goes, YADE's engines against deposit.py's Python work.

Runs yade_scripts/deposit.py's ``Deposit`` in one YADE process for a wall-time limit, with YADE's
own engine timers (``O.timingEnabled``) and Python's cProfile on together, and writes a JSON of
the process' CPU time, the engines' time, and the Python functions that took the most time
of their own (cProfile's tottime; a Boost.Python call such as ``O.step`` is not profiled, so
YADE's steps show up in the tottime of ``physics.run_check``, which calls them).

    .venv/bin/python -m benchmarks.deposit_profile --set scene=plate --set n_particles=100 \\
        --max-wall 150 --out docs/results/performance/profile-plate-100.json

``--repo DIR`` profiles another checkout's deposit.py (its yade_scripts/, core/ and fouling/)
with the same parameters, for side-by-side runs; ``--keep DIR`` leaves the script YADE ran and
its raw record there. YADE's engine timers and cProfile both measure
wall-clock time: on a shared machine a process that waits for a core is charged for the wait,
so the split is clean only on an otherwise idle core; the robust figure is the steps per CPU
second of the process (``steps_per_cpu_s``). The profiler slows the Python part a little
(cProfile's hooks).

The record also counts the contacts the engines stepped: after each check (``physics.run_check``)
its steps times the real contacts (and all interactions, real or only bounding boxes touching)
then, summed (``contact_steps``, ``interaction_steps``), and over the steps (``mean_contacts``).
The engines' cost grows with them, so two scenes' contact-steps bound the ratio of their engine
times: a scene that steps its pile longer pays for it whatever its Python does. And it splits
the steps three ways (``phase_steps``): before ``n_particles`` were first present, from then
until the last particle was fed (the feed waits while the deposit holds n_particles, for
particles that will leave or come to rest), and after it (settling).
"""

import argparse
import datetime
import json
import os
import sys

from benchmarks.deposit_levers import machine, run_yade_json, work_directory, write_json_atomic
from core import schema
from core.paths import REPO

TOP_FUNCTIONS = 15

SCRIPT = r"""
import cProfile, json, pstats, sys, time
sys.path[:0] = [%(scripts)r, %(repo)r]
from yade import O, timing
import deposit, physics
from core import schema
params = schema.resolve(json.loads(%(params)r))
# the engines' work grows with the contacts they step: each check's steps times the
# interactions (all, and real contacts) at its end
steps_times = {"interactions": 0, "contacts": 0}
checks = []  # per check: (steps, n_particles present when it began, particles fed by then)
run_check = physics.run_check
def counted_check(p, steps, fresh_ids=()):
    checks.append((steps, len(d.grains.ids) >= p["n_particles"], d.counts["fed"]))
    run_check(p, steps, fresh_ids)
    steps_times["interactions"] += steps * len(O.interactions)
    steps_times["contacts"] += steps * O.interactions.countReal()
physics.run_check = counted_check
d = deposit.Deposit(params)
O.timingEnabled = True
profile = cProfile.Profile()
cpu0 = time.process_time()
profile.enable()
stop, wall, stats = d.run()
profile.disable()
cpu = time.process_time() - cpu0
engines = {type(e).__name__: e.execTime * 1e-9 for e in O.engines}  # ns of wall clock
# the steps before the deposit first held n_particles, from then until the last particle fed,
# and after it (settling)
full = next((k for k, c in enumerate(checks) if c[1]), len(checks))
last_fed = max((k for k in range(1, len(checks)) if checks[k][2] > checks[k - 1][2]), default=0)
last_fed = max(last_fed, full)
phase_steps = {"filling": sum(c[0] for c in checks[:full]),
               "full_until_last_fed": sum(c[0] for c in checks[full:last_fed]),
               "after_last_fed": sum(c[0] for c in checks[last_fed:])}
rows = sorted(pstats.Stats(profile).stats.items(), key=lambda kv: -kv[1][2])
functions = [{"function": "%%s:%%d(%%s)" %% (k[0].split("/")[-1], k[1], k[2]), "calls": v[1],
              "tottime_s": v[2], "cumtime_s": v[3]} for k, v in rows[:%(top)d]]
json.dump({"stop_reason": stop, "steps": O.iter, "sim_time_s": O.time, "cpu_s": cpu,
           "particles": len(d.grains.ids), "interactions": len(O.interactions),
           "final_contacts": O.interactions.countReal(), "phase_steps": phase_steps,
           "interaction_steps": steps_times["interactions"],
           "contact_steps": steps_times["contacts"],
           "engines_s": engines, "functions": functions}, open(sys.argv[1], "w"), indent=1)
"""


def profile(params, repo, work):
    """Run the profiled deposit; return its record (see SCRIPT)."""
    # not profile.py: the script's folder comes first on sys.path, and cProfile imports profile
    return run_yade_json(SCRIPT % {"scripts": os.path.join(repo, "yade_scripts"), "repo": repo,
                                   "params": json.dumps(params), "top": TOP_FUNCTIONS},
                         work, "profiled", "deposit_profile.py")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a schema parameter (repeatable); vtk is off")
    parser.add_argument("--max-wall", type=float, default=60.0,
                        help="wall-time limit of the run, s (schema max_wall_time)")
    parser.add_argument("--repo", default=REPO,
                        help="checkout whose deposit.py is profiled (default this one)")
    parser.add_argument("--keep", metavar="DIR",
                        help="keep the run's files in DIR (default: a temporary directory)")
    parser.add_argument("--out", required=True, help="JSON result")
    args = parser.parse_args()
    try:
        params = dict(schema.parse_assignment(text) for text in args.set)
        params.update(vtk=False, max_wall_time=args.max_wall)
        params = schema.resolve(params)
    except schema.ParamError as exc:
        raise SystemExit("deposit_profile.py: error: %s" % exc)
    with work_directory(args.keep, "profile-") as work:
        record = profile(params, os.path.abspath(args.repo), work)
    engines = sum(record["engines_s"].values())
    result = {"command": " ".join(["python -m benchmarks.deposit_profile"] + sys.argv[1:]),
              "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
              "machine": machine(), "params": params, "engines_share": engines / record["cpu_s"],
              "steps_per_cpu_s": record["steps"] / record["cpu_s"],
              "mean_contacts": record["contact_steps"] / max(record["steps"], 1),
              "mean_interactions": record["interaction_steps"] / max(record["steps"], 1),
              **record}
    write_json_atomic(args.out, result)
    print("%s: %d steps, %d particles, %.1f s CPU (%.3g steps per CPU s); YADE's engines "
          "%.1f s of wall-clock time (%.0f %% of the CPU time, %.1f us per step)"
          % (record["stop_reason"], record["steps"], record["particles"], record["cpu_s"],
             result["steps_per_cpu_s"], engines, 100 * result["engines_share"],
             1e6 * engines / max(record["steps"], 1)))
    print("contacts stepped: %.4g contact-steps, %.0f real contacts (%.0f interactions) per step "
          "on average; %d real contacts at the end"
          % (record["contact_steps"], result["mean_contacts"], result["mean_interactions"],
             record["final_contacts"]))
    phases = record["phase_steps"]
    print("steps until n_particles were first present %d, from then until the last particle fed "
          "%d, after it %d" % (phases["filling"], phases["full_until_last_fed"],
                               phases["after_last_fed"]))
    for name, seconds in record["engines_s"].items():
        print("  engine %-24s %7.2f s" % (name, seconds))
    print("| function | calls | own s | with callees s |\n|---|---|---|---|")
    for row in record["functions"]:
        print("| %s | %d | %.2f | %.2f |" % (row["function"], row["calls"], row["tottime_s"],
                                             row["cumtime_s"]))
    print("written", args.out)


if __name__ == "__main__":
    main()
