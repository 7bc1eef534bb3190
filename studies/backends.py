"""Where a study's rows run: local worker processes, or a Dask distributed cluster.

``connect(backend, jobs, scheduler)`` checks the backend (for Dask: reaches the scheduler) before
the study creates anything, and returns a context manager whose ``run(tasks)`` runs
``studies.rows.execute_row`` on every task and yields each row's result dict as soon as that row
finishes, in completion order. Results are read from the rows' own output (execute_row never
raises for a row's failure), never from an exit code. Closing the ``run`` generator stops the
rows it started: the local backend kills them, the Dask one cancels those not yet running.

Dask is imported only by the dask backend, so the local backend works without it installed.
"""

import ctypes
import multiprocessing
import os
import re
import signal
from multiprocessing import connection

from core.errors import UserError
from studies.rows import STATUS_FAILED, execute_row

# How long the Dask client waits for the scheduler to answer before giving up.
CONNECT_TIMEOUT = "20s"
SCHEDULER_RE = re.compile(r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})\Z")
PR_SET_PDEATHSIG = 1  # prctl(2), linux/prctl.h


def _lost(task, why):
    """The result of a row whose worker died or could not run it at all."""
    text = str(why).strip().splitlines()
    return {"description": task.description, "status": STATUS_FAILED,
            "message": "worker lost: %s" % (text[0] if text else type(why).__name__),
            "run_time_s": 0.0, "cpu_time_s": 0.0, "host": ""}


def die_with_parent(signum):
    """Have the kernel send ``signum`` to this process when its parent dies (Linux prctl)."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(ctypes.c_int(PR_SET_PDEATHSIG), ctypes.c_ulong(signum), ctypes.c_ulong(0),
                  ctypes.c_ulong(0), ctypes.c_ulong(0)) != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, "prctl(PR_SET_PDEATHSIG): %s" % os.strerror(errno))


def _kill_own_group(signum=None, frame=None):
    """Kill this worker's process group: the worker and the YADE process it runs."""
    os.killpg(0, signal.SIGKILL)


def _worker(rows, study_pid):
    """A local worker: runs the rows it receives on ``rows`` (a pipe) until it receives None.

    It lives in a process group of its own with the YADE process it runs, so the study stops
    a row by one killpg, and a signal to the terminal's group reaches the study alone, which
    stops every row itself. If the study dies (even by SIGKILL) the kernel sends this worker
    SIGTERM, and the worker kills its group.
    """
    os.setpgid(0, 0)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _kill_own_group)
    die_with_parent(signal.SIGTERM)
    if os.getppid() != study_pid:  # the study died before the line above
        _kill_own_group()
    for task in iter(rows.recv, None):
        rows.send(execute_row(task))


class _Worker:
    """A local worker process and the study's end of its pipe."""

    def __init__(self, context):
        self.pipe, theirs = context.Pipe()
        self.process = context.Process(target=_worker, args=(theirs, os.getpid()))
        self.process.start()
        theirs.close()  # only the worker's copy is left: EOF on ours when the worker dies
        try:  # also here, so the group exists before the study may kill it
            os.setpgid(self.process.pid, self.process.pid)
        except OSError:  # the worker set it first, or is already gone
            pass

    def kill(self):
        """SIGKILL the worker's process group (or the worker, if it has no group yet)."""
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            self.process.kill()

    def join(self):
        self.process.join()
        self.pipe.close()


