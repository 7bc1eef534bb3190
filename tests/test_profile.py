"""Profile dimension: exact on lines, close on Weierstrass-Mandelbrot and fBm, bad input refused."""

import numpy as np
import pytest

from analysis.profile import profile_dimension
from validation import fractals


@pytest.mark.parametrize("method", ["boxcount", "higuchi"])
@pytest.mark.parametrize("slope", [0.0001, 1.0, 300.0])
def test_straight_line_has_dimension_one(method, slope):
    x = np.linspace(0.0, 2.0, 1000)
    fit = profile_dimension(x, slope * x, method=method)
    assert fit.dimension == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("method", ["boxcount", "higuchi"])
def test_height_unit_does_not_change_d(method):
    h = fractals.fbm(2048, 1.4, np.random.default_rng(3))
    x = np.arange(2048.0)
    a = profile_dimension(x, h, method=method).dimension
    b = profile_dimension(x * 1e-6, h * 1e-3, method=method).dimension
    assert a == pytest.approx(b, abs=1e-9)


def _mean_dimension(family, dim, method, n_samples=4096, realisations=3):
    est = []
    for seed in range(realisations):
        rng = np.random.default_rng(seed)
        h = (fractals.weierstrass_mandelbrot(n_samples, dim, rng) if family == "wm"
             else fractals.fbm(n_samples, dim, rng))
        est.append(profile_dimension(np.arange(float(n_samples)), h, method=method).dimension)
    return float(np.mean(est))


# Tolerances: the mean of 3 profiles of 4096 samples. Higuchi's L(k) at small lags follows
# k^-D for both families (bias <= 0.01 measured on 16384 samples; sampling spread about 0.01).
# The box count's bias is <= 0.03 on 16384 samples; at 4096 samples its spread is 0.01-0.04
# per profile and its mean bias up to +0.037 at D 1.2 (measured): 0.05. The range of the
# samples alone (without the growth from k to 2k) was off by -0.10 at D 1.7.
@pytest.mark.parametrize("family", ["wm", "fbm"])
@pytest.mark.parametrize("dim", [1.2, 1.5, 1.7])
@pytest.mark.parametrize("method, tol", [("higuchi", 0.03), ("boxcount", 0.05)])
def test_estimators_recover_known_dimension(family, dim, method, tol):
    assert abs(_mean_dimension(family, dim, method) - dim) <= tol


def test_boxcount_lags_start_above_the_profile_finest_detail():
    # Weierstrass-Mandelbrot of D = 1.5 without frequencies above 512 cycles: smooth (a graph
    # of D 1) over fewer than 32 samples. Lags fixed from 4 samples read the smooth part
    # (measured mean -0.074 over these 5 profiles); the lags chosen from the counts start
    # above it (measured -0.017). Tolerance: one profile's sd is about 0.02-0.04 (measured
    # 0.044), the mean of 5 about 0.02, twice that 0.04.
    n = 16384
    dims = []
    for seed in range(5):
        h = fractals.weierstrass_mandelbrot(n, 1.5, np.random.default_rng(seed),
                                            max_frequency=n / 32)
        fit = profile_dimension(np.arange(float(n)), h)
        assert fit.sizes[fit.fit_mask].min() > 4  # not the fixed range's start
        dims.append(fit.dimension)
    assert abs(np.mean(dims) - 1.5) <= 0.04


def test_boxcount_orders_profiles_by_roughness():
    x = np.arange(4096.0)
    d = [profile_dimension(x, fractals.fbm(4096, dim, np.random.default_rng(0))).dimension
         for dim in (1.2, 1.4, 1.6, 1.8)]
    assert np.all(np.diff(d) > 0.1)


@pytest.mark.parametrize("x, h, message", [
    (np.arange(10.0), np.arange(10.0), "at least"),
    (np.arange(100.0), np.r_[np.zeros(50), np.nan, np.zeros(49)], r"h\[50\]"),
    (np.r_[np.arange(100.0), np.arange(99.0, 199.0)], np.arange(200.0), "increase"),
    (np.r_[np.arange(100.0), np.arange(101.0, 201.0)], np.arange(200.0), "uniformly"),
    (np.arange(200.0), np.ones(200), "flat"),
    (np.arange(200.0), np.ones(199), "one length"),
])
def test_bad_profiles_are_refused(x, h, message):
    with pytest.raises(ValueError, match=message):
        profile_dimension(x, h)


def test_unknown_method_and_lags_are_refused():
    x = np.arange(256.0)
    h = np.sin(x)
    with pytest.raises(ValueError, match="method"):
        profile_dimension(x, h, method="katz")
    with pytest.raises(ValueError, match="lags"):
        profile_dimension(x, h, k_min=8, k_max=4)
