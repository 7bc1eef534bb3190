"""The deposit limits' measurements (validation/deposit_limits.py) against closed forms, and one
quick end-to-end run of `fouling validate deposit` (it checks the machinery, not the
literature values)."""

import json
import math
import os
import shutil

import numpy as np
import pytest
from scipy import integrate, stats

from analysis.packing import lattice_packing
from analysis.surface import check_target
from fouling import cli
from validation import deposit_limits as dl

PLATE = check_target({"type": "plate", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
                      "x_range": [-1.0, 1.0], "y_range": [-1.0, 1.0]})


# --- solid fraction -----------------------------------------------------------------------

@pytest.mark.parametrize("t_over_r", [-1.0, -0.7, -0.2, 0.0, 0.3, 0.9, 1.0])
def test_cap_volume_is_the_integral_of_the_disk_areas(t_over_r):
    r = 2e-5
    exact, err = integrate.quad(lambda z: math.pi * (r * r - z * z), -r, t_over_r * r,
                                epsabs=0.0, epsrel=1e-13)
    # quad's own error bound (~1e-13 relative) plus round-off of the closed form
    assert dl.sphere_below_volume(t_over_r * r, r) == pytest.approx(exact, rel=1e-12, abs=0)


def test_slab_volume_whole_half_and_outside():
    r = 3e-5
    z = np.array([0.0, 0.0, 10 * r])
    v = dl.sphere_slab_volume(z, np.full(3, r), -2 * r, 0.0)
    whole = 4.0 / 3.0 * math.pi * r ** 3
    assert v[0] == pytest.approx(whole / 2.0, rel=1e-15, abs=0)
    assert v[2] == 0.0
    inside = dl.sphere_slab_volume(np.array([0.0]), np.array([r]), -r, r)[0]
    assert inside == pytest.approx(whole, rel=1e-15, abs=0)


def test_slabs_that_partition_a_sphere_sum_to_it():
    r = 1e-5
    edges = np.linspace(-1.3 * r, 1.1 * r, 8)
    parts = [dl.sphere_slab_volume(np.array([0.0]), np.array([r]), a, b)[0]
             for a, b in zip(edges[:-1], edges[1:])]
    assert sum(parts) == pytest.approx(4.0 / 3.0 * math.pi * r ** 3, rel=1e-14, abs=0)


@pytest.mark.parametrize("kind, fraction", [("sc", math.pi / 6.0),
                                            ("fcc", math.pi / (3.0 * math.sqrt(2.0)))])
@pytest.mark.parametrize("z_offset_cells", [0.0, 0.37])
def test_lattice_solid_fraction_is_exact_in_whole_cells(kind, fraction, z_offset_cells):
    # a slab of whole cells holds the cell's fraction exactly, wherever it cuts the spheres
    # (what the slab cuts off at one face it takes in at the other); laterally a window of whole
    # cells counts each sphere by its centre
    a = 1e-4
    p = lattice_packing(kind, a, (6, 6, 8))
    z0 = (2.0 + z_offset_cells) * a
    got = dl.slab_solid_fraction(p.centres_m, p.radii_m, z0, z0 + 3 * a,
                                 (1.0 * a - 1e-12 * a, 5.0 * a - 1e-12 * a),
                                 (1.0 * a - 1e-12 * a, 5.0 * a - 1e-12 * a))
    assert got == pytest.approx(fraction, rel=1e-12, abs=0)


# --- coordination -------------------------------------------------------------------------

@pytest.mark.parametrize("kind, z", [("sc", 6.0), ("bcc", 8.0), ("fcc", 12.0)])
def test_coordination_of_the_interior_of_a_lattice(kind, z):
    a = 1e-4
    p = lattice_packing(kind, a, (6, 6, 6))
    mask = dl.in_window(p.centres_m, (1.5 * a, 4.5 * a), (1.5 * a, 4.5 * a), (1.5 * a, 4.5 * a))
    assert mask.sum() > 0
    assert dl.coordination_in_window(p.centres_m, p.radii_m, mask, 1e-3) == z


# --- surface ------------------------------------------------------------------------------

