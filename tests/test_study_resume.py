"""Resume: a study killed at any moment and started again repeats no finished row."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time

import pytest

import study_doubles
from core.errors import UserError
from studies.rows import StudyLock
from studies.runner import run_study

TESTS = os.path.dirname(os.path.abspath(__file__))
ROWS = 8

STUDY_SCRIPT = """
import sys
sys.path.insert(0, %r)
import study_doubles
from studies.runner import run_study
run_study(sys.argv[1], sys.argv[2], jobs=2, simulate=study_doubles.simulate,
          analyze=study_doubles.analyze, report=False)
""" % TESTS


def make_table(tmp_path, rows=ROWS, friction=0.4):
    lines = ["description seed friction"]
    lines += ["row%d %d %r" % (i, i + 1, friction) for i in range(rows)]
    path = tmp_path / "resume.table"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def finished(out):
    rows = os.path.join(out, "rows")
    if not os.path.isdir(rows):
        return set()
    return {d for d in os.listdir(rows) if os.path.isfile(os.path.join(rows, d, "analysis.json"))}


def executions(log, run):
    with open(log) as f:
        return [line.split()[1] for line in f if line.split()[0] == run]


def digest(folder):
    h = hashlib.sha256()
    for name in sorted(os.listdir(folder)):
        with open(os.path.join(folder, name), "rb") as f:
            h.update(name.encode() + f.read())
    return h.hexdigest()


def start_study(table, out, log, run, sleep):
    env = dict(os.environ, STUDY_TEST_LOG=log, STUDY_TEST_RUN=run, STUDY_TEST_SLEEP=str(sleep))
    # a session of its own, so the kill takes the pool workers too, as a power cut would
    return subprocess.Popen([sys.executable, "-c", STUDY_SCRIPT, table, out], env=env,
                            start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("kill_after", [1, 4])
def test_study_killed_mid_run_then_restarted_repeats_no_finished_row(tmp_path, kill_after):
    table, out, log = make_table(tmp_path), str(tmp_path / "out"), str(tmp_path / "exec.log")
    first = start_study(table, out, log, "first", sleep=0.4)
    deadline = time.monotonic() + 60
    while len(finished(out)) < kill_after and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait()
    before = finished(out)
    assert kill_after <= len(before) < ROWS, "the kill came too late to test a resume"
    digests = {d: digest(os.path.join(out, "rows", d)) for d in before}

    second = start_study(table, out, log, "second", sleep=0.0)
    stdout, stderr = second.communicate(timeout=120)
    assert second.returncode == 0, stderr

    rerun = executions(log, "second")
    all_rows = {"row%d" % i for i in range(ROWS)}
    assert sorted(rerun) == sorted(all_rows - before)  # each unfinished row once, no finished one
    assert finished(out) == all_rows
    assert {d: digest(os.path.join(out, "rows", d)) for d in before} == digests
    assert os.listdir(os.path.join(out, ".staging")) == []  # the killed rows' leftovers are gone
    assert "%d of %d rows already finished" % (len(before), ROWS) in stdout
    with open(os.path.join(out, "summary.csv")) as f:
        assert len(f.read().splitlines()) == 1 + ROWS


CLI_SCRIPT = """
import sys
sys.path.insert(0, %r)
import study_doubles
from studies import runner
runner.simulate_deposit, runner.analyze_deposit = study_doubles.simulate, study_doubles.analyze
from fouling.cli import main
sys.exit(main(["study", sys.argv[1], "--out", sys.argv[2], "--jobs", "2"]))
""" % TESTS


def alive(pid):
    """True while ``pid`` runs (a zombie, dead but not yet reaped by its parent, is not)."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def processes_of(log, run):
    """The worker and stand-in YADE pids of every row the run started."""
    with open(log) as f:
        return {int(pid) for line in f if line.split()[0] == run
                for pid in line.split()[2:] if pid != "-"}


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_signal_to_the_study_stops_every_row_frees_the_lock_and_the_study_resumes(tmp_path,
                                                                                  monkeypatch,
                                                                                  signum):
    fast, slow = ["f0", "f1"], ["s0", "s1", "s2", "s3"]
    table = tmp_path / "s.table"
    table.write_text("description seed friction\n" + "".join(
        "%s %d %r\n" % (d, i + 1, 0.4 if d in fast else study_doubles.SLOW_FRICTION)
        for i, d in enumerate(fast + slow)))
    out, log = str(tmp_path / "out"), str(tmp_path / "exec.log")
    # slow rows: a stand-in YADE of 60 s, so only a stop ends them within the test
    env = dict(os.environ, STUDY_TEST_LOG=log, STUDY_TEST_RUN="first", STUDY_TEST_SLOW="60")
    # output to a file: a pipe would wait for every process that inherited it
    stderr_path = tmp_path / "stderr"
    with open(stderr_path, "w") as stderr_file:
        study = subprocess.Popen([sys.executable, "-c", CLI_SCRIPT, str(table), out], env=env,
                                 start_new_session=True, stdout=subprocess.DEVNULL,
                                 stderr=stderr_file)
    try:
        deadline = time.monotonic() + 60
        while not (finished(out) == set(fast) and os.path.exists(log)
                   and sorted(executions(log, "first")) == fast + slow[:2]):
            assert time.monotonic() < deadline and study.poll() is None, stderr_path.read_text()
            time.sleep(0.02)
        kept = {d: digest(os.path.join(out, "rows", d)) for d in fast}
        os.kill(study.pid, signum)  # the study process alone, as kill PID does
        study.wait(timeout=60)
        stderr = stderr_path.read_text()
        with StudyLock(out):  # free at once: no worker holds it
            pass
        pids = processes_of(log, "first")
        deadline = time.monotonic() + 10
        while any(alive(pid) for pid in pids) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not [pid for pid in pids if alive(pid)], "workers or YADE outlived the study"
    finally:
        for pid in processes_of(log, "first") if os.path.exists(log) else ():
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
    assert sorted(executions(log, "first")) == fast + slow[:2]  # the queued rows never ran
    if signum == signal.SIGKILL:
        assert study.returncode == -signal.SIGKILL
    else:
        assert study.returncode == 128 + signum
        assert os.listdir(os.path.join(out, ".staging")) == []  # the killed rows' folders
        assert ("fouling study: stopped by %s: 2 of 6 rows finished, kept in %s"
                % (signal.Signals(signum).name, os.path.join(out, "rows"))) in stderr
    assert finished(out) == set(fast)

    monkeypatch.setenv("STUDY_TEST_LOG", log)
    monkeypatch.setenv("STUDY_TEST_RUN", "second")
    records = run_study(str(table), out, jobs=2, simulate=study_doubles.simulate,
                        analyze=study_doubles.analyze, report=False, log=lambda line: None)
    assert [r["status"] for r in records] == ["ok"] * 6
    assert sorted(executions(log, "second")) == slow  # the stopped and the queued rows, once
    assert {d: digest(os.path.join(out, "rows", d)) for d in fast} == kept
    assert finished(out) == set(fast + slow)
    assert os.listdir(os.path.join(out, ".staging")) == []


