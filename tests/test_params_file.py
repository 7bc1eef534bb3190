"""``fouling deposit --params FILE.toml``: a parameter file beside ``--set``.

The file's values are checked as ``--set`` values are and reach YADE the same way; ``--set``
and ``--scene`` override them; scene.json records the file's path and values. Bad input is one
line naming the file and what is wrong, exit code 2, no output folder and no YADE. One short
deposit (ten grains, about a second each way) compares a run through the file with the same run
through --set; every other test runs no YADE.
"""

import json
import shutil

import pytest

from core import schema, stability
from fouling import cli
from fouling.commands import deposit
from tests.yade_script import REPO

# Ten grains on a plate, contacts softened 100x: at rest in about a second of CPU.
SHORT = {"scene": "plate", "n_particles": 10, "stiffness_scale": 0.01, "vtk": False, "seed": 3}
SHORT_TOML = 'scene = "plate"\nn_particles = 10\nstiffness_scale = 0.01\nvtk = false\nseed = 3\n'


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def no_yade(*args, **kwargs):
    raise AssertionError("bad input must be refused before YADE starts")


def refuse(tmp_path, monkeypatch, capsys, params_path, *extra):
    """Run ``fouling deposit --params params_path`` and return its one error line; asserts exit
    code 2, one line on stderr, no output folder and no YADE."""
    monkeypatch.setattr(deposit, "run_deposit", no_yade)
    out = tmp_path / "out"
    code = cli.main(["deposit", "--params", str(params_path), "--out", str(out)] + list(extra))
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists()
    return err.strip()


def test_file_values_are_checked_and_typed_as_set_values_are(tmp_path):
    path = write(tmp_path, 'n_particles = 300.0\nd_min = 2e-5\nlean = false\nscene = "plate"\n')
    assert schema.load_params_file(str(path)) == dict(
        schema.parse_assignments(["n_particles=300.0", "d_min=2e-5", "lean=false",
                                  "scene=plate"]))
    loaded = schema.load_params_file(str(path))
    assert type(loaded["n_particles"]) is int and type(loaded["d_min"]) is float


def test_set_and_scene_override_the_file_and_scene_json_records_it(tmp_path, monkeypatch):
    path = write(tmp_path, 'scene = "tube"\nn_particles = 50\nseed = 4\n')
    seen = {}

    def fake_run(params, out_dir, record=None, **kwargs):
        seen.update(params=params, record=record)
        return {"counts": {"deposited": 1, "fed": 1}, "capture_efficiency": 1.0}

    monkeypatch.setattr(deposit, "run_deposit", fake_run)
    code = cli.main(["deposit", "--params", str(path), "--scene", "plate", "--set", "seed=7",
                     "--out", str(tmp_path / "out")])
    assert code == 0
    assert seen["params"] == schema.resolve({"scene": "plate", "n_particles": 50, "seed": 7})
    assert seen["record"] == {"params_file": {"path": str(path), "params": {
        "scene": "tube", "n_particles": 50, "seed": 4}}}


def test_a_missing_file_is_named(tmp_path, monkeypatch, capsys):
    err = refuse(tmp_path, monkeypatch, capsys, tmp_path / "nowhere.toml")
    assert "cannot read parameter file %s: No such file or directory" % (
        tmp_path / "nowhere.toml") in err


def test_an_empty_path_says_what_is_needed(tmp_path, monkeypatch, capsys):
    err = refuse(tmp_path, monkeypatch, capsys, "")
    assert "--params needs the path of a TOML file" in err


def test_a_directory_is_not_a_file(tmp_path, monkeypatch, capsys):
    err = refuse(tmp_path, monkeypatch, capsys, tmp_path)
    assert "cannot read parameter file %s" % tmp_path in err


def test_a_syntax_error_names_its_line(tmp_path, monkeypatch, capsys):
    path = write(tmp_path, 'scene = "plate"\nn_particles 300\n')
    err = refuse(tmp_path, monkeypatch, capsys, path)
    assert "parameter file %s is not valid TOML" % path in err and "line 2" in err


