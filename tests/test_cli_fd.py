"""``fouling fd``: images and profiles in, D out; bad input refused in one line, exit code 2."""

import json

import cv2
import numpy as np
import pytest

from fouling.cli import main
from validation import fractals


# the rotated, shifted carpet of tests/test_boxcount.py (the grid-aligned 729-px carpet is
# refused: its straight outer edges bend the count)
CARPET = fractals.sierpinski_carpet(6, canvas_px=1024, size_px=850, shift_px=(3.3, -7.1),
                                    angle_deg=17)


@pytest.fixture
def carpet_png(tmp_path):
    path = tmp_path / "carpet.png"
    cv2.imwrite(str(path), CARPET.astype(np.uint8) * 255)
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
    assert abs(out["dimension"] - fractals.DIM_CARPET) < 0.02  # see test_boxcount: +0.003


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


def test_text_names_the_fitted_range_and_how_it_was_chosen(carpet_png, capsys):
    assert main(["fd", str(carpet_png)]) == 0
    out = capsys.readouterr().out
    assert "chosen from the counts" in out and "fitted sizes" in out
    assert main(["fd", str(carpet_png), "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert fit["range_rule"].startswith("chosen from the counts")
    assert 0.0 <= fit["range_spread"] <= 0.01  # one law to extent/4: within LAW_AGREEMENT


def _dimension(path, capsys):
    assert main(["fd", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out)["dimension"]


def test_colour_and_rgba_pngs_give_the_set_of_their_dark_opaque_pixels(tmp_path, capsys):
    carpet = CARPET
    grey = _write(tmp_path, "grey.png", carpet.astype(np.uint8) * 255)
    # the set dark on white, in colour (BGR order) and as RGBA (what ``slice --out`` writes):
    # a set pixel is #6b6b6b (luminance 107 < 128), a background pixel white, all opaque
    bgr = np.where(carpet[..., None], np.uint8(0x6b), np.uint8(255)) * np.ones(3, np.uint8)
    rgb = _write(tmp_path, "rgb.png", bgr)
    rgba = _write(tmp_path, "rgba.png", np.dstack([bgr, np.full(carpet.shape, 255, np.uint8)]))
    # a dark pixel that is transparent is background: the carpet with a transparent black frame
    framed = np.pad(np.dstack([bgr, np.full(carpet.shape, 255, np.uint8)]),
                    ((5, 5), (5, 5), (0, 0)))
    transparent = _write(tmp_path, "transparent.png", framed)
    d = _dimension(grey, capsys)
    # the same set, so the same counts and fit, to the last digit
    assert [_dimension(p, capsys) for p in (rgb, rgba, transparent)] == [d, d, d]


def test_truncated_png_gives_our_line_only(tmp_path, capfd):
    whole = _write(tmp_path, "whole.png", fractals.sierpinski_carpet(6).astype(np.uint8) * 255)
    cut = tmp_path / "cut.png"
    cut.write_bytes(whole.read_bytes()[:2000])
    assert main(["fd", str(cut)]) == 2
    err = capfd.readouterr().err  # file descriptor 2: libpng's and OpenCV's own lines too
    assert err.strip().splitlines() == ["fouling fd: error: %s: cannot decode it as a PNG "
                                        "image (truncated or not a PNG)" % cut]


def test_profile_of_a_png_names_what_is_allowed(carpet_png, capfd):
    assert main(["fd", str(carpet_png), "--of", "profile"]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--of profile reads a CSV with header x,h" in err[0]


def test_binary_profile_file_is_refused_in_one_line(tmp_path, capfd):
    path = tmp_path / "profile.csv"
    path.write_bytes(b"x,h\n\x89PNG\xff\xfe\n")
    assert main(["fd", str(path), "--of", "profile"]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a text file" in err[0]


@pytest.mark.parametrize("make, message", [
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
