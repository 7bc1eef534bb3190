"""Fractal dimension of a height profile h(x), the graph of a surface's cross-section.

Two estimators, both returning :class:`analysis.boxcount.FractalFit`:

- ``boxcount``: boxes of width and height e over the graph of the piecewise-linear profile
  (segments between samples, not the sample points). A column of width e = k dx whose heights
  span R meets R / e + 1 boxes on average over vertical grid placements; every horizontal
  placement of the columns is averaged too (sliding windows of k + 1 samples: both ends of the
  column's segments belong to it). The "+ 1" (one box per column, whatever the roughness) is
  left out: it is the flat graph's D = 1 and makes the count depend on the unit of h against
  x, while the roughness term R / e alone scales as e^-D for any unit (the variation form of
  box counting, Dubuc et al. 1989). The samples' range falls short of the profile's own by the
  extremes that lie between samples, a loss that does not grow with the window (for Brownian
  motion about 1.17 sigma dx^0.5 at every window of more than a few samples: Asmussen, Glynn
  & Pitman 1995) and, against R ~ e^(2-D), biases D low by 0.05-0.10 at D 1.5-1.7. The count
  therefore uses the growth of the mean range from k to 2k samples, R(2k) - R(k), in which
  that constant cancels and which scales as R does.
- ``higuchi`` (Higuchi 1988): the curve length L(k) at lag k, mean over the k starting
  samples, scales as k^-D.
"""

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from analysis.boxcount import FractalFit, choose_fit_range, fit_power_law

# the box count's lags are chosen (``choose_fit_range``) from 1 sample to n/32, so that the
# windows read (2k samples) stay within n/16 of the profile; a range needs 5 lags over an
# octave or more, 1 to 5 samples: n/32 >= 5
MIN_SAMPLES = 160
BOXCOUNT_LAG_STOP = 32
# A random profile's octave slopes scatter more than an exact set's (about 0.02-0.04 between
# neighbouring octaves of one 16384-sample fBm or Weierstrass-Mandelbrot profile): the band
# for a steady range is wider than the images' (with 0.03 the ranges shrink to the smallest
# lags, and the bias at D 1.7 grows from -0.009 to -0.017 on 16384 samples)
SLOPE_TOLERANCE = 0.05