def test_height_field_of_one_sphere_is_its_cap_and_the_probe_lifts_it():
    r = 1e-5
    c, rad = np.array([[0.0, 0.0, r]]), np.array([r])
    x = np.array([0.0, 0.5 * r])
    y, h = dl.height_field(c, rad, PLATE, x, 0.25 * r, (-2 * r, 2 * r))
    expect = r + np.sqrt(np.maximum(r * r - x[:, None] ** 2 - y[None, :] ** 2, 0.0))
    expect[(x[:, None] ** 2 + y[None, :] ** 2) >= r * r] = 0.0  # bare plate beside it
    assert h == pytest.approx(expect, rel=1e-12, abs=1e-12 * r)
    # a probe of radius r lands with its centre on the sphere dilated by r, or on the plate
    _, hp = dl.height_field(c, rad, PLATE, x, 0.25 * r, (-2 * r, 2 * r), probe_radius_m=r)
    rho2 = x[:, None] ** 2 + y[None, :] ** 2
    expect = np.maximum(r + np.sqrt(np.maximum(4 * r * r - rho2, 0.0)), r)
    assert hp == pytest.approx(expect, rel=1e-12, abs=1e-12 * r)


def test_correlation_of_a_ramp_is_linear_exactly():
    step, slope = 1e-6, 0.3
    x = np.arange(64) * step
    h = np.tile(slope * x, (5, 1))
    lags = np.array([1, 2, 4, 8, 16])
    c = dl.height_correlation(h, lags, axes=(1,))
    assert c == pytest.approx(slope * lags * step, rel=1e-12, abs=0)
    alpha, _, local = dl.roughness_exponent(lags * step, c, np.ones(5, bool))
    assert alpha == pytest.approx(1.0, abs=1e-12)
    assert local == pytest.approx(np.ones(4), abs=1e-12)


def fbm_rows(hurst, n_rows, n, rng):
    """Rows of exact fractional Brownian motion (Davies-Harte circulant embedding of its
    increments): E[(h(x + k) - h(x))^2] = k^(2 H) exactly at every lag."""
    k = np.arange(n + 1, dtype=float)
    gamma = 0.5 * ((k + 1) ** (2 * hurst) - 2 * k ** (2 * hurst) + np.abs(k - 1) ** (2 * hurst))
    row = np.concatenate([gamma, gamma[-2:0:-1]])
    lam = np.fft.fft(row).real
    assert lam.min() > -1e-9  # the embedding is valid for 0 < H < 1
    m = len(row)
    z = rng.standard_normal((n_rows, m)) + 1j * rng.standard_normal((n_rows, m))
    noise = np.fft.fft(np.sqrt(np.maximum(lam, 0.0) / m) * z, axis=1)[:, :n].real
    return np.cumsum(noise, axis=1)


@pytest.mark.parametrize("hurst", [0.39, 0.7])
def test_roughness_exponent_of_fractional_brownian_rows(hurst):
    # C(k) of exact fBm is k^H in expectation: the estimator's slope scatters about H with its
    # own sampling error, measured here over independent surfaces (t-interval, 99.9 %)
    rng = np.random.default_rng(7)
    lags = np.array([2, 3, 4, 6, 8, 11, 16, 23, 32])
    alphas = []
    for _ in range(8):
        h = fbm_rows(hurst, 64, 512, rng)
        alphas.append(dl.roughness_exponent(lags, dl.height_correlation(h, lags, axes=(1,)),
                                            np.ones(len(lags), bool))[0])
    mean, sd = np.mean(alphas), np.std(alphas, ddof=1)
    half = stats.t.ppf(0.9995, len(alphas) - 1) * sd / math.sqrt(len(alphas))
    assert abs(mean - hurst) < half
    assert sd < 0.02  # the estimator resolves alpha far better than the KPZ-vs-EW gap (0.39/0)


def test_correlation_refuses_nan_and_long_lags():
    with pytest.raises(ValueError, match="NaN"):
        dl.height_correlation(np.array([[0.0, np.nan, 1.0]]), [1], axes=(1,))
    with pytest.raises(ValueError, match="lag 3 outside"):
        dl.height_correlation(np.zeros((2, 3)), [3], axes=(1,))


