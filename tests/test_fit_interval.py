"""The 95 % intervals of the project's fits cover the true value 95 % of the time.

Each fit is run on many noisy realisations of a known law (fixed seed) and the fraction of its
intervals that contain the true slope is compared with 0.95. With Gaussian noise on the
logarithm the least-squares t-interval is exact, so the fraction is binomial (REALISATIONS,
0.95): its standard deviation is sqrt(0.95 * 0.05 / 2000) = 0.0049, and the band +-4 sd
(0.930-0.970) fails a correct interval with probability 6e-5 over seeds. A wrong quantile
falls far outside: t.ppf(0.90) instead of 0.975 makes an 80 % interval (14 sd below the band:
probability of passing < 1e-40), a normal instead of a t quantile at 4 degrees of freedom an
88 % one (about 8 sd below), a two-sided 90 % one (0.95 quantile) 4.5 sd below.
"""

import math

import numpy as np
import pytest

from analysis import boxcount
from studies.report import weighted_slope

REALISATIONS = 2000
NOMINAL = 0.95
BAND = 4.0 * math.sqrt(NOMINAL * (1.0 - NOMINAL) / REALISATIONS)
# Six box sizes, 4-128 px: the fits' usual few points, where the t quantile (4 degrees of
# freedom: 2.78) and the normal one (1.96) differ most.
SIZES_PX = 2.0 ** np.arange(2, 8)
ALL = np.ones(SIZES_PX.size, dtype=bool)
DIMENSION = 1.4


def coverage(fit, draw, truth, seed):
    """Fraction of ``REALISATIONS`` intervals ``fit(draw(rng))`` -> (lo, hi) containing
    ``truth``."""
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(REALISATIONS):
        lo, hi = fit(draw(rng))
        hits += lo <= truth <= hi
    return hits / REALISATIONS


def noisy(law, sd):
    """Draw of ``law`` (shape (k,)) times log-normal noise of log-sd ``sd``."""
    return lambda rng: law * np.exp(rng.normal(0.0, sd, law.size))


def test_power_law_interval_covers_the_true_dimension_95_percent_of_the_time():
    counts = 1e5 * SIZES_PX ** -DIMENSION
    got = coverage(lambda c: boxcount.fit_power_law(SIZES_PX, c, ALL)[1], noisy(counts, 0.05),
                   DIMENSION, seed=1)
    assert got == pytest.approx(NOMINAL, abs=BAND)


@pytest.mark.parametrize("offset_px, max_offset_px, sd", [
    (0.0, 0.0, 0.05),  # the plain law: ln A linear in ln s, the interval exact
    # delta fitted: the interval is the linearised one, exact as the noise goes to zero; at
    # 0.5 % noise (delta well inside its bounds) its coverage is the nominal one (measured
    # 0.946-0.954 over 3000 realisations at 0.2-0.5 % noise and delta -0.6, 0.5, 1)
    (0.5, boxcount.PIXEL_OFFSET_MAX, 0.005),
])
def test_dilation_law_interval_covers_the_true_dimension_95_percent_of_the_time(
        offset_px, max_offset_px, sd):
    # N s^2 = C (s + delta)^(2 - D)
    counts = 1e6 * (SIZES_PX + offset_px) ** (2.0 - DIMENSION) / SIZES_PX ** 2
    got = coverage(lambda c: boxcount.fit_dilation_law(SIZES_PX, c, ALL, max_offset_px)[1],
                   noisy(counts, sd), DIMENSION, seed=2)
    assert got == pytest.approx(NOMINAL, abs=BAND)


def test_weighted_slope_interval_covers_the_true_slope_95_percent_of_the_time():
    # a study's trend: dimension against porosity, each row with its own standard error; the
    # interval scales the covariance by the reduced chi-square, so it is exact for any common
    # scale of the errors (here the stated errors are half the true scatter)
    x = np.linspace(0.3, 0.7, 6)
    sigma = np.linspace(0.01, 0.03, 6)
    slope = -0.6

    def draw(rng):
        return 1.7 + slope * x + rng.normal(0.0, 2.0 * sigma)

    got = coverage(lambda y: weighted_slope(x, y, sigma)["ci95"], draw, slope, seed=3)
    assert got == pytest.approx(NOMINAL, abs=BAND)
