"""What the CLI may delete, where its messages point, and its manners at the edges.

``--force`` replaces only a deposit folder the project wrote, never the working directory, a
parent of it or the home directory, and refuses before anything runs; messages name paths as
the user typed them; ``--version``; a closed output pipe; a repeated ``--set``; exit codes in
the help; where yade-batch's logs go. One real deposit (two particles, seconds) checks the last
progress line and that a real deposit folder is recognised; every other test runs no YADE.
"""

import importlib.metadata
import json
import os
import re
import subprocess
import sys
import tomllib

import pytest

import fouling
from core import schema
from core.errors import UserError
from fouling import cli
from fouling.commands import contact
from core.rundeposit import check_out_dir, deposit_folder_fault, run_deposit

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TINY = ["--scene", "plate", "--set", "n_particles=2"]


def make_deposit(path, **extra_files):
    """A folder shaped as a finished deposit writes it (contents need not be a real run's)."""
    path.mkdir()
    (path / "scene.json").write_text(json.dumps({"complete": True, "stop_reason": "rest",
                                                 "params": {"n_particles": 2},
                                                 "yade_version": "2023.02a"}))
    for name in ("packing.csv", "deposit.vtk", "target.vtk", "yade.log"):
        (path / name).write_text("x\n")
    for name, text in extra_files.items():
        (path / name).write_text(text)
    return path


def make_failed_run(path):
    """A folder shaped as a run stopped by a stability check keeps it: no packing.csv."""
    path.mkdir()
    (path / "scene.json").write_text(json.dumps({
        "complete": False, "stop_reason": "unstable",
        "unstable": {"reason": "1 particle(s) passed through the target wall", "ids": [7]}}))
    (path / "last_state.csv").write_text("id,x,y,z,r,vx,vy,vz\n")
    (path / "yade.log").write_text("x\n")
    return path


def snapshot(path):
    """Every file under ``path`` with its content: what a refusal must leave as it was."""
    return {os.path.relpath(os.path.join(d, f), path): open(os.path.join(d, f), "rb").read()
            for d, _, files in os.walk(path) for f in files}


def refusal(out, force=True):
    """The one-line message check_out_dir refuses ``out`` with."""
    with pytest.raises(UserError) as info:
        check_out_dir(out, force)
    message = str(info.value)
    assert "\n" not in message and info.value.exit_code == 2
    return message


@pytest.fixture
def fake_yade(tmp_path, monkeypatch):
    """A `yade` first on PATH that only leaves a mark: its path, which exists once it ran."""
    bin_dir = tmp_path / "fake-bin"
    bin_dir.mkdir()
    mark = tmp_path / "yade-ran"
    script = bin_dir / "yade"
    script.write_text("#!/bin/sh\ntouch '%s'\nexit 1\n" % mark)
    script.chmod(0o755)
    monkeypatch.setenv("PATH", "%s%s%s" % (bin_dir, os.pathsep, os.environ["PATH"]))
    return mark


# --- what --force may replace ---------------------------------------------------------------

@pytest.mark.parametrize("extra", [{}, {"analysis.json": "{}", "section.png": "png",
                                        "porosity_vs_distance.png": "png",
                                        "last_state.csv": "id\n"}])
def test_force_accepts_a_deposit_folder_analysed_or_not(tmp_path, monkeypatch, extra):
    monkeypatch.chdir(tmp_path)
    make_deposit(tmp_path / "run1", **extra)
    check_out_dir("run1", force=True)
    assert deposit_folder_fault("run1") is None


def test_force_accepts_the_folder_of_a_run_a_stability_check_stopped(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    make_failed_run(tmp_path / "failed")
    check_out_dir("failed", force=True)


def test_force_refuses_a_folder_of_the_users_and_names_it_as_typed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "thesis").mkdir()
    (tmp_path / "thesis" / "ch1.tex").write_text("chapter one")
    message = refusal("thesis")
    assert message.startswith("output directory thesis is not a deposit folder (it holds ch1.tex)")
    assert message.endswith(": --force replaces only a deposit folder this project wrote: a "
                            "deposit's scene.json beside its packing, VTK, log and analysis "
                            "files")
    assert snapshot(tmp_path / "thesis") == {"ch1.tex": b"chapter one"}


def _extra_file(path):
    (path / "notes.txt").write_text("mine")


def _figure_folder(path):
    (path / "section.png").mkdir()
    (path / "section.png" / "mine.txt").write_text("mine")


def _scene(text):
    def edit(path):
        (path / "scene.json").write_text(text)
    return edit


def _no_scene(path):
    (path / "scene.json").unlink()


def _failed_with_packing(path):
    _scene(json.dumps({"complete": False, "stop_reason": "unstable", "unstable": {}}))(path)


