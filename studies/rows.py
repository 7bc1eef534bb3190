"""One row of a study: the study directory's layout, its locks, and running a row in a worker.

A study directory ``DIR`` holds::

    DIR/rows/<description>/   one finished row: packing.csv, scene.json, VTK, yade.log,
                              analysis.json, the analysis figures, row.json
    DIR/failed/<description>/ the last failed attempt at a row (its log and status.json)
    DIR/.staging/             rows in progress, each in a folder its run owns by a lock
                              (RowStaging); a row directory appears in rows/ only by one
                              rename of a complete one
    DIR/summary.csv, DIR/report.html, DIR/figures/*.png

A row is finished exactly when ``DIR/rows/<description>/analysis.json`` (with row.json) exists,
so a study stopped at any moment (even by SIGKILL) and started again reruns only the rows that
had not finished.
"""

import fcntl
import json
import os
import re
import resource
import secrets
import shutil
import socket
import time
import traceback
from dataclasses import dataclass

from core.errors import UserError
from core.jsonfile import write_text
from core.rundeposit import run_deposit

STATUS_OK = "ok"
STATUS_INCOMPLETE = "incomplete"   # the run stopped at a time or feed limit: analysed, not at rest
STATUS_FAILED = "failed"           # the simulation failed: no deposit
STATUS_ANALYSIS_FAILED = "analysis_failed"


# --- the study directory -------------------------------------------------------------------

def rows_dir(out_dir):
    return os.path.join(out_dir, "rows")


def failed_dir(out_dir):
    return os.path.join(out_dir, "failed")


def staging_dir(out_dir):
    return os.path.join(out_dir, ".staging")


def is_finished(out_dir, description):
    """True when the row's analysis.json (and row.json) exist: the row's results are complete.

    Both are in the staging folder before the one rename that makes ``rows/<description>``.
    """
    folder = os.path.join(rows_dir(out_dir), description)
    return all(os.path.isfile(os.path.join(folder, name))
               for name in ("analysis.json", "row.json"))


def read_json(path):
    with open(path) as f:
        return json.load(f)


def _same_params(stored, params):
    """The first parameter whose stored value differs from ``params`` (None if all agree)."""
    for name, value in params.items():
        if stored.get(name) != value:
            return name
    return None


def check_resumable(out_dir, rows):
    """Refuse to resume when a finished row was run with other parameters than the table's.

    Raises
    ------
    UserError
        Naming the row, the parameter, both values, and what to do.
    """
    for row in rows:
        path = os.path.join(rows_dir(out_dir), row.description, "row.json")
        if not is_finished(out_dir, row.description):
            continue
        stored = read_json(path).get("params", {})
        name = _same_params(stored, row.params)
        if name is not None:
            raise UserError("%s was run with %s=%r but the table now says %r: remove that folder "
                            "to rerun the row, or use another --out"
                            % (os.path.join(rows_dir(out_dir), row.description), name,
                               stored.get(name), row.params[name]))


# Descriptors of the locks this process holds (the study's, a row's staging): a forked child
# closes its copies, so a lock lives exactly as long as the process that took it.
_HELD_LOCKS = set()


def _close_inherited_locks():
    for fd in _HELD_LOCKS:
        os.close(fd)
    _HELD_LOCKS.clear()


os.register_at_fork(after_in_child=_close_inherited_locks)


def _take_lock(path, flags=0, block=False):
    """Open ``path`` and ``flock`` it exclusively; the descriptor, or None if it is held.

    The kernel drops an flock when the last descriptor of it closes, so when its holder dies,
    however it dies. ``flags`` are added to ``os.open``'s (O_CREAT, O_EXCL); without O_CREAT a
    missing file raises FileNotFoundError. The file is opened for writing: NFS emulates flock
    by a write lock.
    """
    fd = os.open(path, os.O_RDWR | flags, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if block else fcntl.LOCK_NB))
    except BlockingIOError:
        os.close(fd)
        return None
    _HELD_LOCKS.add(fd)
    return fd


def _release_lock(fd):
    _HELD_LOCKS.discard(fd)
    os.close(fd)


