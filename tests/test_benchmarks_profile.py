"""benchmarks/deposit_profile.py on a 20-particle plate deposit: the record it writes, and the
contacts the engines stepped (counted after each check). One YADE subprocess of a few seconds."""

import json
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

def test_a_growing_deposit_steps_fewer_contacts_on_average_than_it_ends_with(tmp_path):
    out, keep = tmp_path / "profile.json", tmp_path / "kept"
    done = subprocess.run([sys.executable, "-m", "benchmarks.deposit_profile",
                           "--set", "scene=plate",
                           "--set", "n_particles=20", "--set", "stiffness_scale=0.01",
                           "--max-wall", "60", "--keep", str(keep), "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    record = json.loads(out.read_text())
    assert record["stop_reason"] == "rest"
    assert record["particles"] == 20
    # the first particles fly alone and the last checks hold every contact, so the mean over
    # the steps lies strictly between none and the final count
    assert 0 < record["mean_contacts"] < record["final_contacts"]
    # every real contact is an interaction; interactions also count touching bounding boxes
    assert record["contact_steps"] <= record["interaction_steps"]
    # the three phases split every step the engines ran, once
    assert sum(record["phase_steps"].values()) == record["steps"]
    assert record["phase_steps"]["filling"] > 0
    # --keep leaves the script YADE ran and its raw record, which the result is made from
    assert (keep / "profiled.py").is_file()
    raw = json.loads((keep / "profiled.json").read_text())
    assert raw["steps"] == record["steps"] and raw["contact_steps"] == record["contact_steps"]
