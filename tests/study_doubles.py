"""Stand-ins for the YADE deposit and the analysis, for the study runner's tests.

They write the same files as the real functions (packing.csv, scene.json, analysis.json, a PNG)
with made-up numbers, in a few milliseconds, so the tests pin the runner's bookkeeping (resume,
atomicity, summary, backends), not the physics. Their behaviour is steered by the row's
parameters and by environment variables (inherited by pool and Dask worker processes):

- ``STUDY_TEST_LOG``: a file each simulate() call appends ``<STUDY_TEST_RUN> <description>
  <pid> <child pid>`` to (``-`` without a child), so a test counts executions and finds the
  processes a row ran in;
- ``STUDY_TEST_SLEEP``: seconds each simulate() runs a child process (``sleep``, a stand-in for
  the YADE process run_deposit starts), so a row is long enough to be stopped mid-run;
- ``STUDY_TEST_SLOW``: the same, for rows with friction == SLOW_FRICTION only;
- ``STUDY_TEST_GATE``: gated_simulate() waits until this file exists;
- friction == FAIL_FRICTION: the simulation fails (UserError, exit code 1, no deposit);
- friction == TIME_LIMIT_FRICTION: the simulation stops at a time limit (files written,
  UserError with exit code 3), as run_deposit does.
"""

import json
import os
import subprocess
import time

import numpy as np

from core.errors import UserError

FAIL_FRICTION = 1.5
TIME_LIMIT_FRICTION = 1.25
SLOW_FRICTION = 1.75


def _log_execution(run_dir, child=None):
    path = os.environ.get("STUDY_TEST_LOG")
    if path:
        with open(path, "a") as f:  # one short append per line: atomic under O_APPEND
            f.write("%s %s %d %s\n" % (os.environ.get("STUDY_TEST_RUN", "-"),
                                       os.path.basename(run_dir), os.getpid(),
                                       child.pid if child else "-"))


def simulate(params, run_dir, threads):
    """Write a small random packing and its scene.json into run_dir; return the scene dict."""
    slow = params["friction"] == SLOW_FRICTION
    seconds = float(os.environ.get("STUDY_TEST_SLOW" if slow else "STUDY_TEST_SLEEP", "0"))
    child = subprocess.Popen(["sleep", "%r" % seconds]) if seconds > 0 else None
    _log_execution(run_dir, child)
    if child is not None and child.wait() != 0:
        raise UserError("the stand-in YADE ended with code %d" % child.returncode, exit_code=1)
    return _fake_deposit(params, run_dir)


def gated_simulate(params, run_dir, threads):
    """As simulate (without a child), once the file named by STUDY_TEST_GATE exists."""
    _log_execution(run_dir)
    while not os.path.exists(os.environ["STUDY_TEST_GATE"]):
        time.sleep(0.01)
    return _fake_deposit(params, run_dir)


def _fake_deposit(params, run_dir):
    if params["friction"] == FAIL_FRICTION:
        with open(os.path.join(run_dir, "yade.log"), "w") as f:
            f.write("stand-in failure\n")
        raise UserError("YADE exited with code 1 (stand-in failure)", exit_code=1)
    rng = np.random.default_rng(params["seed"])
    n = 60
    r = rng.uniform(params["d_min"], params["d_max"], n) / 2
    xyz = rng.uniform(0, params["section_length"], (n, 3))
    data = np.column_stack([np.arange(n), xyz, r])
    np.savetxt(os.path.join(run_dir, "packing.csv"), data, delimiter=",", fmt="%.17g",
               header="id,x,y,z,r", comments="")
    stopped = params["friction"] == TIME_LIMIT_FRICTION
    scene = {"params": params, "counts": {"fed": n + 5, "deposited": n},
             "capture_efficiency": n / (n + 5.0), "stop_reason": "wall_time" if stopped else "rest",
             "complete": not stopped, "wall_time_s": 1.0, "sim_time_s": 1e-3, "seed": params["seed"]}
    with open(os.path.join(run_dir, "scene.json"), "w") as f:
        json.dump(scene, f)
    if stopped:
        raise UserError("stopped at max_wall_time before rest; files in %s are marked "
                        "complete=false" % run_dir, exit_code=3)
    return scene


def fake_fit(dimension, half_width):
    """A box-count fit dict as FractalFit.to_dict gives it, on counts of exact slope -D."""
    sizes = [2.0, 4.0, 8.0, 16.0, 32.0, 64.0]
    return {"dimension": dimension, "ci95": [dimension - half_width, dimension + half_width],
            "r2": 0.999, "sizes": sizes, "counts": [1e6 * s ** -dimension for s in sizes],
            "fit_range": [2.0, 32.0], "offset_sd": 0.01, "method": "stand-in"}


def analyze(run_dir):
    """Write analysis.json with porosity and dimensions made from the parameters, and a PNG."""
    with open(os.path.join(run_dir, "scene.json")) as f:
        params = json.load(f)["params"]
    noise = np.random.default_rng(params["seed"] + 1000).normal(0.0, 0.01, 3)
    porosity = 0.35 + 0.4 * params["restitution"] + 2e3 * params["d_min"] + noise[0]
    result = {"porosity": porosity,
              "fd_pore_contour": fake_fit(1.6 - 0.5 * porosity + noise[1], 0.02),
              "fd_surface_profile": fake_fit(1.1 + 0.4 * porosity + noise[2], 0.03),
              "fd_surface_profile_higuchi": {"dimension": 1.3, "ci95": [1.25, 1.35]},
              "specific_surface_per_m": 1e5, "mean_solid_chord_m": 3e-5,
              "mean_pore_chord_m": 2e-5, "contiguity": 0.2, "coordination_number": 4.0}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_title("stand-in section")
    fig.savefig(os.path.join(run_dir, "section.png"))
    plt.close(fig)
    with open(os.path.join(run_dir, "analysis.json"), "w") as f:
        json.dump(result, f)
    return result


def target_of(params):
    """scene.json's target for params, in the layout the deposit script uses."""
    x_range = [0.0, params["section_length"]]
    if params["scene"] == "plate":
        half = params["plate_width"] / 2
        return {"type": "plate", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
                "x_range": x_range, "y_range": [-half, half]}
    return {"type": "tube", "axis_point": [0.0, 0.0, 0.0], "axis_dir": [1.0, 0.0, 0.0],
            "radius": params["tube_diameter"] / 2, "x_range": x_range}


def ballistic_simulate(params, run_dir, threads):
    """A real (if physics-free) deposit: analysis.packing's ballistic deposit on the target."""
    from analysis.packing import ballistic_deposit, write_csv

    _log_execution(run_dir)
    target = target_of(params)
    packing = ballistic_deposit(params["n_particles"], (params["d_min"] / 2, params["d_max"] / 2),
                                target, seed=params["seed"])
    write_csv(os.path.join(run_dir, "packing.csv"), packing)
    scene = {"params": params, "target": target, "counts": {"deposited": len(packing)},
             "stop_reason": "rest", "complete": True, "seed": params["seed"]}
    with open(os.path.join(run_dir, "scene.json"), "w") as f:
        json.dump(scene, f)
    return scene
