"""Run one deposit: yade_scripts/deposit.py in a YADE subprocess, its files moved in atomically.

The project's Python and YADE's Python never import each other: this module passes the checked
parameters on YADE's command line and reads back the files the scene writes.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections import deque

from fouling import schema, stability
from fouling.errors import UserError
from fouling.jsonfile import write_json

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEPOSIT_SCRIPT = os.path.join(REPO, "yade_scripts", "deposit.py")
LOG_TAIL_LINES = 12
# Exit codes of deposit.py (see its docstring).
EXIT_BAD_INPUT, EXIT_INCOMPLETE, EXIT_UNSTABLE = 2, 3, 4


def check_out_dir(out_dir, force):
    """Refuse an existing, non-empty output directory unless ``force``."""
    if os.path.exists(out_dir):
        if not os.path.isdir(out_dir):
            raise UserError("output %s exists and is not a directory" % out_dir)
        if os.listdir(out_dir) and not force:
            raise UserError("output directory %s exists and is not empty (--force replaces it)"
                            % out_dir)


def yade_command(params, out_dir, threads):
    """The YADE command line running deposit.py on ``params`` (every value given explicitly)."""
    assignments = ["%s=%r" % (name, value) for name, value in params.items() if value is not None]
    return ["yade", "-n", "-j", str(threads), "-x", DEPOSIT_SCRIPT, "--out", out_dir] + assignments


def run_deposit(params, out_dir, threads=1, force=False, progress=None):
    """Run one deposit and return its scene.json as a dict.

    Parameters
    ----------
    params : dict
        Parameter values (checked and completed with ``fouling.schema.resolve``).
    out_dir : str
        Directory to create; on success it holds packing.csv, scene.json, deposit.vtk,
        target.vtk and yade.log. A run stopped as numerically unstable leaves scene.json
        (complete false, stop_reason "unstable", the offending particles under "unstable"),
        last_state.csv and yade.log there, and no packing.csv; other failures leave nothing.
    threads : int
        OpenMP threads of the YADE process (1 gives byte-reproducible packings).
    force : bool
        Replace an existing non-empty ``out_dir`` (only once the new run has written its own:
        a deposit, or the folder of a run stopped as unstable).
    progress : callable(str), optional
        Receives YADE's progress lines.

    Raises
    ------
    UserError
        exit_code 2 for bad input, 1 for a failed or unstable run, 3 for a run that stopped at a
        time or feed limit (its files are then written, scene.json saying complete=false).
    """
    params = schema.resolve(params)
    stability.check_stability(params)
    if not isinstance(threads, int) or threads < 1:
        raise UserError("--threads=%r: allowed an integer >= 1" % (threads,))
    out_dir = os.path.abspath(out_dir)
    check_out_dir(out_dir, force)
    if shutil.which("yade") is None:
        raise UserError("yade is not installed (./install.sh installs it)", exit_code=1)
    parent = os.path.dirname(out_dir)
    os.makedirs(parent, exist_ok=True)
    work = tempfile.mkdtemp(prefix=".deposit-", dir=parent)
    try:
        run_dir = os.path.join(work, "run")
        log_path = os.path.join(work, "yade.log")
        code, tail, cpu_s = _run_yade(yade_command(params, run_dir, threads), log_path,
                                      progress)
        # an unstable run's folder (scene.json, last_state.csv) is kept to show why
        if code not in (0, EXIT_INCOMPLETE, EXIT_UNSTABLE) or \
                not os.path.isfile(os.path.join(run_dir, "scene.json")):
            for line in tail:
                print("  yade| " + line, file=sys.stderr)
            reason = next((ln.split("error:", 1)[1].strip() for ln in reversed(tail)
                           if "error:" in ln), None)
            if code == EXIT_BAD_INPUT:
                raise UserError(reason or "deposit.py refused its parameters")
            if code == EXIT_UNSTABLE:
                raise UserError(reason or "the run became numerically unstable", exit_code=1)
            raise UserError("YADE failed (exit code %d)%s; the log's last lines are above"
                            % (code, ": " + reason if reason else ""), exit_code=1)
        shutil.move(log_path, os.path.join(run_dir, "yade.log"))
        _record_cpu(os.path.join(run_dir, "scene.json"), cpu_s)
        if os.path.exists(out_dir):
            shutil.rmtree(out_dir)
        os.replace(run_dir, out_dir)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    with open(os.path.join(out_dir, "scene.json")) as f:
        scene = json.load(f)
    if code == EXIT_UNSTABLE:
        raise UserError("numerically unstable: %s; the failed run's last state and offending "
                        "particles are in %s (not a deposit: no packing.csv)"
                        % (scene["unstable"]["message"], out_dir), exit_code=1)
    if code == EXIT_INCOMPLETE:
        counts = scene["counts"]
        raise UserError("stopped at %s with %d of %d particles deposited (%d fed); files in %s "
                        "are marked complete=false"
                        % (scene["stop_reason"], counts["deposited"], params["n_particles"],
                           counts["fed"], out_dir), exit_code=3)
    return scene


def _record_cpu(scene_path, cpu_s):
    """Add ``yade_cpu_s`` (the YADE process' user + system CPU time, s) to scene.json: the
    benchmarks' cost of a run, which other processes on a shared machine do not inflate as they
    do its wall time."""
    with open(scene_path) as f:
        scene = json.load(f)
    scene["yade_cpu_s"] = cpu_s
    write_json(scene_path, scene)


def _run_yade(command, log_path, progress):
    """Run YADE, writing its output to ``log_path`` and progress lines to ``progress``.

    Returns the exit code, the last lines of output and the process' CPU time (user + system,
    s; of this child alone, so runs in parallel threads are each timed right)."""
    tail = deque(maxlen=LOG_TAIL_LINES)
    env = dict(os.environ, OMP_NUM_THREADS=command[command.index("-j") + 1])
    with open(log_path, "w") as log:
        proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, text=True, env=env)
        try:
            for line in proc.stdout:
                log.write(line)
                log.flush()  # a long run's log can be followed while it runs
                line = line.rstrip("\n")
                if line.strip():
                    tail.append(line)
                if progress and line.startswith("[deposit]"):
                    progress(line)
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = code = os.waitstatus_to_exitcode(status)
        except BaseException:
            proc.kill()
            proc.wait()
            raise
    return code, list(tail), usage.ru_utime + usage.ru_stime