def test_finished_study_started_again_runs_nothing(tmp_path, monkeypatch):
    log = str(tmp_path / "exec.log")
    monkeypatch.setenv("STUDY_TEST_LOG", log)
    table, out = make_table(tmp_path, rows=3), str(tmp_path / "out")
    for run in ("first", "second"):
        monkeypatch.setenv("STUDY_TEST_RUN", run)
        records = run_study(table, out, jobs=1, simulate=study_doubles.simulate,
                            analyze=study_doubles.analyze, report=False, log=lambda line: None)
        assert [r["status"] for r in records] == ["ok"] * 3
    assert len(executions(log, "first")) == 3
    assert executions(log, "second") == []


def test_failed_row_is_retried_on_restart_and_its_failure_record_removed(tmp_path, monkeypatch):
    log = str(tmp_path / "exec.log")
    monkeypatch.setenv("STUDY_TEST_LOG", log)
    out = str(tmp_path / "out")
    (tmp_path / "f.table").write_text("description seed friction\nok 1 0.4\nbad 2 %r\n"
                                      % study_doubles.FAIL_FRICTION)
    monkeypatch.setenv("STUDY_TEST_RUN", "first")
    records = run_study(str(tmp_path / "f.table"), out, simulate=study_doubles.simulate,
                        analyze=study_doubles.analyze, report=False, log=lambda line: None)
    assert [r["status"] for r in records] == ["ok", "failed"]
    with open(os.path.join(out, "failed", "bad", "status.json")) as f:
        assert "stand-in failure" in json.load(f)["message"]
    assert os.path.isfile(os.path.join(out, "failed", "bad", "yade.log"))
    # the failing row is changed to one that succeeds: a finished row's parameters never change
    (tmp_path / "f.table").write_text("description seed friction\nok 1 0.4\nbad 2 0.4\n")
    monkeypatch.setenv("STUDY_TEST_RUN", "second")
    records = run_study(str(tmp_path / "f.table"), out, simulate=study_doubles.simulate,
                        analyze=study_doubles.analyze, report=False, log=lambda line: None)
    assert [r["status"] for r in records] == ["ok", "ok"]
    assert executions(log, "second") == ["bad"]
    assert not os.path.exists(os.path.join(out, "failed", "bad"))


