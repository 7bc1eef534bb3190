"""The Dask backend on a real scheduler and real workers started on this machine."""

import json
import os
import subprocess
import sys
import time

import pytest

import study_doubles
from fouling.errors import UserError
from studies import backends
from studies.runner import run_study

pytest.importorskip("distributed")

TESTS = os.path.dirname(os.path.abspath(__file__))
DASK = os.path.join(os.path.dirname(sys.executable), "dask")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """`dask scheduler` and `dask worker` (2 processes, 1 thread each) on 127.0.0.1.

    Yields (address, execution log path, worker environment)."""
    tmp = tmp_path_factory.mktemp("dask")
    scheduler_file, log = str(tmp / "scheduler.json"), str(tmp / "exec.log")
    # the workers import the stand-ins from tests/ and log executions where the test reads them
    path = os.pathsep.join([TESTS] + [p for p in [os.environ.get("PYTHONPATH")] if p])
    env = dict(os.environ, PYTHONPATH=path, STUDY_TEST_LOG=log, STUDY_TEST_RUN="dask",
               STUDY_TEST_SLEEP="0.5")
    common = ["--no-dashboard"]
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--scheduler-file", scheduler_file] + common, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not os.path.exists(scheduler_file) and time.monotonic() < deadline:
            time.sleep(0.1)
        procs.append(subprocess.Popen([DASK, "worker", "--scheduler-file", scheduler_file,
                                       "--nworkers", "2", "--nthreads", "1"] + common, env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with open(scheduler_file) as f:
            address = json.load(f)["address"]
        from distributed import Client
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address, log
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            proc.wait(timeout=30)


def test_dask_backend_runs_every_row_in_the_cluster_workers(cluster, tmp_path):
    address, log = cluster
    (tmp_path / "d.table").write_text("description seed friction\n" + "".join(
        "r%d %d 0.4\n" % (i, i + 1) for i in range(4)) + "bad 9 %r\n" % study_doubles.FAIL_FRICTION)
    out = str(tmp_path / "out")
    lines = []
    records = run_study(str(tmp_path / "d.table"), out, backend="dask", scheduler=address,
                        simulate=study_doubles.simulate, analyze=study_doubles.analyze,
                        report=False, log=lines.append)
    assert [r["status"] for r in records] == ["ok"] * 4 + ["failed"]
    assert len(lines) == 5
    hosts = set()
    for i in range(4):
        with open(os.path.join(out, "rows", "r%d" % i, "row.json")) as f:
            hosts.add(json.load(f)["host"])
    pids = {int(h.rsplit(":", 1)[1]) for h in hosts}
    assert os.getpid() not in pids
    assert len(pids) == 2  # 4 rows of 0.5 s on 2 idle single-thread workers: both take rows
    with open(log) as f:
        ran = [line.split()[1] for line in f]
    assert sorted(ran) == ["bad", "r0", "r1", "r2", "r3"]  # each row exactly once


def test_dask_backend_resumes_like_the_local_one(cluster, tmp_path):
    address, _ = cluster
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


def test_unreachable_scheduler_is_a_one_line_error(tmp_path, monkeypatch):
    monkeypatch.setattr(backends, "CONNECT_TIMEOUT", "1s")
    (tmp_path / "d.table").write_text("description seed\na 1\n")
    with pytest.raises(UserError, match=r"^cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        run_study(str(tmp_path / "d.table"), str(tmp_path / "out"), backend="dask",
                  scheduler="tcp://127.0.0.1:9", simulate=study_doubles.simulate,
                  analyze=study_doubles.analyze, report=False, log=lambda line: None)