def test_a_name_given_twice_is_a_toml_error(tmp_path, monkeypatch, capsys):
    path = write(tmp_path, "seed = 1\nseed = 2\n")
    err = refuse(tmp_path, monkeypatch, capsys, path)
    assert "parameter file %s is not valid TOML" % path in err and "line 2" in err


def test_text_that_is_not_utf8_is_named(tmp_path, monkeypatch, capsys):
    path = tmp_path / "latin1.toml"
    path.write_bytes('scene = "plate" # \xe9\n'.encode("latin-1"))
    err = refuse(tmp_path, monkeypatch, capsys, path)
    assert "parameter file %s is not UTF-8 text" % path in err


def test_an_unknown_name_points_to_fouling_params(tmp_path, monkeypatch, capsys):
    path = write(tmp_path, "n_partcles = 300\n")
    err = refuse(tmp_path, monkeypatch, capsys, path)
    assert "%s: unknown parameter 'n_partcles' (fouling params lists them all)" % path in err


@pytest.mark.parametrize("text, message", [
    # a wrong type or a value out of range: the schema's own message
    ('n_particles = "many"\n', "n_particles='many': allowed int in [1, 1e+07]"),
    ("n_particles = 1.5\n", "n_particles=1.5: allowed int in [1, 1e+07]"),
    ("d_min = 1979-05-27\n", "d_min=datetime.date(1979, 5, 27): allowed float"),
    ("d_min = 1.0\n", "d_min=1 m: allowed float in [1e-06, 0.001]"),
    ("inlet_speed = inf\n", "inlet_speed=inf: allowed float in (0, 200]"),
    ('scene = "box"\n', "scene='box': allowed one of tube|plate"),
    # a table or an array where a scalar is meant
    ("d_min = [3e-5, 4e-5]\n", "d_min is an array: allowed float in [1e-06, 0.001]"),
    ("[particles]\nd_min = 3e-5\n", "particles is a table: allowed flat name = value pairs, "
                                    "no tables (fouling params lists the names)"),
    ("particles.d_min = 3e-5\n", "particles is a table"),
    ("d_min = {value = 3e-5}\n", "d_min is a table: allowed float in [1e-06, 0.001]"),
])
def test_a_bad_value_is_named_with_what_is_allowed(tmp_path, monkeypatch, capsys, text, message):
    path = write(tmp_path, text)
    err = refuse(tmp_path, monkeypatch, capsys, path)
    assert "%s: %s" % (path, message) in err


def test_cross_parameter_rules_apply_to_the_merged_values(tmp_path, monkeypatch, capsys):
    path = write(tmp_path, "d_min = 5e-5\n")
    err = refuse(tmp_path, monkeypatch, capsys, path, "--set", "d_max=4e-5")
    assert "d_min=5e-05 m > d_max=4e-05 m" in err


def test_the_example_file_is_a_plate_scene_that_passes_the_checks():
    values = schema.load_params_file(str(REPO / "studies" / "example.toml"))
    params = schema.resolve(values)
    stability.check_stability(params)  # raises on a scene the run would refuse
    assert params["scene"] == "plate"


@pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")
def test_a_file_reaches_yade_as_set_values_do(tmp_path, capsys):
    path = write(tmp_path, SHORT_TOML)
    assert schema.load_params_file(str(path)) == SHORT
    assert cli.main(["deposit", "--params", str(path), "--out", str(tmp_path / "file")]) == 0
    assert cli.main(["deposit", "--out", str(tmp_path / "set")]
                    + ["--set=%s=%r" % item for item in SHORT.items()]) == 0
    by_file = json.loads((tmp_path / "file" / "scene.json").read_text())
    by_set = json.loads((tmp_path / "set" / "scene.json").read_text())
    assert by_file["params"] == by_set["params"]
    assert by_file["params_file"] == {"path": str(path), "params": SHORT}
    assert "params_file" not in by_set
    assert ((tmp_path / "file" / "packing.csv").read_bytes()
            == (tmp_path / "set" / "packing.csv").read_bytes())