@pytest.mark.parametrize("spoil, fault", [
    (_extra_file, "it holds notes.txt"),
    (_figure_folder, "its section.png is a directory"),
    (_no_scene, "it has no scene.json"),
    (_scene("{not json"), "its scene.json is not JSON"),
    (_scene("[1, 2]"), "its scene.json is not a JSON object"),
    (_scene('{"params": {}}'), "its scene.json is not a deposit's"),
    (_scene('{"yade_version": "x", "params": 3}'), "its scene.json is not a deposit's"),
    # a failed run's scene.json says so, and such a run wrote no packing.csv
    (_failed_with_packing, "its scene.json is not a deposit's"),
])
def test_force_refuses_what_is_not_exactly_a_deposit_folder(tmp_path, monkeypatch, spoil, fault):
    monkeypatch.chdir(tmp_path)
    spoil(make_deposit(tmp_path / "run1"))
    before = snapshot(tmp_path / "run1")
    assert deposit_folder_fault("run1") == fault
    assert refusal("run1").startswith("output directory run1 is not a deposit folder (%s)"
                                      % fault)
    assert snapshot(tmp_path / "run1") == before


def test_force_never_replaces_the_working_directory_even_a_deposit(tmp_path, monkeypatch):
    make_deposit(tmp_path / "run1")
    monkeypatch.chdir(tmp_path / "run1")
    for typed in (".", os.path.join("..", "run1"), str(tmp_path / "run1")):
        assert refusal(typed).startswith("output directory %s is the working directory, which "
                                         "no run replaces" % typed)


def test_force_never_replaces_a_parent_of_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "a" / "b").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "a" / "b")
    for typed in ("..", os.path.join("..", ".."), "/"):
        assert refusal(typed).startswith("output directory %s is a parent of the working "
                                         "directory, which no run replaces" % typed)


def test_force_never_replaces_the_home_directory_even_a_deposit(tmp_path, monkeypatch):
    home = make_deposit(tmp_path / "home")
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(tmp_path)
    for typed in ("home", os.path.expanduser("~")):
        assert refusal(typed).startswith("output directory %s is the home directory, which no "
                                         "run replaces" % typed)


