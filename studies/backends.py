"""Where a study's rows run: a local process pool, or a Dask distributed cluster.

A backend is ``backend(tasks, jobs, scheduler)``: it runs ``runner.execute_row`` on every task and
yields each row's result dict as soon as that row finishes, in completion order. Results are read
from the rows' own output (execute_row never raises for a row's failure), never from an exit code.

Dask is imported only by the dask backend, so the local backend works without it installed.
"""

import os
from concurrent.futures import ProcessPoolExecutor, as_completed

from fouling.errors import UserError
from studies.runner import STATUS_FAILED, execute_row

# How long the Dask client waits for the scheduler to answer before giving up.
CONNECT_TIMEOUT = "20s"


def _lost(task, exc):
    """The result of a row whose worker died or could not run it at all."""
    text = str(exc).strip().splitlines()
    return {"description": task.description, "status": STATUS_FAILED,
            "message": "worker lost: %s" % (text[0] if text else type(exc).__name__),
            "run_time_s": 0.0, "cpu_time_s": 0.0, "host": ""}


def run_local(tasks, jobs=1, scheduler=None):
    """Run the rows in a pool of ``jobs`` local processes (each row one YADE process).

    Parameters
    ----------
    tasks : list of runner.RowTask
    jobs : int
        Rows run at once, >= 1.
    scheduler : None
        Not used (the local backend has no scheduler).

    Yields
    ------
    dict
        Each row's result, as rows finish.
    """
    if scheduler is not None:
        raise UserError("--scheduler applies to --backend dask only")
    if not tasks:
        return
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks))) as pool:
        futures = {pool.submit(execute_row, task): task for task in tasks}
        try:
            for future in as_completed(futures):
                try:
                    yield future.result()
                except Exception as exc:  # noqa: BLE001 - e.g. a worker killed by the OS
                    yield _lost(futures[future], exc)
        finally:
            for future in futures:
                future.cancel()


def run_dask(tasks, jobs=None, scheduler=None):
    """Run the rows on the Dask distributed cluster whose scheduler is at ``scheduler``.

    Every worker must see the study directory at the same path (a shared file system) and have
    this project and YADE installed; each worker thread runs one row at a time, so start workers
    with ``--nthreads 1`` and as many ``--nworkers`` as cores.

    Parameters
    ----------
    tasks : list of runner.RowTask
    jobs : None
        Not used: the cluster runs as many rows at once as it has worker threads.
    scheduler : str
        The scheduler's address, e.g. ``tcp://10.0.0.5:8786``.

    Yields
    ------
    dict
        Each row's result, as rows finish.
    """
    if not scheduler:
        raise UserError("--backend dask needs --scheduler ADDRESS (e.g. tcp://127.0.0.1:8786)")
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise UserError("--backend dask needs the distributed package: rerun ./install.sh") \
            from None
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as exc:
        raise UserError("cannot reach the Dask scheduler at %s: %s"
                        % (scheduler, str(exc).splitlines()[0] if str(exc) else
                           type(exc).__name__)) from None
    with client:
        # pure=False: a row is an experiment with side effects, never a cached value; the key
        # carries the pid so a restarted study does not collide with a forgotten one.
        futures = {client.submit(execute_row, task, pure=False,
                                 key="row-%s-%d" % (task.description, os.getpid())): task
                   for task in tasks}
        try:
            for future in dask_completed(futures):
                try:
                    yield future.result()
                except Exception as exc:  # noqa: BLE001 - e.g. the task's workers all died
                    yield _lost(futures[future], exc)
        finally:
            client.cancel(list(futures))


BACKENDS = {"local": run_local, "dask": run_dask}
