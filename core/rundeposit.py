"""Run one deposit: yade_scripts/deposit.py in a YADE subprocess, its files moved in atomically.

The project's Python and YADE's Python never import each other: this module passes the checked
parameters on YADE's command line and reads back the files the scene writes.
"""

import json
import os
import pwd
import shutil
import subprocess
import sys
import tempfile
from collections import deque

from core import schema, stability, yadelaunch
from core.deposit_files import DEPOSIT_FILES
from core.errors import UserError
from core.jsonfile import write_json
from core.paths import REPO

DEPOSIT_SCRIPT = os.path.join(REPO, "yade_scripts", "deposit.py")
LOG_TAIL_LINES = 12
# Exit codes of deposit.py (see its docstring).
EXIT_BAD_INPUT, EXIT_INCOMPLETE, EXIT_UNSTABLE = 2, 3, 4


FORCE_SCOPE = ("--force replaces only a deposit folder this project wrote: a deposit's "
               "scene.json beside its packing, VTK, log and analysis files")


def check_out_dir(out_dir, force):
    """Refuse an output directory that a run may not create or replace.

    Parameters
    ----------
    out_dir : str
        The directory as the user gave it (messages name it so).
    force : bool
        Allow replacing a non-empty directory, if it is a deposit folder this project wrote
        (``deposit_folder_fault``) and not the working directory, a parent of it or the home
        directory.

    Raises
    ------
    UserError
        One line naming ``out_dir`` and what is allowed.
    """
    if not out_dir:
        raise UserError('--out "": give a directory to create')
    path = os.path.abspath(out_dir)  # what run_deposit replaces ("link/" is the link itself)
    if not os.path.lexists(path):
        return
    if os.path.islink(path) or not os.path.isdir(path):
        raise UserError("output %s exists and is not a directory (a symbolic link is not "
                        "followed)" % out_dir)
    what = _protected_dirs().get(os.path.realpath(path))
    if what:
        raise UserError("output directory %s is %s, which no run replaces (%s)"
                        % (out_dir, what, FORCE_SCOPE))
    if not os.listdir(path):
        return
    if not force:
        raise UserError("output directory %s exists and is not empty (--force replaces it if "
                        "it is a deposit folder this project wrote)" % out_dir)
    fault = deposit_folder_fault(path)
    if fault:
        raise UserError("output directory %s is not a deposit folder (%s): %s"
                        % (out_dir, fault, FORCE_SCOPE))


def _protected_dirs():
    """Real paths no run replaces, each with what it is: the home directory (of $HOME and of
    the user database, so an unset HOME does not open it), the working directory and each of
    its parents."""
    homes = [os.environ.get("HOME")]
    try:
        homes.append(pwd.getpwuid(os.getuid()).pw_dir)
    except KeyError:  # a uid without an entry (some containers)
        pass
    dirs = {os.path.realpath(h): "the home directory" for h in homes if h}
    here = os.path.realpath(os.getcwd())
    dirs[here] = "the working directory"
    while os.path.dirname(here) != here:
        here = os.path.dirname(here)
        dirs.setdefault(here, "a parent of the working directory")
    return dirs


def deposit_folder_fault(path):
    """Why ``path`` is not a deposit folder this project wrote, or None if it is one.

    A deposit folder holds a scene.json that is a JSON object written by a deposit: a finished
    or stopped run's (keys "params" and "yade_version") or a failed run's ("complete": false,
    "stop_reason": "unstable", the key "unstable", and no packing.csv); and nothing but
    core.deposit_files.DEPOSIT_FILES, as plain files.

    Returns
    -------
    str or None
        A few words naming the first thing that is not a deposit's.
    """
    allowed = set(DEPOSIT_FILES)
    with os.scandir(path) as entries:
        for entry in sorted(entries, key=lambda e: e.name):
            if entry.name not in allowed:
                return "it holds %s" % entry.name
            if entry.is_dir(follow_symlinks=False):
                return "its %s is a directory" % entry.name
    try:
        with open(os.path.join(path, "scene.json")) as f:
            scene = json.load(f)
    except FileNotFoundError:
        return "it has no scene.json"
    except (OSError, ValueError):
        return "its scene.json is not JSON"
    if not isinstance(scene, dict):
        return "its scene.json is not a JSON object"
    finished = isinstance(scene.get("params"), dict) and "yade_version" in scene
    failed = (scene.get("complete") is False and scene.get("stop_reason") == "unstable"
              and "unstable" in scene
              and not os.path.lexists(os.path.join(path, "packing.csv")))
    return None if finished or failed else "its scene.json is not a deposit's"


def yade_command(params, out_dir, threads):
    """The command line and environment (``core.yadelaunch.command``) running deposit.py on
    ``params`` (every value given explicitly) in YADE's Python, with no server listening."""
    assignments = ["%s=%r" % (name, value) for name, value in params.items() if value is not None]
    return yadelaunch.command(DEPOSIT_SCRIPT, ["--out", out_dir] + assignments, threads)


