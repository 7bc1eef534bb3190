"""``fouling fd``: images and profiles in, D out; bad input refused in one line, exit code 2."""

import json

import cv2
import numpy as np
import pytest

from fouling.cli import main
from validation import fractals


@pytest.fixture
def carpet_png(tmp_path):
    path = tmp_path / "carpet.png"
    cv2.imwrite(str(path), fractals.sierpinski_carpet(6).astype(np.uint8) * 255)
    return path


@pytest.fixture
def profile_csv(tmp_path):
    path = tmp_path / "profile.csv"
    h = fractals.fbm(2048, 1.5, np.random.default_rng(0))
    rows = "\n".join("%d,%.17g" % (i, v) for i, v in enumerate(h))
    path.write_text("x,h\n" + rows + "\n")
    return path


def test_set_json_has_the_fit(carpet_png, capsys):
    assert main(["fd", str(carpet_png), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"dimension", "ci95", "r2", "sizes", "counts", "fit_range", "offset_sd"}
    assert out["ci95"][0] < out["dimension"] < out["ci95"][1]
    assert len(out["sizes"]) == len(out["counts"])
    assert abs(out["dimension"] - fractals.DIM_CARPET) < 0.07  # 729 px: see test_boxcount


def test_set_text_is_a_short_summary(carpet_png, capsys):
    assert main(["fd", str(carpet_png)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("D = 1.")
    assert len(out.splitlines()) <= 5


def test_contour_of_a_disk_is_one(tmp_path, capsys):
    path = tmp_path / "disk.png"
    disk = fractals.fill_polygon((512, 512), fractals.to_pixels(
        fractals.circle_vertices(4096), 512, 450))
    cv2.imwrite(str(path), disk.astype(np.uint8))  # any one nonzero value is the set
    assert main(["fd", str(path), "--of", "contour", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["dimension"] == pytest.approx(1.0, abs=0.02)


@pytest.mark.parametrize("method", ["boxcount", "higuchi"])
def test_profile_csv(profile_csv, method, capsys):
    assert main(["fd", str(profile_csv), "--of", "profile", "--method", method, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 1.3 < out["dimension"] < 1.6


def _write(tmp_path, name, image):
    path = tmp_path / name
    cv2.imwrite(str(path), image)
    return path


@pytest.mark.parametrize("make, message", [
    (lambda p: _write(p, "rgb.png", np.dstack([fractals.sierpinski_carpet(5)] * 3)
                      .astype(np.uint8) * 255), "3-channel"),
    (lambda p: _write(p, "grey.png", (np.arange(128 * 128) % 256).astype(np.uint8)
                      .reshape(128, 128)), "not binary"),
    (lambda p: _write(p, "empty.png", np.zeros((128, 128), np.uint8)), "single phase"),
    (lambda p: _write(p, "full.png", np.full((128, 128), 255, np.uint8)), "single phase"),
    (lambda p: _write(p, "tiny.png", np.pad(np.full((20, 20), 255, np.uint8), 4)),
     "too small"),
    (lambda p: p / "missing.png", "no such file"),
    (lambda p: _write(p, "carpet.png", fractals.sierpinski_carpet(5).astype(np.uint8)),
     "--method applies"),
])
def test_bad_images_exit_2_with_one_line(tmp_path, make, message, capsys):
    path = make(tmp_path)
    extra = ["--method", "higuchi"] if message == "--method applies" else []
    assert main(["fd", str(path)] + extra) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("text, message", [
    ("x,h\n" + "".join("%d,1.5\n" % i for i in range(10)), "at least"),
    ("x,h\n0,1\n1,nan\n" + "".join("%d,1\n" % i for i in range(2, 100)), "line 3: h"),
    ("x,h\n0,1\n1,abc\n", "line 3: h = 'abc' is not a number"),
    ("x,z\n0,1\n", "line 1: the header must be 'x,h'"),
    ("x,h\n0,1,2\n", "line 2: expected 2 values"),
])
def test_bad_profiles_exit_2_naming_the_line(tmp_path, text, message, capsys):
    path = tmp_path / "p.csv"
    path.write_text(text)
    assert main(["fd", str(path), "--of", "profile"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
