"""The analysis pipeline (analyze_run) and the `fouling analyze` / `fouling slice` commands."""

import json
import math
import os

import numpy as np
import pytest

from analysis.analyze import analyze_run, plane_positions
from analysis.packing import Packing, ballistic_deposit, write_csv
from fouling.cli import main
from test_porosity import A, sc_bulk_tolerance, sc_on_plate

PLATE = {"type": "plate", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
         "x_range": [0.0, 6e-4], "y_range": [-4e-4, 4e-4]}
TUBE = {"type": "tube", "axis_point": [0.0, 0.0, 0.0], "axis_dir": [1.0, 0.0, 0.0],
        "radius": 5e-4, "x_range": [0.0, 6e-4]}


def make_run(directory, packing, target, params=None):
    os.makedirs(directory, exist_ok=True)
    write_csv(os.path.join(directory, "packing.csv"), packing)
    with open(os.path.join(directory, "scene.json"), "w") as fh:
        json.dump({"params": params or {}, "target": target}, fh)
    return str(directory)


@pytest.fixture(scope="module", params=["plate", "tube"])
def deposit_run(request, tmp_path_factory):
    target = PLATE if request.param == "plate" else TUBE
    packing = ballistic_deposit(1500, (1e-5, 2e-5), target, seed=7)
    run = make_run(tmp_path_factory.mktemp(request.param), packing, target,
                   {"scene": request.param})
    return run, analyze_run(run)


def _check_fit(fit):
    """A dimension is a number in [0, 3] with its interval, or None with the reason."""
    if fit["dimension"] is None:
        assert fit["note"]
    else:
        assert 0.0 < fit["dimension"] < 3.0
        assert fit["ci95"][0] <= fit["dimension"] <= fit["ci95"][1]
        assert math.isfinite(fit["ci95"][0]) and math.isfinite(fit["ci95"][1])


def test_analysis_json_is_what_analyze_run_returns(deposit_run):
    run, result = deposit_run
    with open(os.path.join(run, "analysis.json")) as fh:
        assert json.load(fh) == json.loads(json.dumps(result))
    leftovers = [name for name in os.listdir(run) if ".tmp" in name]
    assert leftovers == []


def test_analysis_reports_every_quantity(deposit_run):
    _, result = deposit_run
    assert 0.0 < result["porosity"] < 1.0 and 0.0 < result["bulk_porosity"] < 1.0
    assert len(result["porosity_per_plane"]) == len(result["analysed"]["planes_x_m"]) == 5
    for key in ("fd_pore_contour", "fd_surface_profile", "fd_surface_profile_higuchi"):
        _check_fit(result[key])
        assert len(result[key]["per_plane"]) == 5
    assert result["fd_pore_contour"]["dimension"] is not None   # a ballistic deposit has pores
    for key in ("specific_surface_per_m", "specific_surface_intercept_per_m",
                "mean_solid_chord_m", "mean_pore_chord_m"):
        assert result[key] > 0.0
    # Solid chords of spheres of radii 10-20 um: between 0 and the largest diameter.
    assert result["mean_solid_chord_m"] < 4e-5
    # The two estimators of S_V measure the same surface. Intercepts come out lower: disks of
    # touching spheres that come within a pixel merge, and the boundary between them is lost
    # (measured: 1-2 % lower here), besides the +-1 line per disk of the row count.
    ratio = result["specific_surface_intercept_per_m"] / result["specific_surface_per_m"]
    assert 0.95 < ratio <= 1.01
    assert result["contiguity"] == pytest.approx(0.0, abs=1e-3)   # spheres only touch
    # Ballistic spheres stick at their first contact: about one contact each, both ends counted.
    assert 1.0 < result["coordination_number"] < 3.0
    prof = result["porosity_vs_distance"]
    assert all(0.0 <= p <= 1.0 for p in prof["porosity"])
    assert prof["distance_m"] == sorted(prof["distance_m"])