class LocalBackend:
    """Rows run in ``jobs`` local worker processes at once, each row one YADE process.

    Parameters
    ----------
    jobs : int
        Rows run at once, >= 1.
    """

    def __init__(self, jobs):
        self.jobs = jobs

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def run(self, tasks):
        """Yield each row's result as rows finish; closed early, kill the rows still running."""
        # fork: a worker starts at once with the study's modules loaded; the study's lock is
        # closed in it (studies.rows._close_inherited_locks)
        context = multiprocessing.get_context("fork")
        queued = list(reversed(tasks))
        idle = [_Worker(context) for _ in range(min(self.jobs, len(tasks)))]
        busy = {}  # the study's end of a worker's pipe -> (worker, its task)
        try:
            while queued or busy:
                while queued and idle:
                    worker, task = idle.pop(), queued.pop()
                    worker.pipe.send(task)
                    busy[worker.pipe] = (worker, task)
                for pipe in connection.wait(list(busy)):
                    worker, task = busy.pop(pipe)
                    try:
                        result = pipe.recv()
                        idle.append(worker)
                    except EOFError:  # died without a result, e.g. killed by the OS
                        worker.join()
                        result = _lost(task, "its process ended with exit code %s"
                                       % worker.process.exitcode)
                        if queued:
                            idle.append(_Worker(context))
                    yield result
        finally:
            for worker in idle:
                try:
                    worker.pipe.send(None)  # no more rows: it returns
                except OSError:  # it died idle
                    pass
            for worker, _ in busy.values():
                worker.kill()
            for worker in idle + [worker for worker, _ in busy.values()]:
                worker.join()


class DaskBackend:
    """Rows run on the Dask distributed cluster whose scheduler is at ``scheduler``.

    Every worker must see the study directory at the same path (a shared file system with
    locks, as NFS has) and have this project and YADE installed; each worker thread runs one
    row at a time, so start workers with ``--nthreads 1`` and as many ``--nworkers`` as cores.
    The scheduler is reached when the backend is made, so a wrong address is an error before
    anything is written.

    Parameters
    ----------
    scheduler : str
        The scheduler's address, ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` (TLS takes its
        certificates from Dask's configuration).
    """

    def __init__(self, scheduler):
        if not scheduler:
            raise UserError("--backend dask needs --scheduler ADDRESS (e.g. "
                            "tcp://127.0.0.1:8786)")
        match = SCHEDULER_RE.match(scheduler)
        if not match or not 0 < int(match.group(3)) < 65536:
            raise UserError("--scheduler %r: allowed tcp://HOST:PORT or tls://HOST:PORT, e.g. "
                            "tcp://127.0.0.1:8786" % scheduler)
        try:
            from distributed import Client
        except ImportError:
            raise UserError("--backend dask needs the distributed package: rerun ./install.sh") \
                from None
        try:
            self.client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except Exception as exc:  # noqa: BLE001 - refused, timed out, TLS not configured...
            text = str(exc).strip().splitlines()
            raise UserError("cannot reach the Dask scheduler at %s: %s"
                            % (scheduler, text[0] if text else type(exc).__name__)) from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.client.close()
        return False

    def run(self, tasks):
        """Yield each row's result as rows finish; closed early, cancel the rows not started.

        Rows already running on a worker finish there (Dask does not interrupt a task) and
        publish themselves; a later start of the study waits for them instead of rerunning.
        """
        from distributed import as_completed

        # pure=False: a row is an experiment with side effects, never a cached value; the key
        # carries the pid so a restarted study does not collide with a forgotten one.
        futures = {self.client.submit(execute_row, task, pure=False,
                                      key="row-%s-%d" % (task.description, os.getpid())): task
                   for task in tasks}
        try:
            for future in as_completed(futures):
                try:
                    yield future.result()
                except Exception as exc:  # noqa: BLE001 - e.g. the task's workers all died
                    yield _lost(futures[future], exc)
        finally:
            self.client.cancel(list(futures))


def connect(backend, jobs=1, scheduler=None):
    """The backend named ``backend``, checked and (Dask) connected.

    Parameters
    ----------
    backend : {"local", "dask"}
    jobs : int
        Local backend: rows run at once. Not used by Dask (a cluster runs as many rows at once
        as its workers have threads).
    scheduler : str, optional
        Dask: the scheduler's address. Refused for the local backend.

    Raises
    ------
    UserError
        An unknown backend, a scheduler for the local one, or a Dask scheduler that is missing,
        malformed or unreachable.
    """
    if backend == "local":
        if scheduler is not None:
            raise UserError("--scheduler applies to --backend dask only")
        return LocalBackend(jobs)
    if backend == "dask":
        return DaskBackend(scheduler)
    raise UserError("backend %r: allowed local|dask" % backend)