def test_finished_row_whose_parameters_changed_is_refused_before_anything_runs(tmp_path,
                                                                               monkeypatch):
    log = str(tmp_path / "exec.log")
    monkeypatch.setenv("STUDY_TEST_LOG", log)
    out = str(tmp_path / "out")
    run_study(make_table(tmp_path, rows=2), out, simulate=study_doubles.simulate,
              analyze=study_doubles.analyze, report=False, log=lambda line: None)
    os.remove(log)
    with pytest.raises(UserError, match=r"rows/row0 was run with friction=0.4 but the table now "
                                        r"says 0.3: remove that folder"):
        run_study(make_table(tmp_path, rows=2, friction=0.3), out,
                  simulate=study_doubles.simulate, analyze=study_doubles.analyze,
                  report=False, log=lambda line: None)
    assert not os.path.exists(log)


def test_second_study_on_the_same_directory_is_refused_while_the_first_runs(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with StudyLock(str(out)):
        with pytest.raises(UserError, match="another study is running in"):
            run_study(make_table(tmp_path, rows=1), str(out), simulate=study_doubles.simulate,
                      analyze=study_doubles.analyze, report=False, log=lambda line: None)
    # released: the same study now runs
    records = run_study(make_table(tmp_path, rows=1), str(out), simulate=study_doubles.simulate,
                        analyze=study_doubles.analyze, report=False, log=lambda line: None)
    assert records[0]["status"] == "ok"


def test_row_folder_without_analysis_json_is_run_again_and_replaced(tmp_path, monkeypatch):
    log = str(tmp_path / "exec.log")
    monkeypatch.setenv("STUDY_TEST_LOG", log)
    monkeypatch.setenv("STUDY_TEST_RUN", "first")
    table, out = make_table(tmp_path, rows=2), str(tmp_path / "out")
    run_study(table, out, simulate=study_doubles.simulate, analyze=study_doubles.analyze,
              report=False, log=lambda line: None)
    os.remove(os.path.join(out, "rows", "row1", "analysis.json"))  # e.g. deleted by hand
    monkeypatch.setenv("STUDY_TEST_RUN", "second")
    run_study(table, out, simulate=study_doubles.simulate, analyze=study_doubles.analyze,
              report=False, log=lambda line: None)
    assert executions(log, "second") == ["row1"]
    assert finished(out) == {"row0", "row1"}