def _is_at(fd, path):
    """True when ``path`` still names the file open as ``fd`` (not unlinked or replaced)."""
    try:
        here, there = os.stat(path), os.fstat(fd)
    except FileNotFoundError:
        return False
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


class StudyLock:
    """An exclusive lock on a study directory, so two studies never write one row twice.

    The lock is an ``flock`` on ``DIR/.lock`` held by the study process alone (its workers
    close their copies): the kernel releases it when the study dies, however it dies, so a
    killed study never leaves a stale lock.
    """

    def __init__(self, out_dir):
        self.path = os.path.join(out_dir, ".lock")
        self.fd = None

    def __enter__(self):
        self.fd = _take_lock(self.path, os.O_CREAT)
        if self.fd is None:
            raise UserError("another study is running in %s (it holds %s); wait for it or use "
                            "another --out" % (os.path.dirname(self.path), self.path))
        return self

    def __exit__(self, *exc):
        _release_lock(self.fd)


class RowStaging:
    """The folder one run of a row is built in, owned by that run for as long as it lives.

    ``DIR/.staging/<description>.<pid>-<hex>/`` is created only after its run holds the lock
    ``DIR/.staging/<description>.<pid>-<hex>.lock``, and the lock file is removed only after the
    folder is gone. So a folder whose lock is free, or which has no lock file, belongs to a run
    that is dead (discard_dead_staging removes it), and one whose lock is held belongs to a run
    still writing it, on this host or on any worker sharing the folder.

    Attributes
    ----------
    folder : str
        The owned folder; the YADE run's own scratch folder is made inside it.
    run_dir : str
        ``folder/<description>``: the row's files, renamed into ``rows/`` or ``failed/``.
    """

    def __init__(self, out_dir, description):
        while True:  # a name whose lock a cleaner took first is given up for a new one
            name = "%s.%d-%s" % (description, os.getpid(), secrets.token_hex(4))
            self.lock = os.path.join(staging_dir(out_dir), name + ".lock")
            self.fd = _take_lock(self.lock, os.O_CREAT | os.O_EXCL)
            if self.fd is not None and _is_at(self.fd, self.lock):
                break
            if self.fd is not None:
                _release_lock(self.fd)
        self.folder = os.path.join(staging_dir(out_dir), name)
        self.run_dir = os.path.join(self.folder, description)
        os.makedirs(self.run_dir)

    def close(self):
        """Remove what is left of the folder, then the lock file, then release the lock."""
        shutil.rmtree(self.folder, ignore_errors=True)
        os.unlink(self.lock)
        _release_lock(self.fd)


def discard_dead_staging(out_dir):
    """Remove from DIR/.staging what dead runs left; keep every folder a live run owns.

    Call it holding the StudyLock (one cleaner at a time). See RowStaging for the protocol.
    """
    base = staging_dir(out_dir)
    for entry in os.listdir(base) if os.path.isdir(base) else ():
        path = os.path.join(base, entry)
        if entry.endswith(".lock"):
            try:
                fd = _take_lock(path)
            except FileNotFoundError:  # its run finished meanwhile
                continue
            if fd is None:  # held: a live run
                continue
            try:
                if _is_at(fd, path):  # not removed by its run since it was listed
                    _remove(path[:-len(".lock")])
                    os.unlink(path)
            finally:
                _release_lock(fd)
        elif not os.path.exists(path + ".lock"):  # a run makes its lock before its folder
            _remove(path)


def _remove(path):
    """Remove a file or a folder tree; nothing if it is gone already."""
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)
    else:
        try:
            os.unlink(path)
        except FileNotFoundError:
            pass


def wait_for_other_runs(out_dir, description):
    """Block until no other run of the row lives (e.g. one a stopped study left on a worker)."""
    pattern = re.compile(re.escape(description) + r"\.\d+-[0-9a-f]{8}\.lock\Z")
    base = staging_dir(out_dir)
    for entry in os.listdir(base):
        if pattern.match(entry):
            try:
                fd = _take_lock(os.path.join(base, entry), block=True)
            except FileNotFoundError:  # finished meanwhile
                continue
            _release_lock(fd)


# --- one row, in a worker ------------------------------------------------------------------