def test_force_does_not_follow_a_symbolic_link(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    make_deposit(tmp_path / "run1")
    os.symlink("run1", "link")
    for typed in ("link", "link/"):
        assert refusal(typed).startswith("output %s exists and is not a directory" % typed)


def test_without_force_a_non_empty_folder_is_refused_even_a_deposit(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    make_deposit(tmp_path / "run1")
    assert refusal("run1", force=False).startswith(
        "output directory run1 exists and is not empty")


def test_an_empty_out_is_an_error_not_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert refusal("", force=False).startswith('--out "":')


def test_deposit_force_on_the_users_folder_is_refused_before_yade_starts(tmp_path, fake_yade):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "ch1.tex").write_text("chapter one")
    proc = subprocess.run([sys.executable, "-m", "fouling.cli", "deposit", *TINY, "--out", ".",
                           "--force"], cwd=thesis, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "fouling deposit: error: output directory . is the working directory, which no run "
        "replaces (--force replaces only a deposit folder this project wrote")
    assert snapshot(thesis) == {"ch1.tex": b"chapter one"}
    # nothing started: no YADE, no temporary folder beside the output
    assert not fake_yade.exists()
    assert sorted(os.listdir(tmp_path)) == ["fake-bin", "thesis"]


# --- paths in messages ----------------------------------------------------------------------

def test_an_uncreatable_out_is_named_as_typed_not_its_temporary(capsys, fake_yade):
    assert cli.main(["deposit", *TINY, "--out", "/proc/x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fouling deposit: error: cannot create output directory /proc/x:")
    assert ".deposit-" not in err and not fake_yade.exists()


@pytest.fixture(scope="module")
def real_deposit(tmp_path_factory):
    """A real two-particle plate deposit into ``runs/dep`` typed relative to its folder:
    (folder it was run from, progress lines)."""
    here = tmp_path_factory.mktemp("real")
    lines = []
    cwd = os.getcwd()
    os.chdir(here)
    try:
        run_deposit(schema.resolve({"scene": "plate", "n_particles": 2}), "runs/dep",
                    progress=lines.append)
    finally:
        os.chdir(cwd)
    return here, lines


def test_the_last_progress_line_names_the_output_as_typed(real_deposit):
    _, lines = real_deposit
    assert lines[-1].startswith("[deposit] stop: rest;")
    assert lines[-1].endswith("wrote runs/dep")
    assert not any(".deposit-" in line for line in lines)


def test_force_recognises_a_real_deposit_folder(real_deposit, monkeypatch):
    here, _ = real_deposit
    monkeypatch.chdir(here)
    assert deposit_folder_fault("runs/dep") is None


# --- --version, a closed pipe, a repeated --set, exit codes ----------------------------------

def test_version_is_the_packages_one_version():
    proc = subprocess.run([sys.executable, "-m", "fouling.cli", "--version"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout == "fouling %s\n" % fouling.__version__
    # one place: pyproject.toml reads it from the package, the installed metadata agrees
    with open(os.path.join(REPO, "pyproject.toml"), "rb") as f:
        project = tomllib.load(f)
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "fouling.__version__"}
    assert importlib.metadata.version("fouling") == fouling.__version__


@pytest.mark.parametrize("argv", [["params"], ["params", "--json"], ["--version"], ["--help"]])
def test_a_closed_output_pipe_ends_the_command_quietly(argv):
    # The read end is closed before the command starts, so its first write meets a closed
    # pipe, as `fouling params | head -3` does once head has exited.
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run([sys.executable, "-m", "fouling.cli", *argv], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(write_end)
    assert (proc.returncode, proc.stderr) == (cli.EXIT_PIPE_CLOSED, "")


def test_a_repeated_set_is_refused_not_the_last_kept(tmp_path, capsys, fake_yade):
    out = tmp_path / "run"
    assert cli.main(["deposit", "--scene", "plate", "--set", "n_particles=5", "--set", "seed=1",
                     "--set", "n_particles=6", "--out", str(out)]) == 2
    assert capsys.readouterr().err == (
        "fouling deposit: error: n_particles is set twice (5 and 6): set each parameter once\n")
    assert not out.exists() and not fake_yade.exists()


def test_every_command_with_set_refuses_a_repeat():
    with pytest.raises(schema.ParamError, match="^speed is set twice"):
        contact.parse_sets(["speed=2", "speed=3"], "sphere-wall")
    assert schema.parse_assignments(["seed=1", "n_particles=5"]) == {"seed": 1, "n_particles": 5}


def _listed_codes(help_text):
    """The exit codes an 'exit codes: ...' paragraph of a help lists."""
    paragraph = " ".join(help_text.split("exit codes:", 1)[1].split())
    return {int(code) for code in re.findall(r"(?:^|; )(\d+) ", paragraph)}


def test_exit_codes_are_listed_in_the_main_help_and_each_commands():
    parser = cli.build_parser()
    assert _listed_codes(parser.format_help()) == set(cli.EXIT_CODES)
    commands = parser._subparsers._group_actions[0].choices
    common = {0, 2, cli.EXIT_INTERNAL, cli.EXIT_INTERRUPTED, cli.EXIT_PIPE_CLOSED}
    expected = {"params": common, "deposit": common | {1, 3}, "study": common | {1},
                "slice": common, "analyze": common, "fd": common, "contact": common | {1},
                "validate": common | {1}}
    assert {name: _listed_codes(p.format_help()) for name, p in commands.items()} == expected
    assert "1 YADE failed or the run became numerically unstable" in " ".join(
        commands["deposit"].format_help().split())


# --- yade-batch's logs ------------------------------------------------------------------------

def test_yade_batch_logs_go_to_runs_in_the_docs_and_are_ignored_beside_the_script():
    for doc in ("README.md", os.path.join("docs", "study.md")):
        with open(os.path.join(REPO, doc)) as f:
            commands = [ln for ln in f if re.search(r"(^|&& )yade-batch ", ln.strip())]
        assert commands and all(re.search(r"--log '?runs/", ln) for ln in commands), doc
    if subprocess.run(["git", "-C", REPO, "rev-parse"], capture_output=True).returncode:
        pytest.skip("not a git checkout")
    # yade-batch's default log name: the script's path, the row's description, .log
    proc = subprocess.run(["git", "-C", REPO, "check-ignore", "-q",
                           "yade_scripts/deposit.py.tube_gam03.log"])
    assert proc.returncode == 0


@pytest.mark.parametrize("out, message", [
    ("", '--out "": give a directory for the report'),
    ("/proc/x", "cannot create output directory /proc/x: No such file or directory"),
])
def test_validate_refuses_an_unusable_out_before_running_the_suite(out, message, capsys,
                                                                   monkeypatch):
    from validation import contact_suite

    def suite_must_not_run(*args, **kwargs):
        raise AssertionError("the suite ran before --out was checked")
    monkeypatch.setattr(contact_suite, "run_suite", suite_must_not_run)
    assert cli.main(["validate", "contact", "--out", out, "--quiet"]) == 2
    assert capsys.readouterr().err == "fouling validate: error: %s\n" % message
