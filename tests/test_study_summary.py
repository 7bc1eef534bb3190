"""The study's outputs: summary.csv, statuses, exit code, progress, trend fits and the report."""

import csv
import functools
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats

import study_doubles
from core import schema
from fouling import cli
from studies import runner
from studies.report import by_scene, panel_series, verdict, weighted_slope

TESTS = os.path.dirname(os.path.abspath(__file__))

TABLE = """# two scenes, a restitution sweep with seeds, a failing row and a row stopped at a limit
description  scene    restitution  d_min  d_max  seed  friction
tube_e2_s1   'tube'   0.2          3e-05  6e-05  1     0.4
tube_e2_s2   =        =            =      =      2     =
tube_e5_s1   =        0.5          =      =      1     =
tube_e5_s2   =        =            =      =      2     =
tube_e8_s1   =        0.8          =      =      1     =
tube_e8_s2   =        =            =      =      2     =
tube_fine    =        0.5          2e-05  4e-05  1     =
plate_e2     'plate'  0.2          3e-05  6e-05  1     =
plate_e5     =        0.5          =      =      1     =
plate_e8     =        0.8          =      =      1     =
plate_bad    =        0.5          =      =      2     %r
plate_slow   =        0.5          =      =      3     %r
""" % (study_doubles.FAIL_FRICTION, study_doubles.TIME_LIMIT_FRICTION)
STATUSES = ["ok"] * 10 + ["failed", "incomplete"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A study of TABLE run once with the stand-ins: (out dir, records, progress lines)."""
    tmp = tmp_path_factory.mktemp("study")
    (tmp / "s.table").write_text(TABLE)
    lines = []
    records = runner.run_study(str(tmp / "s.table"), str(tmp / "out"), jobs=2,
                               simulate=study_doubles.simulate, analyze=study_doubles.analyze,
                               log=lines.append)
    return str(tmp / "out"), records, lines


def test_summary_has_one_line_per_row_in_table_order_with_status(study):
    out, records, _ = study
    with open(os.path.join(out, "summary.csv")) as f:
        table = list(csv.DictReader(f))
    assert [r["description"] for r in table] == [line.split()[0] for line in
                                                 TABLE.splitlines()[2:]]
    assert [r["status"] for r in table] == STATUSES
    assert table[0]["scene"] == "tube" and table[0]["restitution"] == "0.2"
    with open(os.path.join(out, "rows", "tube_e2_s1", "analysis.json")) as f:
        analysis = json.load(f)
    assert float(table[0]["porosity"]) == analysis["porosity"]  # repr round-trips exactly
    assert float(table[0]["fd_pore_contour_ci95_lo"]) == analysis["fd_pore_contour"]["ci95"][0]
    assert table[10]["porosity"] == "" and "stand-in failure" in table[10]["message"]
    assert table[11]["porosity"] != "" and table[11]["stop_reason"] == "wall_time"
    # the message names where the row's files are now, not the staging folder they were made in
    assert "files in %s are marked" % os.path.join(out, "rows", "plate_slow") in table[11]["message"]


def test_progress_line_per_finished_row_counts_up_to_the_total(study):
    _, _, lines = study
    assert len(lines) == 12
    counts = [int(re.match(r"\[(\d+)/12\] ", line).group(1)) for line in lines]
    assert counts == list(range(1, 13))
    assert all(re.search(r"; ETA \d+:\d\d:\d\d", line) for line in lines)


def test_progress_line_extrapolates_the_pace_of_this_run():
    result = {"description": "a", "status": "ok", "message": "", "run_time_s": 30.0,
              "cpu_time_s": 12.4}
    # 2 rows done in 60 s, 4 left: 120 s
    assert runner.progress_line(3, 7, result, 60.0, 2) == \
        "[3/7] a: ok in 0:00:30 (cpu 0:00:12); ETA 0:02:00"


def test_report_embeds_only_figures_that_exist_as_png(study):
    out, _, _ = study
    with open(os.path.join(out, "report.html")) as f:
        page = f.read()
    sources = re.findall(r'<img src="([^"]+)"', page)
    assert len(sources) >= 6
    for src in sources:
        assert src.startswith("figures/") and src.endswith(".png")
        with open(os.path.join(out, src), "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(os.path.join(out, "figures"))) == sorted(s[8:] for s in sources)


def test_report_reads_the_stand_ins_built_in_trend_signs(study):
    """The stand-ins make D_pore fall and D_surface rise with porosity, as the claim says."""
    out, _, _ = study
    with open(os.path.join(out, "report.html")) as f:
        page = f.read()
    for dimension in ("pore-contour dimension", "surface-profile dimension"):
        row = re.search(r"<tr><td>tube</td><td>%s</td>.*?</tr>" % dimension, page).group(0)
        assert 'class="confirmed"' in row


def test_panel_series_leaves_out_a_scene_whose_rows_have_no_value():
    # tube rows without a surface-profile dimension (deposits too thin), plate rows with one
    records = [dict(schema.defaults(), scene=scene, restitution=e, porosity=0.4 + e,
                    fd_surface_profile=None if scene == "tube" else 1.2 + e)
               for scene in ("tube", "plate") for e in (0.2, 0.5, 0.8)]
    series = panel_series(by_scene(records), "fd_surface_profile", "restitution")
    assert series == {"plate": ([0.2, 0.5, 0.8], [1.4, 1.7, 2.0])}
    assert panel_series(by_scene(records[:3]), "fd_surface_profile", "restitution") == {}
    assert sorted(panel_series(by_scene(records), "porosity", "restitution")) == ["plate", "tube"]


def test_weighted_slope_matches_numpy_polyfit_with_scaled_covariance():
    rng = np.random.default_rng(3)
    x = np.linspace(0.3, 0.7, 9)
    sigma = rng.uniform(0.01, 0.03, x.size)
    y = 1.7 - 0.6 * x + rng.normal(0, sigma)
    fit = weighted_slope(x, y, sigma)
    coef, cov = np.polyfit(x, y, 1, w=1 / sigma, cov=True)
    half = stats.t.ppf(0.975, x.size - 2) * np.sqrt(cov[0, 0])
    # two implementations of the same closed form: equal to rounding
    assert fit["slope"] == pytest.approx(coef[0], rel=1e-10)
    assert fit["ci95"] == pytest.approx([coef[0] - half, coef[0] + half], rel=1e-9)


def test_weighted_slope_of_points_on_a_line_is_exact_with_a_zero_width_interval():
    fit = weighted_slope([0.25, 0.5, 0.75], [1.5, 1.25, 1.0], [0.01, 0.02, 0.04])
    assert fit["slope"] == -1.0 and fit["ci95"] == [-1.0, -1.0]


@pytest.mark.parametrize("x, message", [([0.5, 0.6], "at least 3 rows"),
                                        ([0.5, 0.5, 0.5], "same porosity")])
def test_weighted_slope_refuses_what_has_no_slope(x, message):
    with pytest.raises(ValueError, match=message):
        weighted_slope(x, [1.0] * len(x), [0.1] * len(x))


@pytest.mark.parametrize("ci, sign, expected", [
    ([-0.3, -0.1], -1, "confirmed"), ([-0.3, -0.1], +1, "contradicted"),
    ([0.1, 0.3], +1, "confirmed"), ([-0.1, 0.2], -1, "not resolved"),
    ([0.0, 0.2], +1, "not resolved")])
def test_verdict_is_where_the_slope_interval_lies(ci, sign, expected):
    assert verdict({"ci95": ci}, sign) == expected


@pytest.fixture
def stand_in_cli(monkeypatch):
    monkeypatch.setattr(runner, "run_study", functools.partial(
        runner.run_study, simulate=study_doubles.simulate, analyze=study_doubles.analyze))


@pytest.mark.parametrize("friction, code", [(0.4, 0), (study_doubles.FAIL_FRICTION, 1),
                                            (study_doubles.TIME_LIMIT_FRICTION, 1)])
def test_study_command_exit_code_says_whether_every_row_succeeded(tmp_path, capsys,
                                                                  stand_in_cli, friction, code):
    (tmp_path / "t.table").write_text("description seed friction\na 1 0.4\nb 2 %r\n" % friction)
    out = tmp_path / "o"
    assert cli.main(["study", str(tmp_path / "t.table"), "--out", str(out), "-j", "1"]) == code
    printed = capsys.readouterr().out
    assert "report: %s" % (out / "report.html") in printed.splitlines()[-1]
    assert (out / "report.html").is_file()


def test_study_command_default_out_is_runs_slash_table_stem(tmp_path, monkeypatch, stand_in_cli,
                                                           capsys):
    (tmp_path / "my-sweep.table").write_text("description seed\na 1\n")
    monkeypatch.chdir(tmp_path)
    assert cli.main(["study", "my-sweep.table", "-j", "1"]) == 0
    assert (tmp_path / "runs" / "my-sweep" / "rows" / "a" / "analysis.json").is_file()


@pytest.mark.parametrize("args, message", [
    (["--scheduler", "tcp://127.0.0.1:1"], "--scheduler applies to --backend dask only"),
    (["--backend", "dask"], "--backend dask needs --scheduler ADDRESS"),
    (["--backend", "dask", "--scheduler", "tcp://x:1", "-j", "2"], "--jobs applies to --backend "
                                                                   "local"),
    (["-j", "0"], "--jobs 0: allowed an integer >= 1"),
])
def test_study_command_refuses_bad_options_in_one_line(tmp_path, capsys, args, message):
    (tmp_path / "t.table").write_text("description seed\na 1\n")
    out = tmp_path / "o"
    assert cli.main(["study", str(tmp_path / "t.table"), "--out", str(out)] + args) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_bad_table_exits_2_before_creating_the_study_directory(tmp_path, capsys):
    (tmp_path / "t.table").write_text("description seed colour\na 1 'red'\n")
    out = tmp_path / "o"
    assert cli.main(["study", str(tmp_path / "t.table"), "--out", str(out)]) == 2
    assert "unknown column colour" in capsys.readouterr().err
    assert not out.exists()


BLOCK_DASK = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('dask', 'distributed'):
            raise ImportError('dask is blocked in this test')
sys.meta_path.insert(0, Block())
sys.path.insert(0, %r)
import study_doubles
from studies.runner import run_study
records = run_study(sys.argv[1], sys.argv[2], jobs=2, simulate=study_doubles.simulate,
                    analyze=study_doubles.analyze, report=False)
assert [r['status'] for r in records] == ['ok', 'ok'], records
assert not any(m.split('.')[0] in ('dask', 'distributed') for m in sys.modules)
print('LOCAL-OK')
""" % TESTS


def test_local_backend_runs_without_dask_importable(tmp_path):
    (tmp_path / "t.table").write_text("description seed\na 1\nb 2\n")
    done = subprocess.run([sys.executable, "-c", BLOCK_DASK, str(tmp_path / "t.table"),
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert "LOCAL-OK" in done.stdout, done.stderr


def test_study_with_the_real_analysis_summarises_each_rows_analysis_json(tmp_path):
    """Ballistic deposits (no YADE) through analysis.analyze: the summary quotes analysis.json."""
    (tmp_path / "p.table").write_text(
        "description scene   n_particles section_length plate_width seed\n"
        "p1          'plate' 400         6e-4           6e-4        1\n"
        "p2          =       =           =              =           2\n")
    out = tmp_path / "out"
    records = runner.run_study(str(tmp_path / "p.table"), str(out), jobs=2,
                               simulate=study_doubles.ballistic_simulate, log=lambda line: None)
    assert [r["status"] for r in records] == ["ok", "ok"]
    with open(out / "summary.csv") as f:
        table = list(csv.DictReader(f))
    for row in table:
        with open(out / "rows" / row["description"] / "analysis.json") as f:
            analysis = json.load(f)
        assert float(row["porosity"]) == analysis["porosity"]
        # an empty cell where the analysis reports no dimension (and says why in the note)
        assert (float(row["fd_pore_contour"]) if row["fd_pore_contour"] else None) == \
            analysis["fd_pore_contour"]["dimension"]
        assert row["fd_pore_contour_note"] == (analysis["fd_pore_contour"]["note"] or "")
        assert float(row["coordination_number"]) == analysis["coordination_number"]
        assert analysis["run_dir"] == str(out / "rows" / row["description"])
    figures = os.listdir(out / "figures")
    assert "deposit_3d_p1.png" in figures and "p1__section.png" in figures