def simulate_deposit(params, run_dir, threads):
    """Run the YADE deposit of ``params`` into ``run_dir`` (core.rundeposit.run_deposit)."""
    return run_deposit(params, run_dir, threads=threads)


def analyze_deposit(run_dir):
    """Analyse the deposit in ``run_dir``; writes analysis.json and figures there."""
    # imported here, not for a circle: the analysis loads OpenCV, scipy and matplotlib (3 s),
    # which a study with its own analyze and a resumed study with every row finished never need
    from analysis.analyze import analyze_run
    return analyze_run(run_dir)


@dataclass(frozen=True)
class RowTask:
    """What a worker needs to run one row (picklable: plain data and module-level functions).

    ``simulate(params, run_dir, threads)`` writes the deposit into run_dir and returns its
    scene dict, raising UserError (exit_code 3: stopped at a time or feed limit, files written);
    ``analyze(run_dir)`` writes run_dir/analysis.json and returns its dict.
    """

    out_dir: str
    description: str
    line: int
    params: dict
    threads: int
    simulate: object = simulate_deposit
    analyze: object = analyze_deposit


def _one_line(exc):
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _publish(run_dir, final):
    """Move a complete row folder to ``final``; False if another run got there first.

    ``os.rename`` of a directory is atomic, so a row appears complete or not at all. A folder
    already at ``final`` without analysis.json is stale (e.g. emptied by hand) and replaced.
    """
    try:
        if is_finished(os.path.dirname(os.path.dirname(final)), os.path.basename(final)):
            raise FileExistsError(final)
        shutil.rmtree(final, ignore_errors=True)
        os.rename(run_dir, final)
    except OSError:  # finished by another run (one a stopped study left on a Dask worker)
        return False
    return True


def _relocate_analysis(staging, final):
    """Point analysis.json's ``run_dir`` (the folder it analysed) at the row's final folder."""
    path = os.path.join(staging, "analysis.json")
    if not os.path.isfile(path):
        return
    analysis = read_json(path)
    if analysis.get("run_dir") == os.path.abspath(staging):
        analysis["run_dir"] = os.path.abspath(final)
        write_text(path, json.dumps(analysis, indent=1, allow_nan=False) + "\n")


