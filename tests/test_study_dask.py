"""The Dask backend on a real scheduler and real workers started on this machine."""

import concurrent.futures
import json
import os
import subprocess
import sys
import time

import pytest

import study_doubles
from core.errors import UserError
from studies import backends
from studies.runner import run_study

pytest.importorskip("distributed")

TESTS = os.path.dirname(os.path.abspath(__file__))
DASK = os.path.join(os.path.dirname(sys.executable), "dask")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """`dask scheduler` and `dask worker` (2 processes, 1 thread each), listening on 127.0.0.1.

    Yields (address, execution log path, gate file for study_doubles.gated_simulate, the
    cluster's processes)."""
    tmp = tmp_path_factory.mktemp("dask")
    scheduler_file, log, gate = str(tmp / "scheduler.json"), str(tmp / "exec.log"), str(tmp / "go")
    # the workers import the stand-ins from tests/ and log executions where the test reads them
    path = os.pathsep.join([TESTS] + [p for p in [os.environ.get("PYTHONPATH")] if p])
    # saturation 1: a worker is sent a row only when its thread is free, so a study's rows not
    # yet running wait in the scheduler, which drops them when that study's client goes away
    env = dict(os.environ, PYTHONPATH=path, STUDY_TEST_LOG=log, STUDY_TEST_RUN="dask",
               STUDY_TEST_SLEEP="0.5", STUDY_TEST_GATE=gate,
               DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION="1.0")
    # every server on loopback: the dashboards too, which --no-dashboard alone leaves on all
    # interfaces
    loopback = ["--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0", "--no-dashboard"]
    procs = [subprocess.Popen([DASK, "scheduler", "--port", "0", "--scheduler-file",
                               scheduler_file] + loopback, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        address = read_scheduler_address(scheduler_file, timeout_s=60)
        procs.append(subprocess.Popen([DASK, "worker", "--scheduler-file", scheduler_file,
                                       "--nworkers", "2", "--nthreads", "1"] + loopback, env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, log, gate, procs
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            proc.wait(timeout=30)


def read_scheduler_address(path, timeout_s):
    """The address in a scheduler file, once the scheduler has written it whole: the file can
    exist before its JSON is complete (seen on a loaded machine)."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with open(path) as f:
                return json.load(f)["address"]
        except (FileNotFoundError, ValueError, KeyError):
            assert time.monotonic() < deadline, "the scheduler wrote no address in " + path
            time.sleep(0.1)


def executions(log, descriptions):
    """How many times each of ``descriptions`` was simulated (the cluster's log is shared)."""
    with open(log) as f:
        ran = [line.split()[1] for line in f]
    return {d: ran.count(d) for d in descriptions}


def scheduler_tasks(client):
    return client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks))


def wait_until(condition, what, timeout_s=60):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, "timed out waiting for " + what
        time.sleep(0.02)


def test_the_cluster_the_tests_start_listens_on_loopback_only(cluster):
    psutil = pytest.importorskip("psutil")
    servers = []
    for proc in cluster[3]:
        parent = psutil.Process(proc.pid)
        for process in [parent] + parent.children(recursive=True):
            servers += [c.laddr for c in process.net_connections("inet") if c.status == "LISTEN"]
    assert len(servers) >= 4  # the scheduler, two workers, their nannies
    assert {ip for ip, _ in servers} == {"127.0.0.1"}


def test_dask_backend_runs_every_row_in_the_cluster_workers(cluster, tmp_path):
    address, log = cluster[:2]
    (tmp_path / "d.table").write_text("description seed friction\n" + "".join(
        "r%d %d 0.4\n" % (i, i + 1) for i in range(4)) + "bad 9 %r\n" % study_doubles.FAIL_FRICTION)
    out = str(tmp_path / "out")
    lines = []
    records = run_study(str(tmp_path / "d.table"), out, backend="dask", scheduler=address,
                        simulate=study_doubles.simulate, analyze=study_doubles.analyze,
                        report=False, log=lines.append)
    assert [r["status"] for r in records] == ["ok"] * 4 + ["failed"]
    assert len(lines) == 5
    from distributed import Client
    with Client(address) as client:
        workers = set(client.run(os.getpid).values())
    for i in range(4):
        with open(os.path.join(out, "rows", "r%d" % i, "row.json")) as f:
            assert int(json.load(f)["host"].rsplit(":", 1)[1]) in workers  # not in this process
    assert executions(log, ["bad", "r0", "r1", "r2", "r3"]) == dict.fromkeys(
        ["bad", "r0", "r1", "r2", "r3"], 1)  # each row exactly once


DASK_STUDY_SCRIPT = """
import sys
sys.path.insert(0, %r)
import study_doubles
from studies.runner import run_study
run_study(sys.argv[1], sys.argv[2], backend="dask", scheduler=sys.argv[3],
          simulate=study_doubles.gated_simulate, analyze=study_doubles.analyze, report=False)
""" % TESTS


def test_study_killed_mid_row_and_started_again_at_once_loses_no_running_row(cluster, tmp_path):
    address, log, gate, _ = cluster
    rows = ["k%d" % i for i in range(4)]
    table, out = tmp_path / "k.table", str(tmp_path / "out")
    table.write_text("description seed\n" + "".join("%s %d\n" % (d, i + 1)
                                                    for i, d in enumerate(rows)))
    from distributed import Client
    with Client(address) as client:
        first = subprocess.Popen([sys.executable, "-c", DASK_STUDY_SCRIPT, str(table), out,
                                  address], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        # both workers hold a row of the first study, waiting at the gate
        wait_until(lambda: sum(executions(log, rows).values()) == 2 or first.poll() is not None,
                   "the first study's rows to start")
        running = {d for d, n in executions(log, rows).items() if n}
        first.kill()
        assert first.wait() == -9, first.stderr.read()
        wait_until(lambda: scheduler_tasks(client) == 0, "the scheduler to drop the first study")
        second = concurrent.futures.ThreadPoolExecutor(1).submit(
            run_study, str(table), out, backend="dask", scheduler=address,
            simulate=study_doubles.gated_simulate, analyze=study_doubles.analyze, report=False,
            log=lambda line: None)
        # the second study has cleaned its staging folder and submitted its rows, while the
        # first study's two rows still run on the workers
        wait_until(lambda: scheduler_tasks(client) or second.done(), "the second study's rows")
        assert len(os.listdir(os.path.join(out, ".staging"))) == 4  # their folders and locks
        with open(gate, "w"):
            pass
        records = second.result(timeout=120)
    assert [r["status"] for r in records] == ["ok"] * 4
    assert executions(log, rows) == dict.fromkeys(rows, 1)  # nothing computed twice
    for description in running:  # kept from the first study's workers, not recomputed
        with open(os.path.join(out, "rows", description, "row.json")) as f:
            assert json.load(f)["status"] == "ok"
    assert os.listdir(os.path.join(out, ".staging")) == []


def test_dask_backend_resumes_like_the_local_one(cluster, tmp_path):
    address = cluster[0]
    (tmp_path / "d.table").write_text("description seed\na 1\nb 2\n")
    out = str(tmp_path / "out")
    run_study(str(tmp_path / "d.table"), out, jobs=1, simulate=study_doubles.simulate,
              analyze=study_doubles.analyze, report=False, log=lambda line: None)
    lines = []
    records = run_study(str(tmp_path / "d.table"), out, backend="dask", scheduler=address,
                        simulate=study_doubles.simulate, analyze=study_doubles.analyze,
                        report=False, log=lines.append)
    assert [r["status"] for r in records] == ["ok", "ok"]
    assert lines == ["2 of 2 rows already finished in %s: skipped" % out]


def test_unreachable_scheduler_is_a_one_line_error_before_anything_is_written(tmp_path,
                                                                              monkeypatch):
    monkeypatch.setattr(backends, "CONNECT_TIMEOUT", "1s")
    (tmp_path / "d.table").write_text("description seed\na 1\n")
    with pytest.raises(UserError, match=r"^cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        run_study(str(tmp_path / "d.table"), str(tmp_path / "out"), backend="dask",
                  scheduler="tcp://127.0.0.1:9", simulate=study_doubles.simulate,
                  analyze=study_doubles.analyze, report=False, log=lambda line: None)
    assert not os.path.exists(tmp_path / "out")


@pytest.mark.parametrize("address", ["127.0.0.1:8786", "http://127.0.0.1:8786", "nonsense",
                                     "tcp://127.0.0.1:port", "tcp://127.0.0.1:99999", "tcp://"])
def test_malformed_scheduler_is_a_one_line_error_before_anything_is_written(tmp_path, address):
    (tmp_path / "d.table").write_text("description seed\na 1\n")
    with pytest.raises(UserError, match=r"^--scheduler '.*': allowed tcp://HOST:PORT or "
                                        r"tls://HOST:PORT"):
        run_study(str(tmp_path / "d.table"), str(tmp_path / "out"), backend="dask",
                  scheduler=address, simulate=study_doubles.simulate,
                  analyze=study_doubles.analyze, report=False, log=lambda line: None)
    assert not os.path.exists(tmp_path / "out")