def test_figures_are_written(deposit_run):
    run, result = deposit_run
    assert "section.png" in result["figures"] and "surface_profile.png" in result["figures"]
    for name in result["figures"]:
        with open(os.path.join(run, name), "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_lattice_on_a_plate_bulk_porosity_and_coordination(tmp_path):
    layers = 3
    # Shifted a tenth of a cell so that no analysis plane passes through touching points only.
    packing, target, exact = sc_on_plate(layers, x_shift_m=0.1 * A)
    px = A / 64
    result = analyze_run(make_run(tmp_path, packing, target), px_m=px, figures=False)
    bulk = result["analysed"]
    slab = (bulk["bulk_sections_x_m"][1] - bulk["bulk_sections_x_m"][0])
    assert abs(result["bulk_porosity"] - exact) <= sc_bulk_tolerance(layers, bulk["bulk_px_m"],
                                                                     slab, exact)
    # Counted columns are a cell inside the lattice: 4 side neighbours, 1 (bottom, top) or
    # 2 (middle) vertical ones: (5 + 6 + 5) / 3 contacts on average.
    assert result["coordination_number"] == pytest.approx(16 / 3, rel=1e-15)
    assert result["figures"] == []
    assert sorted(os.listdir(tmp_path)) == ["analysis.json", "packing.csv", "scene.json"]
    for key in ("fd_pore_contour", "fd_surface_profile", "fd_surface_profile_higuchi"):
        _check_fit(result[key])


def test_tilted_plate_gives_the_same_analysis(tmp_path):
    # The deposit and its plate rotated 30 degrees about x (as the deposit script tilts a plate
    # against an inclined flow): the sections are the same, only their pixel grids differ.
    packing = ballistic_deposit(1500, (1e-5, 2e-5), PLATE, seed=7)
    a = math.radians(30.0)
    rot = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    tilted = {"type": "plate", "point": [3e-4, 0.0, 0.0], "normal": list(rot @ [0, 0, 1.0]),
              "in_plane_axes": [[1.0, 0, 0], list(rot @ [0, 1.0, 0])],
              "x_range": PLATE["x_range"], "y_range": PLATE["y_range"]}
    flat = analyze_run(make_run(tmp_path / "flat", packing, dict(PLATE, point=[3e-4, 0, 0])),
                       figures=False)
    turned = analyze_run(make_run(tmp_path / "tilted", Packing(
        packing.ids, packing.centres_m @ rot.T, packing.radii_m), tilted), figures=False)
    assert turned["analysed"]["lateral_range_m"] == pytest.approx(
        flat["analysed"]["lateral_range_m"], rel=1e-12)
    # Exact quantities agree to rounding: contacts, and the profile computed from the disks.
    assert turned["coordination_number"] == flat["coordination_number"]
    for key in ("fd_surface_profile", "fd_surface_profile_higuchi"):
        assert turned[key]["dimension"] == pytest.approx(flat[key]["dimension"], rel=1e-9)
    # Area-based ones differ by pixel errors: a few pixels' band round each disk of r/px ~ 7-13,
    # about 1 % of an area fraction by the lattice sections' bound (measured here: 0.4-0.8 %).
    for key in ("porosity", "bulk_porosity", "specific_surface_per_m",
                "specific_surface_intercept_per_m", "mean_solid_chord_m"):
        assert turned[key] == pytest.approx(flat[key], rel=0.02)


def _bad_runs(tmp_path):
    good = ballistic_deposit(200, (1e-5, 2e-5), PLATE, seed=1)
    runs = {}
    runs["empty"] = str(tmp_path / "empty")
    os.makedirs(runs["empty"])
    runs["no scene"] = make_run(tmp_path / "noscene", good, PLATE)
    os.remove(os.path.join(runs["no scene"], "scene.json"))
    runs["no target"] = make_run(tmp_path / "notarget", good, PLATE)
    with open(os.path.join(runs["no target"], "scene.json"), "w") as fh:
        json.dump({"params": {}}, fh)
    runs["bad json"] = make_run(tmp_path / "badjson", good, PLATE)
    with open(os.path.join(runs["bad json"], "scene.json"), "w") as fh:
        fh.write('{"target": {\n  "type": "plate",,\n}')
    runs["target without radius"] = make_run(tmp_path / "noradius", good,
                                             {k: v for k, v in TUBE.items() if k != "radius"})
    runs["nan"] = make_run(tmp_path / "nan", good, PLATE)
    path = os.path.join(runs["nan"], "packing.csv")
    lines = open(path).read().splitlines()
    lines[5] = lines[5].replace(lines[5].split(",")[2], "nan")
    open(path, "w").write("\n".join(lines) + "\n")
    runs["negative radius"] = make_run(tmp_path / "negr", good, PLATE)
    path = os.path.join(runs["negative radius"], "packing.csv")
    lines = open(path).read().splitlines()
    fields = lines[9].split(",")
    lines[9] = ",".join(fields[:4] + ["-1e-5"])
    open(path, "w").write("\n".join(lines) + "\n")
    runs["missing column"] = make_run(tmp_path / "nocol", good, PLATE)
    path = os.path.join(runs["missing column"], "packing.csv")
    lines = open(path).read().splitlines()
    open(path, "w").write("\n".join([lines[0].replace(",r", ",radius")] + lines[1:]) + "\n")
    runs["not a directory"] = str(tmp_path / "nothing")
    return runs


BAD = {"empty": "packing.csv: missing", "no scene": "scene.json: missing",
       "no target": "no 'target' key", "bad json": "scene.json line 2: not valid JSON",
       "target without radius": "lacks radius", "nan": "packing.csv line 6: y=nan",
       "negative radius": "packing.csv line 10: radius r=-1e-5",
       "missing column": "lacks column(s) r", "not a directory": "not a directory"}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_run_is_refused_in_one_line_with_nothing_written(tmp_path, capsys, case):
    run = _bad_runs(tmp_path)[case]
    before = sorted(os.listdir(run)) if os.path.isdir(run) else None
    code = main(["analyze", run])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and BAD[case] in err
    assert "Traceback" not in err
    if before is not None:
        assert sorted(os.listdir(run)) == before


def test_analyze_command_writes_and_prints_the_analysis(tmp_path, capsys):
    run = make_run(tmp_path, ballistic_deposit(400, (1e-5, 2e-5), PLATE, seed=3), PLATE)
    assert main(["analyze", run, "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    with open(os.path.join(run, "analysis.json")) as fh:
        assert printed == json.load(fh)
    assert main(["analyze", run]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].startswith("porosity %.4f" % printed["porosity"])
    assert "analysis.json" in lines[-1]


def test_slice_command_json_and_png(tmp_path, capsys):
    packing, _, _ = sc_on_plate(2)
    run = make_run(tmp_path, packing, PLATE)
    out = str(tmp_path / "cut.png")
    # z = a/2 through the bottom layer's centres, over whole cells: pi/4 solid.
    window = "%r,%r,%r,%r" % (A, 5 * A, -3 * A, 1 * A)
    assert main(["slice", os.path.join(run, "packing.csv"), "--plane", "z=%r" % (A / 2),
                 "--window", window, "--px", repr(A / 100), "--out", out, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["shape"] == [400, 400] and result["px"] == A / 100
    assert result["solid_fraction"] + result["pore_fraction"] == pytest.approx(1.0, rel=1e-15)
    # Pixel bound: 16 disks, band 4 pi r px / sqrt 2 each, over the window's area.
    bound = 16 * 4 * math.pi * (A / 2) * (A / 100) / math.sqrt(2) / (4 * A) ** 2
    assert abs(result["solid_fraction"] - math.pi / 4) <= bound
    with open(out, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    assert sorted(os.listdir(tmp_path)) == ["cut.png", "packing.csv", "scene.json"]


@pytest.mark.parametrize("args, words", [
    (["--plane", "z=1"], "misses the packing"),
    (["--plane", "q=1"], "AXIS=VALUE"),
    (["--plane", "z=5e-5", "--window", "1,2,3"], "four numbers"),
    (["--plane", "z=5e-5", "--px", "0"], "must be a finite number > 0"),
    (["--plane", "z=5e-5", "--out", "x.jpg"], "ending in .png"),
])
def test_slice_command_refuses_bad_arguments(tmp_path, capsys, args, words):
    packing, _, _ = sc_on_plate(2)
    run = make_run(tmp_path, packing, PLATE)
    assert main(["slice", os.path.join(run, "packing.csv")] + args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err
    assert sorted(os.listdir(tmp_path)) == ["packing.csv", "scene.json"]


def _cluster(x_lo, x_hi, seed=5):
    """A ballistic deposit on the part x in [x_lo, x_hi] of PLATE."""
    return ballistic_deposit(300, (1e-5, 2e-5), dict(PLATE, x_range=[x_lo, x_hi]), seed=seed)


def test_planes_without_deposit_are_skipped_and_listed(tmp_path):
    # Deposit only over x in [1e-4, 2.5e-4] of a plate 6e-4 long: the planes spread over the
    # middle of the plate cut it near their low end only.
    packing = _cluster(1e-4, 2.5e-4)
    result = analyze_run(make_run(tmp_path, packing, PLATE), figures=False)
    all_x, _ = plane_positions(PLATE["x_range"], 2 * packing.radii_m.max(), 5)
    reach = [packing.centres_m[:, 0].min() - 2e-5, packing.centres_m[:, 0].max() + 2e-5]
    cut = [x for x in all_x if reach[0] < x < reach[1]]
    assert 0 < len(cut) < 5
    assert result["analysed"]["planes_x_m"] == pytest.approx(cut, rel=1e-15)
    skipped = result["analysed"]["planes_skipped"]
    assert [s["x_m"] for s in skipped] == pytest.approx([x for x in all_x if x not in cut])
    assert {s["reason"] for s in skipped} == {"cuts no sphere"}
    assert len(result["porosity_per_plane"]) == len(cut)


def test_no_plane_with_deposit_is_refused(tmp_path, capsys):
    run = make_run(tmp_path, _cluster(0.0, 1e-4), PLATE)
    assert main(["analyze", run]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none of the 5 planes" in err and "packing.csv" in err
    assert sorted(os.listdir(run)) == ["packing.csv", "scene.json"]


def test_no_pores_is_reported_not_a_number(tmp_path):
    # Heavily overlapping spheres on a plate fill their region: no pores in any section.
    grid = np.stack(np.meshgrid(np.arange(0, 6e-4, 1e-5), np.arange(-4e-4, 4e-4, 1e-5),
                                indexing="ij"), -1).reshape(-1, 2)
    centres = np.column_stack([grid, np.full(len(grid), 1e-5)])
    packing = Packing(np.arange(len(grid)), centres, np.full(len(grid), 1.2e-5))
    result = analyze_run(make_run(tmp_path, packing, PLATE), px_m=2e-6, figures=False)
    assert result["fd_pore_contour"]["dimension"] is None
    assert "no pores" in result["fd_pore_contour"]["note"]
    assert result["porosity"] == 0.0
    json.dumps(result, allow_nan=False)