def _cpu_seconds():
    """CPU time (user + system, s) of this process and its finished children (the YADE runs).

    Unlike wall time it does not grow when other work shares the cores, so it is the cost of a
    row that can be compared between machines and runs.
    """
    own, children = (resource.getrusage(w) for w in (resource.RUSAGE_SELF,
                                                      resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


RESULT_KEYS = ("description", "status", "message", "run_time_s", "cpu_time_s", "host")


def execute_row(task):
    """Run one row end to end: simulate, analyse, publish. Never raises for a row's failure.

    A run of the same row that is still alive (a stopped study's, left on a Dask worker) is
    waited for, and its result taken instead of computing the row again.

    Returns
    -------
    dict
        ``description``, ``status`` (ok | incomplete | failed | analysis_failed), ``message``,
        ``run_time_s`` (simulation and analysis, wall clock), ``cpu_time_s`` and ``host``
        (host:pid of the process that ran the row).
    """
    wait_for_other_runs(task.out_dir, task.description)
    if is_finished(task.out_dir, task.description):
        record = read_json(os.path.join(rows_dir(task.out_dir), task.description, "row.json"))
        return {k: record[k] for k in RESULT_KEYS}
    staging = RowStaging(task.out_dir, task.description)
    try:
        record = _run_row(task, staging.run_dir)
    finally:
        staging.close()
    return {k: record[k] for k in RESULT_KEYS}


def _run_row(task, run_dir):
    """Simulate and analyse the row in ``run_dir``, then move it to rows/ or failed/."""
    start, cpu_start = time.monotonic(), _cpu_seconds()
    record = {"description": task.description, "line": task.line, "params": task.params,
              "threads": task.threads, "status": STATUS_OK, "message": "",
              "host": "%s:%d" % (socket.gethostname(), os.getpid())}
    try:
        try:
            task.simulate(task.params, run_dir, task.threads)
        except UserError as exc:
            if getattr(exc, "exit_code", None) != 3:
                raise
            record.update(status=STATUS_INCOMPLETE, message=_one_line(exc))
        try:
            task.analyze(run_dir)
        except Exception as exc:  # noqa: BLE001 - a row's failure is recorded, the study goes on
            before = record["message"] + "; " if record["message"] else ""
            record.update(status=STATUS_ANALYSIS_FAILED,
                          message=before + "analysis: " + _one_line(exc))
    except Exception as exc:  # noqa: BLE001 - idem: YADE failures and internal errors alike
        record.update(status=STATUS_FAILED, message=_one_line(exc))
        if not isinstance(exc, (UserError, ValueError)):
            record["traceback"] = traceback.format_exc()
    record["run_time_s"] = time.monotonic() - start
    record["cpu_time_s"] = _cpu_seconds() - cpu_start
    finished = record["status"] in (STATUS_OK, STATUS_INCOMPLETE)
    final = os.path.join(rows_dir(task.out_dir) if finished else failed_dir(task.out_dir),
                         task.description)
    record["message"] = record["message"].replace(run_dir, final)  # where the files will be
    _relocate_analysis(run_dir, final)
    name = "row.json" if finished else "status.json"
    write_text(os.path.join(run_dir, name), json.dumps(record, indent=1, sort_keys=True))
    if finished:
        if _publish(run_dir, final):
            shutil.rmtree(os.path.join(failed_dir(task.out_dir), task.description),
                          ignore_errors=True)
    else:
        shutil.rmtree(final, ignore_errors=True)
        os.rename(run_dir, final)
    return record


def format_duration(seconds):
    """``h:mm:ss`` of a duration in seconds."""
    seconds = int(round(seconds))
    return "%d:%02d:%02d" % (seconds // 3600, seconds % 3600 // 60, seconds % 60)



def _metric(analysis, key):
    value = analysis.get(key)
    return value.get("dimension") if isinstance(value, dict) else value


def row_record(out_dir, row):
    """The summary record of one row: status, results, run time and every parameter.

    Rows never attempted get status ``not_run``; a failed row's record carries its message.
    """
    record = {"description": row.description, "line": row.line, "status": "not_run",
              "message": ""}
    base = os.path.join(rows_dir(out_dir), row.description)
    if is_finished(out_dir, row.description):
        info = read_json(os.path.join(base, "row.json"))
        analysis = read_json(os.path.join(base, "analysis.json"))
        scene_path = os.path.join(base, "scene.json")
        scene = read_json(scene_path) if os.path.isfile(scene_path) else {}
        record.update(status=info["status"], message=info.get("message", ""),
                      run_time_s=info.get("run_time_s"), cpu_time_s=info.get("cpu_time_s"),
                      run_dir=base)
        for key in SUMMARY_FITS:
            fit = analysis.get(key)
            record[key] = _metric(analysis, key)
            ci = fit.get("ci95") if isinstance(fit, dict) else None
            record[key + "_ci95_lo"], record[key + "_ci95_hi"] = ci if ci else (None, None)
            # why there is no dimension (e.g. too short a profile), as the analysis says it
            record[key + "_note"] = fit.get("note") if isinstance(fit, dict) else None
        for key in SUMMARY_VALUES:
            record[key] = _metric(analysis, key)
        record["deposited"] = scene.get("counts", {}).get("deposited")
        for key in SUMMARY_SCENE:
            record[key] = scene.get(key)
    elif os.path.isfile(os.path.join(failed_dir(out_dir), row.description, "status.json")):
        info = read_json(os.path.join(failed_dir(out_dir), row.description, "status.json"))
        record.update(status=info["status"], message=info.get("message", ""),
                      run_time_s=info.get("run_time_s"))
    record.update(row.params)
    return record


SUMMARY_FITS = ("fd_pore_contour", "fd_surface_profile")
SUMMARY_VALUES = ("porosity", "fd_surface_profile_higuchi", "specific_surface_per_m",
                  "mean_solid_chord_m", "mean_pore_chord_m", "contiguity",
                  "coordination_number")
SUMMARY_SCENE = ("capture_efficiency", "stop_reason", "wall_time_s", "sim_time_s")