def _check_profile(x, h):
    x = np.asarray(x, dtype=float)
    h = np.asarray(h, dtype=float)
    if x.ndim != 1 or h.shape != x.shape:
        raise ValueError("x and h must be 1-D arrays of one length, got shapes %s and %s"
                         % (x.shape, h.shape))
    for name, a in (("x", x), ("h", h)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError("%s[%d] is not a finite number" % (name, bad[0]))
    if len(x) < MIN_SAMPLES:
        raise ValueError("the profile has %d samples; at least %d are needed for a fit over "
                         "several scales" % (len(x), MIN_SAMPLES))
    dx = np.diff(x)
    if np.any(dx <= 0):
        raise ValueError("x must increase strictly (x[%d] = %g follows %g)"
                         % (np.flatnonzero(dx <= 0)[0] + 1, x[np.flatnonzero(dx <= 0)[0] + 1],
                            x[np.flatnonzero(dx <= 0)[0]]))
    step = (x[-1] - x[0]) / (len(x) - 1)
    # uniform spacing to rounding: CSV round trips move x by a few ulps of its magnitude
    if np.max(np.abs(dx - step)) > 1e-6 * step:
        raise ValueError("x must be uniformly spaced (steps range from %g to %g)"
                         % (dx.min(), dx.max()))
    if np.ptp(h) == 0:
        raise ValueError("the profile is flat: h is constant")
    return x, h, step


def _lags(n_samples, k_min, k_max):
    """Geometric ladder of integer lags (samples) from k_min to k_max, about 4 per octave."""
    k = np.unique(np.round(np.geomspace(k_min, k_max, int(4 * np.log2(k_max / k_min)) + 1)))
    return k.astype(np.int64)


def _mean_range(h, k):
    """Mean range of h over every window of k + 1 consecutive samples (k segments)."""
    size = k + 1
    # centred filters: output j covers samples j - size//2 ... j - size//2 + size - 1
    first = size // 2
    return float(np.mean((maximum_filter1d(h, size) - minimum_filter1d(h, size))
                         [first:len(h) - size + 1 + first]))


def _graph_counts(h, lags, step):
    """Box count of the profile's graph (roughness term) at box size e = k * step, from the
    growth of the mean range between k and 2k samples (module docstring)."""
    n = len(h)
    counts = np.zeros(len(lags))
    for i, k in enumerate(lags):
        growth = _mean_range(h, 2 * k) - _mean_range(h, k)
        # each horizontal placement has (n - 1) / k columns of width e
        counts[i] = ((n - 1) / k) * growth / (k * step)
    return counts


def _higuchi_lengths(h, lags):
    """Higuchi's normalised curve length L(k) for each lag k (mean over the k start samples)."""
    n = len(h)
    lengths = np.zeros(len(lags))
    for i, k in enumerate(lags):
        per_start = []
        for m in range(k):
            d = np.abs(np.diff(h[m::k]))
            if d.size:
                per_start.append(d.sum() * (n - 1) / (d.size * k) / k)
        lengths[i] = np.mean(per_start)
    return lengths


def profile_dimension(x, h, method="boxcount", k_min=None, k_max=None):
    """Fractal dimension of the graph of a uniformly sampled profile h(x).

    Parameters
    ----------
    x : ndarray, shape (n,)
        Positions along the profile, strictly increasing, uniformly spaced (any length unit).
    h : ndarray, shape (n,)
        Heights (any unit: neither estimator depends on it).
    method : {"boxcount", "higuchi"}
    k_min, k_max : int, optional
        Fitted lags in samples. Defaults: boxcount chooses them from the profile's own counts
        (``analysis.boxcount.choose_fit_range`` with no pixel offset: the widest range of lags
        from 1 sample to n/32 whose local slopes over an octave stay within 0.05 of the fitted
        D; n/32 so that the windows read, 2k samples, stay within n/16 of the profile, where a
        single profile still holds many independent windows); with either given, the lags
        from k_min (default 4) to k_max (default n/32) are all fitted. higuchi 1 to 10
        (Higuchi's kmax = 10, where L(k) follows k^-D closely).

    Returns
    -------
    FractalFit
        ``sizes`` are box sizes (boxcount) or lags (higuchi) in the unit of ``x``; ``counts``
        are N(e) or L(k); ``offset_sd`` is 0 (every placement is averaged).
    """
    x, h, step = _check_profile(x, h)
    n = len(x)
    adaptive = method == "boxcount" and k_min is None and k_max is None
    if method == "boxcount":
        k_min = (1 if adaptive else 4) if k_min is None else int(k_min)
        k_max = n // BOXCOUNT_LAG_STOP if k_max is None else int(k_max)
    elif method == "higuchi":
        k_min = 1 if k_min is None else int(k_min)
        k_max = 10 if k_max is None else int(k_max)
    else:
        raise ValueError("method must be 'boxcount' or 'higuchi', got %r" % (method,))
    # boxcount also reads windows of 2 k_max samples
    limit, label = (n // 4, "n/4") if method == "boxcount" else (n // 2, "n/2")
    if not 1 <= k_min < k_max <= limit:
        raise ValueError("lags must satisfy 1 <= k_min < k_max <= %s = %d, got %d and %d"
                         % (label, limit, k_min, k_max))
    lags = _lags(n, k_min, k_max)
    if method == "boxcount":
        values = _graph_counts(h, lags, step)
        label = ("profile box counting (variation form, range growth from k to 2k samples), "
                 "segments, all placements averaged")
    else:
        values = _higuchi_lengths(h, lags)
        label = "Higuchi curve length"
    fit_mask = np.ones(len(lags), dtype=bool)
    rule, spread = "", float("nan")
    if adaptive:
        # in samples: the lags are the sizes, the profile's samples its extent
        fit_mask, spread, rule = choose_fit_range(lags.astype(float), values, float(n), 0.0,
                                                  tolerance=SLOPE_TOLERANCE, s_min=1.0,
                                                  fit_stop=BOXCOUNT_LAG_STOP,
                                                  unit="samples")
    dim, ci, r2 = fit_power_law(lags * step, values, fit_mask)
    return FractalFit(dimension=dim, ci95=ci, r2=r2, sizes=lags * step, counts=values,
                      fit_mask=fit_mask, offset_sd=0.0, method=label, range_rule=rule,
                      range_spread=spread)