# --- intervals ----------------------------------------------------------------------------

def test_t_interval_of_three_values():
    s = dl.t_interval([1.0, 2.0, 3.0])
    half = stats.t.ppf(0.975, 2) / math.sqrt(3.0)
    assert (s["mean"], s["sd"], s["n"]) == (2.0, 1.0, 3)
    assert (s["lo"], s["hi"]) == pytest.approx((2.0 - half, 2.0 + half), rel=1e-15)
    assert dl.t_interval([None, 4.0]) == {"mean": 4.0, "sd": None, "lo": None, "hi": None,
                                          "n": 1}


# --- end to end ---------------------------------------------------------------------------

@pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")
def test_quick_run_writes_the_report_and_the_spheres_stick(tmp_path):
    out = tmp_path / "report"
    assert cli.main(["validate", "deposit", "--quick", "--out", str(out), "--quiet"]) == 0
    names = sorted(os.listdir(out))
    assert names == sorted(["report.md", "results.json", "solid_fraction_profile.png",
                            "height_correlation_probe.png", "height_correlation_line.png",
                            "displacement_after_contact.png"])
    results = json.loads((out / "results.json").read_text())
    ballistic = results["cases"]["ballistic"]["seeds"]
    for rec in ballistic:
        assert rec["stop_reason"] == "rest"
        # the centres' contact count and YADE's own interactions agree to within one pair
        assert abs(rec["coordination_all"] - rec["coordination_scene"]) <= 2.0 / rec["n"] + 1e-12
    for rec in ballistic:
        # sticking spheres rest on the line they were fed along (fed_lines reproduces the
        # scene's seeded feed: with a wrong draw order the distances would be ~ a diameter)
        assert rec["displacement_d"]["p50"] < dl.MOVED_TOL_D
        assert rec["solid_fraction"] is not None and 0.0 < rec["solid_fraction"] < 1.0
    assert "| ballistic | bulk solid fraction | 0.15 |" in (out / "report.md").read_text()


def test_fed_lines_refuse_a_slanted_flow():
    from validation import deposit_suite
    params = deposit_suite.case_params("ballistic", "quick", 1)
    params["inlet_angle_deg"] = 30.0
    with pytest.raises(ValueError, match="inlet_angle_deg=30.0"):
        dl.fed_lines(params, 3)


def test_fed_lines_lie_on_the_plate_and_a_sphere_on_its_line_has_not_moved():
    from validation import deposit_suite
    params = deposit_suite.case_params("ballistic", "quick", 3)
    lines = dl.fed_lines(params, 50)
    assert np.all((lines[:, 0] >= 0.0) & (lines[:, 0] <= params["section_length"]))
    assert np.all(np.abs(lines[:, 1]) <= 0.5 * params["plate_width"])
    d = params["d_min"]
    centres = np.column_stack([lines[:5], np.full(5, d)])
    centres[4, 0] += 0.2 * d  # this one has rolled a fifth of a diameter
    dist, moved = dl.moved_after_contact(centres, lines, d)
    assert dist[:4].tolist() == [0.0] * 4
    assert moved.tolist() == [False] * 4 + [True]


def test_bad_jobs_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "report"
    assert cli.main(["validate", "deposit", "--quick", "--jobs", "0", "--out", str(out)]) == 2
    assert "--jobs=0: allowed an integer >= 1" in capsys.readouterr().err
    assert not out.exists()


def test_a_deposit_is_measured_at_rest_or_settling_at_its_wall_limit_with_all_deposited():
    from validation.deposit_suite import case_params, measurable
    params = case_params("ballistic", "quick", 1)
    n = params["n_particles"]
    assert measurable({"params": params, "complete": True}, params)
    settling = {"params": params, "complete": False, "stop_reason": "wall_time_limit",
                "counts": {"deposited": n}}
    assert measurable(settling, params)
    assert not measurable(dict(settling, counts={"deposited": n - 1}), params)
    assert not measurable(dict(settling, stop_reason="feed_limit"), params)
    assert not measurable({"params": dict(params, seed=9), "complete": True}, params)
