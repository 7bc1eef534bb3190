"""``fouling contact`` / ``fouling validate contact``: bad input refused, report and comparison."""

import json
import shutil

import pytest

from fouling import cli
from validation import contact_suite

BAD_SETS = [
    (["--set", "radius=-1e-5"], "radius=-1e-05 m: allowed float in [1e-07, 1]"),
    (["--set", "poisson=0.5"], "poisson=0.5 -: allowed float in [0, 0.5)"),
    (["--set", "wall_poisson=0.7"], "wall_poisson=0.7 -: allowed float in [0, 0.5)"),
    (["--set", "restitution=0"], "restitution=0 -: allowed float in (0, 1]"),
    (["--set", "restitution=1.01"], "restitution=1.01 -: allowed float in (0, 1]"),
    (["--set", "restitution=0.5", "--set", "beta=0.2"],
     "restitution and beta are both given: give one of the two damping forms"),
    (["--set", "angle_deg=90"], "angle_deg=90 deg: allowed float in [0, 89]"),
    (["--set", "speed=fast"], "speed='fast': allowed float in (0, 200]"),
    (["--set", "colour=red"], "unknown parameter 'colour'"),
    (["--set", "radius"], "'radius': expected NAME=VALUE"),
    (["--set", "radius2=1e-5"], "radius2 is for case=sphere-sphere or sphere-tube only"),
]


@pytest.mark.parametrize("extra,message", BAD_SETS)
def test_bad_contact_parameters_give_one_line_and_exit_2(extra, message, capsys):
    code = cli.main(["contact", "--case", "sphere-wall"] + extra)
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("fouling contact: error: ")
    assert message in err


def test_unknown_case_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["contact", "--case", "sphere-cube"])
    assert stop.value.code == 2
    assert "sphere-sphere" in capsys.readouterr().err


def _write(tmp_path, text):
    path = tmp_path / "other.csv"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("text,message", [
    ("test,case,quantity,value\n", "header test,case,quantity,value: expected"),
    ("test,variant,quantity,value\nT99,x,restitution,1\n", ":2: test 'T99': allowed T1, T2"),
    ("test,variant,quantity,value\nT1,nope,restitution,1\n", ":2: T1 has no case 'nope'"),
    ("test,variant,quantity,value\nT3,e=0.5,speed,1\n", ":2: quantity 'speed': allowed"),
    ("test,variant,quantity,value\nT3,e=0.5,restitution,half\n", ":2: not a number"),
    ("test,variant,t,overlap,fn\nT1,glass R=10mm v=10,0,1e-6\n", ":2: 4 fields, expected 5"),
])
def test_compare_file_errors_name_file_line_and_what_is_allowed(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as err:
        contact_suite.read_compare(path)
    assert str(err.value).startswith(path)
    assert message in str(err.value)


def test_compare_file_reads_summary_values_and_series(tmp_path):
    path = _write(tmp_path, "test,variant,quantity,value\n# a comment\n"
                            "T3,e=0.5,restitution,0.497\nT4,fly ash e=0.5 angle=30,spin1,2e5\n")
    got = contact_suite.read_compare(path)
    assert got["summary"] == {("T3", "e=0.5"): {"restitution": 0.497},
                              ("T4", "fly ash e=0.5 angle=30"): {"spin1": 2e5}}
    path = _write(tmp_path, "test,variant,t,overlap,fn\nT1,glass R=10mm v=10,0,0,0\n"
                            "T1,glass R=10mm v=10,1e-6,2e-6,3.5\n")
    got = contact_suite.read_compare(path)
    assert got["series"] == {("T1", "glass R=10mm v=10"): {"t": [0.0, 1e-6],
                                                            "overlap": [0.0, 2e-6],
                                                            "fn": [0.0, 3.5]}}


@pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")
def test_validate_contact_writes_report_with_the_other_code(tmp_path, capsys):
    other = _write(tmp_path, "test,variant,quantity,value\n"
                             "T1,fly ash R=25um v=10,max_force,0.0305\n")
    out = tmp_path / "report"
    code = cli.main(["validate", "contact", "--tests", "T1", "--out", str(out), "--compare",
                     other, "--quiet"])
    assert code == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["T1_force_overlap.png", "report.md",
                                                     "results.json"]
    text = (out / "report.md").read_text()
    assert "| other.csv | its rel. error |" in text
    row = next(line for line in text.splitlines()
               if line.startswith("| fly ash R=25um v=10 | max_force"))
    results = json.loads((out / "results.json").read_text())
    reference = results["tests"][0]["variants"][0]["table"]["max_force"]["reference"]
    assert "| 0.0305 | %+.3f%% |" % (100 * (0.0305 - reference) / reference) in row
