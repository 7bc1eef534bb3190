"""YADE runs that listen on nothing (core.yadelaunch), with the same bytes as the yade launcher.

The ``yade`` launcher opens a Python console (port 9000) and an XML-RPC info server (port 21000)
on all interfaces before it runs a script; the project runs its scripts in YADE's Python without
it. The listening sockets are read from /proc while the YADE process runs.
"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys

import pytest

import listening
from core import yadelaunch
from core.errors import UserError
from core import rundeposit
from validation import contact_suite

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

TESTS = os.path.dirname(os.path.abspath(__file__))
# These hashes pin the current model's bytes: packing.csv of a 20-particle deposit at the
# defaults, seed 1, --threads 1 (one OpenMP thread: a fixed order of the force sums), YADE
# 2023.02a on x86-64. Measured the same under the yade launcher and core.yadelaunch. A change
# is a change of the deposits' results (or of the machine's floating point), to be explained.
PACKING_SHA256 = {"tube": "ec07a09b0948abc0d09c463eafc4065508f83e59074a03d84788242d6ed2b4c9",
                  "plate": "975f1d9d7928c3848b0b42c87f60cf8cf60b121c06f339ca4e9dd4f001c9a220"}
SHORT_DEPOSIT = {"n_particles": 20, "seed": 1}


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def test_a_deposit_listens_on_nothing_while_it_runs(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "fouling.cli", "deposit", "--scene", "plate",
                             "--out", str(tmp_path / "run")], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        # deposit.py prints its first progress line once it runs, after anything the launcher
        # starts before a script (the yade launcher's servers) is listening; 300 particles
        # then take minutes, so YADE still runs while its sockets are read.
        for line in proc.stderr:
            if line.startswith("[deposit]"):
                break
        else:
            pytest.fail("the deposit ended before its first progress line")
        tree = [proc.pid] + listening.descendants(proc.pid)
        scripts = [pid for pid in tree if rundeposit.DEPOSIT_SCRIPT.encode()
                   in open("/proc/%d/cmdline" % pid, "rb").read().split(b"\0")]
        assert len(scripts) == 1, "the deposit's YADE process is not running"
        assert listening.listening(tree) == {}
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


SELF_CHECK = """
import json, os, sys
sys.path.insert(0, %r)
from yade import O
import listening
with open(sys.argv[1], "w") as f:
    json.dump({"listening": len(listening.listening([os.getpid()])),
               "threads": O.numThreads}, f)
"""


def test_the_contact_and_validation_runs_listen_on_nothing(tmp_path):
    # contact_suite's one runner of impact.py and resistance.py (fouling contact and validate),
    # here on a script that reads its own listening sockets
    script = tmp_path / "self_check.py"
    script.write_text(SELF_CHECK % TESTS)
    record = contact_suite._run_yade_script([str(script), None], "out.json", tmp_path)
    assert record["listening"] == 0 and record["threads"] == 1


@pytest.mark.parametrize("threads", [1, 2])
def test_the_launcher_sets_the_number_of_yade_threads(tmp_path, threads):
    # without OMP_NUM_THREADS YADE would take one thread per core, as OpenMP does; run as the
    # docs show it, python -m core.yadelaunch -j N SCRIPT ARGS
    script, out = tmp_path / "self_check.py", tmp_path / "out.json"
    script.write_text(SELF_CHECK % TESTS)
    assert yadelaunch.main(["-j", str(threads), str(script), str(out)]) == 0
    assert json.loads(out.read_text()) == {"listening": 0, "threads": threads}


@pytest.mark.parametrize("scene", ["tube", "plate"])
def test_a_short_deposit_at_the_defaults_gives_the_pinned_packing(tmp_path, scene):
    rundeposit.run_deposit(dict(SHORT_DEPOSIT, scene=scene), str(tmp_path / "run"), threads=1)
    assert sha256(tmp_path / "run" / "packing.csv") == PACKING_SHA256[scene]


def test_the_yade_launcher_runs_deposit_py_to_the_same_bytes(tmp_path):
    out = tmp_path / "run"
    subprocess.run(["yade", "-n", "-j", "1", "-x", rundeposit.DEPOSIT_SCRIPT, "--out", str(out),
                    "scene=tube"] + ["%s=%r" % item for item in SHORT_DEPOSIT.items()],
                   check=True, capture_output=True, timeout=300, cwd=tmp_path)
    assert sha256(out / "packing.csv") == PACKING_SHA256["tube"]


@pytest.mark.parametrize("first_line, python", [
    ("#!/usr/bin/python3.11", "/usr/bin/python3.11"),
    ("#!/usr/bin/env python3", shutil.which("python3")),
    ("#!/usr/bin/env -S python3 -u", shutil.which("python3")),
])
def test_the_launchers_python_is_read_from_its_first_line(first_line, python):
    if python is None or not os.access(python, os.X_OK):
        pytest.skip("%s is not on this machine" % python)
    assert yadelaunch.launcher_python(first_line + "\nimport sys\n", "yade") == python


@pytest.mark.parametrize("text", ["import sys\n", "#!/no/such/python\n", "#!/usr/bin/env\n"])
def test_a_launcher_without_a_python_is_refused_with_one_line(text):
    with pytest.raises(UserError, match="names no Python interpreter") as info:
        yadelaunch.launcher_python(text, "/usr/bin/yade")
    assert info.value.exit_code == 1


def test_yades_package_folder_is_the_quoted_path_holding_it(tmp_path):
    (tmp_path / "py" / "yade").mkdir(parents=True)
    (tmp_path / "py" / "yade" / "__init__.py").write_text("")
    text = "prefix = '/usr'\nsys.path.insert(1,'%s')\n" % (tmp_path / "py")
    assert yadelaunch.package_folder(text, "yade") == str(tmp_path / "py")
    with pytest.raises(UserError, match="names no folder holding YADE's Python package"):
        yadelaunch.package_folder("prefix = '/usr'\n", "yade")


def test_a_missing_yade_is_one_line_with_the_way_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(UserError) as info:
        yadelaunch.command("script.py")
    assert str(info.value) == "yade is not installed (./install.sh installs it)"
    assert info.value.exit_code == 1