def run_deposit(params, out_dir, threads=1, force=False, progress=None, record=None):
    """Run one deposit and return its scene.json as a dict.

    Parameters
    ----------
    params : dict
        Parameter values (checked and completed with ``core.schema.resolve``).
    out_dir : str
        Directory to create; on success it holds packing.csv, scene.json, deposit.vtk,
        target.vtk and yade.log. A run stopped as numerically unstable leaves scene.json
        (complete false, stop_reason "unstable", the offending particles under "unstable"),
        last_state.csv and yade.log there, and no packing.csv; other failures leave nothing.
    threads : int
        OpenMP threads of the YADE process (1 gives byte-reproducible packings).
    force : bool
        Replace an existing non-empty ``out_dir`` that is a deposit folder this project wrote
        (check_out_dir; refused before YADE starts, replaced once the new run has written its
        own: a deposit, or the folder of a run stopped as unstable).
    progress : callable(str), optional
        Receives YADE's progress lines.
    record : dict, optional
        Entries added to scene.json besides the scene's own, e.g. ``params_file``: where the
        values came from.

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
    shown = out_dir  # messages name the directory as the caller gave it, not its temporary
    check_out_dir(shown, force)
    out_dir = os.path.abspath(out_dir)
    if shutil.which("yade") is None:
        raise UserError(yadelaunch.MISSING, exit_code=1)
    parent = os.path.dirname(out_dir)
    try:
        os.makedirs(parent, exist_ok=True)
        work = tempfile.mkdtemp(prefix=".deposit-", dir=parent)
    except OSError as exc:
        raise UserError("cannot create output directory %s: %s" % (shown, exc.strerror))
    try:
        run_dir = os.path.join(work, "run")
        log_path = os.path.join(work, "yade.log")
        code, tail, cpu_s = _run_yade(
            yade_command(params, run_dir, threads), log_path,
            progress and (lambda line: progress(line.replace(run_dir, shown))))
        # an unstable run's folder (scene.json, last_state.csv) is kept to show why
        if code not in (0, EXIT_INCOMPLETE, EXIT_UNSTABLE) or \
                not os.path.isfile(os.path.join(run_dir, "scene.json")):
            for line in tail:
                print("  yade| " + line.replace(run_dir, shown), file=sys.stderr)
            reason = next((ln.split("error:", 1)[1].strip() for ln in reversed(tail)
                           if "error:" in ln), None)
            if code == EXIT_BAD_INPUT:
                raise UserError(reason or "deposit.py refused its parameters")
            if code == EXIT_UNSTABLE:
                raise UserError(reason or "the run became numerically unstable", exit_code=1)
            raise UserError("YADE failed (exit code %d)%s; the log's last lines are above"
                            % (code, ": " + reason if reason else ""), exit_code=1)
        shutil.move(log_path, os.path.join(run_dir, "yade.log"))
        _add_to_scene(os.path.join(run_dir, "scene.json"), dict(record or {}, yade_cpu_s=cpu_s))
        _move_into_place(run_dir, out_dir, shown, force)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    with open(os.path.join(out_dir, "scene.json")) as f:
        scene = json.load(f)
    if code == EXIT_UNSTABLE:
        raise UserError("numerically unstable: %s; the failed run's last state and offending "
                        "particles are in %s (not a deposit: no packing.csv)"
                        % (scene["unstable"]["message"], shown), exit_code=1)
    if code == EXIT_INCOMPLETE:
        counts = scene["counts"]
        raise UserError("stopped at %s with %d of %d particles deposited (%d fed); files in %s "
                        "are marked complete=false"
                        % (scene["stop_reason"], counts["deposited"], params["n_particles"],
                           counts["fed"], shown), exit_code=3)
    return scene


def _move_into_place(run_dir, out_dir, shown, force):
    """Rename the run's folder to ``out_dir``, replacing only what check_out_dir allows there
    now: it is checked again, since the folder may have changed while the run took its time."""
    check_out_dir(shown, force)
    try:
        if os.path.exists(out_dir):
            shutil.rmtree(out_dir)
        os.replace(run_dir, out_dir)
    except OSError as exc:
        raise UserError("cannot write output directory %s: %s" % (shown, exc.strerror),
                        exit_code=1)


def _add_to_scene(scene_path, entries):
    """Add ``entries`` to scene.json: what the YADE side does not know, as ``yade_cpu_s`` (the
    YADE process' user + system CPU time, s: the benchmarks' cost of a run, which other
    processes on a shared machine do not inflate as they do its wall time)."""
    with open(scene_path) as f:
        scene = json.load(f)
    scene.update(entries)
    write_json(scene_path, scene)


def _run_yade(command, log_path, progress):
    """Run YADE's ``command`` (argv, env), writing its output to ``log_path`` and progress lines
    to ``progress``.

    Returns the exit code, the last lines of output and the process' CPU time (user + system,
    s; of this child alone, so runs in parallel threads are each timed right)."""
    tail = deque(maxlen=LOG_TAIL_LINES)
    argv, env = command
    with open(log_path, "w") as log:
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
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
