"""Deposit-level limits with published answers: what the measurements are and what they are
compared with.

Monodisperse spheres fed straight down onto a plate have two limits with known bulk packings:

- ballistic deposition, each sphere sticking where it first touches: solid fraction about 0.15
  and mean coordination 2 (each sphere adds one contact), its surface in the KPZ class;
- sequential deposition, each sphere rolling to a stable three-contact site (Visscher &
  Bolsterli): solid fraction about 0.58.

Pure functions on numpy arrays (SI units throughout): the solid fraction of a slab from exact
sphere-slab intersection volumes, the coordination number of the spheres in a window, the top
surface as a height field and its height-height correlation with the roughness exponent, the
fraction of spheres that moved after their first contact, and the t-interval over seeds.
"""

import math
import random

import numpy as np
from scipy import spatial, stats

from analysis import surface
from analysis.packing import coordination_number
from analysis.sections import section_disks
from core import feed


# Literature values, each with its source.
LITERATURE = {
    "ballistic_solid_fraction": {
        "value": 0.15, "source": "Lubachevsky, Privman & Roy, Phys. Rev. E 47 (1993) 48: 3-D "
        "off-lattice ballistic deposition of equal spheres, bulk density about 0.15"},
    "ballistic_coordination": {
        "value": 2.0, "source": "Lubachevsky, Privman & Roy 1993 (each sphere sticks at its "
        "first contact: one contact made per sphere, mean 2); the adhesive-packing limit of "
        "strongly adhesive spheres, Liu, Li, Baule & Makse, Soft Matter 11 (2015) 6492"},
    "kpz_roughness_exponent": {
        "value": 0.39, "source": "KPZ class in 2+1 dimensions: alpha = 0.393(4), Kelling & "
        "Odor, Phys. Rev. E 84 (2011) 061150; 0.3869(4), Pagnani & Parisi, Phys. Rev. E 92 "
        "(2015) 010101; ballistic deposition's strong finite-size corrections: Aarao Reis, "
        "Physica A 364 (2006) 190"},
}
# A profile of a self-affine surface with roughness exponent alpha has dimension 2 - alpha
# below the crossover length.
KPZ_PROFILE_DIMENSION = 2.0 - LITERATURE["kpz_roughness_exponent"]["value"]

# A sphere "moved after first contact" when its final centre lies more than this many diameters
# (laterally) from the vertical line it was fed along: ten times the largest elastic overlap the
# sticking runs record (max_overlap_over_radius ~0.006, i.e. 0.003 d), far below the fraction of
# a diameter a sphere rolls or slides before it rests.
MOVED_TOL_D = 0.05


def sphere_below_volume(t_m, r_m):
    """Volume of a sphere of radius r below a plane at signed height t above its centre.

    Parameters
    ----------
    t_m : array_like, m
        Height of the plane above the sphere's centre (clipped to [-r, r]).
    r_m : array_like, m
        Radii (> 0), broadcast with ``t_m``.

    Returns
    -------
    ndarray, m^3
        The cap volume pi (r + t)^2 (2 r - t) / 3: 0 at t = -r, the whole sphere at t = r.
    """
    r = np.asarray(r_m, dtype=float)
    t = np.clip(np.asarray(t_m, dtype=float), -r, r)
    return math.pi * (r + t) ** 2 * (2.0 * r - t) / 3.0


def sphere_slab_volume(z_m, r_m, z0_m, z1_m):
    """Volume of each sphere inside the slab z0 <= z <= z1 (exact, closed form).

    Parameters
    ----------
    z_m : (n,) array, m
        Heights of the sphere centres.
    r_m : (n,) array, m
        Radii.
    z0_m, z1_m : float, m
        The slab's bottom and top, z0 < z1.

    Returns
    -------
    (n,) ndarray, m^3
    """
    z = np.asarray(z_m, dtype=float)
    return sphere_below_volume(z1_m - z, r_m) - sphere_below_volume(z0_m - z, r_m)


def slab_solid_fraction(centres_m, radii_m, z0_m, z1_m, x_range_m, y_range_m):
    """Solid fraction of the box x_range x y_range x [z0, z1].

    Vertically exact (``sphere_slab_volume``); laterally each sphere counts whole when its centre
    is inside the window: a sphere's part outside it is balanced on average by its neighbours'
    parts inside (an unbiased estimate for a deposit that is statistically uniform across the
    window's edges; the window stays away from the plate's open edges).

    Parameters
    ----------
    centres_m : (n, 3) array, m
    radii_m : (n,) array, m
    z0_m, z1_m : float, m
    x_range_m, y_range_m : (2,) floats, m

    Returns
    -------
    float
    """
    c = np.asarray(centres_m, dtype=float)
    inside = ((c[:, 0] >= x_range_m[0]) & (c[:, 0] < x_range_m[1])
              & (c[:, 1] >= y_range_m[0]) & (c[:, 1] < y_range_m[1]))
    solid = float(np.sum(sphere_slab_volume(c[inside, 2], np.asarray(radii_m)[inside],
                                            z0_m, z1_m)))
    box = (x_range_m[1] - x_range_m[0]) * (y_range_m[1] - y_range_m[0]) * (z1_m - z0_m)
    return solid / box


def in_window(centres_m, x_range_m, y_range_m, z_range_m):
    """Bool mask (n,) of centres inside the box x_range x y_range x z_range (m)."""
    c = np.asarray(centres_m, dtype=float)
    mask = np.ones(len(c), bool)
    for axis, (lo, hi) in enumerate((x_range_m, y_range_m, z_range_m)):
        mask &= (c[:, axis] >= lo) & (c[:, axis] < hi)
    return mask


def height_field(centres_m, radii_m, target, x_m, step_m, y_range_m, probe_radius_m=0.0):
    """The deposit's top surface on a grid, as the analysis' outer profiles of x-sections.

    With ``probe_radius_m`` 0 a row is the outer profile of the section x = const
    (``analysis.surface.envelope_profile``: the highest solid above the plate at y), the profile
    whose dimensions the analysis fits. With a probe radius it is the height at which the
    centre of a sphere of that radius falling straight down at (x, y) first touches the deposit
    (the spheres dilated by the probe's radius): the surface ballistic deposition grows, where
    the next sphere lands; a line of zero width instead drops into the narrow wells between
    spheres.

    Parameters
    ----------
    centres_m : (n, 3) array, m
    radii_m : (n,) array, m
    target : dict
        The plate (``analysis.surface.check_target`` of scene.json's ``target``).
    x_m : (nx,) array, m
        Section planes.
    step_m : float, m
        Sample spacing along y.
    y_range_m : (2,) floats, m
        The sampled part of the width (samples at y_lo + (k + 1/2) step).
    probe_radius_m : float, m

    Returns
    -------
    y_m : (ny,) ndarray, m
    h_m : (nx, ny) ndarray, m
        Height above the plate (0 where a line, probe_radius where a probe meets the bare
        plate), row i on plane x_m[i].
    """
    if len(x_m) == 0:
        raise ValueError("no section planes: the window is narrower than one sample step")
    grown = np.asarray(radii_m, dtype=float) + probe_radius_m
    rows = []
    for x in np.asarray(x_m, dtype=float):
        disk_c, disk_r, _ = section_disks(centres_m, grown, "x", x)
        y, h = surface.envelope_profile(disk_c, disk_r, target, "x", x, step_m, y_range_m)
        rows.append(np.maximum(h, probe_radius_m))
    return y, np.array(rows)


def height_correlation(h, lags, axes=(0, 1)):
    """Height-height correlation C(k) = <(h(x + k) - h(x))^2>^(1/2) of a gridded surface.

    Parameters
    ----------
    h : (ny, nx) array
        Heights (any unit), no NaN.
    lags : (m,) int array
        Lags in grid samples, each >= 1 and below the field's extent along every axis used.
    axes : tuple of int
        Grid axes the differences are taken along; pairs along each are pooled.

    Returns
    -------
    (m,) ndarray
        C at each lag, in the unit of ``h``.
    """
    h = np.asarray(h, dtype=float)
    if not np.all(np.isfinite(h)):
        raise ValueError("height field has NaN: a grid point with no sphere above it")
    out = []
    for k in np.asarray(lags, int):
        total, count = 0.0, 0
        for axis in axes:
            if not 1 <= k < h.shape[axis]:
                raise ValueError("lag %d outside 1..%d along axis %d" % (k, h.shape[axis] - 1,
                                                                          axis))
            d = np.diff(h, n=1, axis=axis) if k == 1 else (
                np.take(h, range(k, h.shape[axis]), axis) - np.take(h, range(h.shape[axis] - k),
                                                                    axis))
            total += float(np.sum(d * d))
            count += d.size
        out.append(math.sqrt(total / count))
    return np.array(out)


def roughness_exponent(r_m, c_m, fit_mask):
    """Slope alpha of ln C against ln r over ``fit_mask``, with its 95 % t-interval.

    Parameters
    ----------
    r_m : (m,) array
        Lags (any length unit).
    c_m : (m,) array
        ``height_correlation`` at those lags.
    fit_mask : (m,) bool
        The fitted lags (at least 3).

    Returns
    -------
    alpha, (lo, hi), local : float, (float, float), (m - 1,) ndarray
        The slope, its 95 % interval (the regression's, lags treated as independent points), and
        the local slopes d ln C / d ln r between consecutive lags.
    """
    r = np.asarray(r_m, dtype=float)
    c = np.asarray(c_m, dtype=float)
    mask = np.asarray(fit_mask, bool)
    if mask.sum() < 3:
        raise ValueError("too few lags in the fit range (%d, need 3)" % mask.sum())
    res = stats.linregress(np.log(r[mask]), np.log(c[mask]))
    half = float(stats.t.ppf(0.975, int(mask.sum()) - 2)) * float(res.stderr)
    local = np.diff(np.log(c)) / np.diff(np.log(r))
    return float(res.slope), (float(res.slope) - half, float(res.slope) + half), local


def t_interval(values, level=0.95):
    """Mean, sample SD and the t-based ``level`` interval of the mean over seeds.

    Returns
    -------
    dict
        ``mean``, ``sd`` (None for one value), ``lo``, ``hi`` (None for one value), ``n``.
    """
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return {"mean": None, "sd": None, "lo": None, "hi": None, "n": 0}
    mean = float(np.mean(v))
    if len(v) < 2:
        return {"mean": mean, "sd": None, "lo": None, "hi": None, "n": 1}
    sd = float(np.std(v, ddof=1))
    half = float(stats.t.ppf(0.5 + level / 2.0, len(v) - 1)) * sd / math.sqrt(len(v))
    return {"mean": mean, "sd": sd, "lo": mean - half, "hi": mean + half, "n": len(v)}


def fed_lines(params, n_fed):
    """The (x, y) lines the scene's first ``n_fed`` particles are fed along, m: (n_fed, 2).

    The deposit scene draws each particle's diameter and inlet point from ``random.Random(seed)``
    (feed.sample_diameters, then Inlet.start_point; a particle that cannot yet be placed draws
    the same numbers again). With the flow and gravity both along -z (``inlet_angle_deg`` 0)
    a particle keeps its (x, y) until it first touches something.
    """
    if params["inlet_angle_deg"] != 0.0:
        raise ValueError("inlet_angle_deg=%r: fed lines are vertical only at 0"
                         % params["inlet_angle_deg"])
    rng = random.Random(params["seed"])
    inlet = feed.Inlet(params, far_distance_m=1.0)  # x, y do not depend on the far distance
    points = np.empty((n_fed, 2))
    for k in range(n_fed):
        feed.sample_diameters(rng, params, 1)
        points[k] = inlet.start_point(rng)[:2]
    return points


def moved_after_contact(centres_m, lines_m, diameter_m):
    """Lateral distance (m) of each sphere from the nearest fed line, and whether it moved.

    Parameters
    ----------
    centres_m : (n, 3) array, m
    lines_m : (k, 2) array, m
        ``fed_lines``.
    diameter_m : float, m

    Returns
    -------
    distance_m : (n,) ndarray, m
    moved : (n,) bool ndarray
        Distance above ``MOVED_TOL_D`` diameters.
    """
    distance, _ = spatial.cKDTree(np.asarray(lines_m, float)).query(
        np.asarray(centres_m, float)[:, :2])
    return distance, distance > MOVED_TOL_D * diameter_m


def bulk_window(centres_m, radii_m, target, plate_x_m, plate_y_m, edge_m, base_m, top_m,
                step_m):
    """The bulk box of a plate deposit: (x_range, y_range, z_range), m.

    ``edge_m`` in from the plate's open edges, from ``base_m`` above the plate (z = 0) to
    ``top_m`` below the mean height of the top surface (``height_field`` with a probe of the
    smallest radius, sampled every ``step_m`` over that x-y window: where the centres of the
    next spheres would be). The z_range is empty (hi <= lo) when the deposit is too thin.
    """
    x = (float(plate_x_m[0]) + edge_m, float(plate_x_m[1]) - edge_m)
    y = (float(plate_y_m[0]) + edge_m, float(plate_y_m[1]) - edge_m)
    _, h = height_field(centres_m, radii_m, target, np.arange(x[0] + 0.5 * step_m, x[1], step_m),
                        step_m, y, probe_radius_m=float(np.min(radii_m)))
    return x, y, (base_m, float(h.mean()) - top_m)


def coordination_in_window(centres_m, radii_m, mask, rel_tol):
    """Mean number of sphere contacts of the spheres in ``mask`` (contacts with any sphere,
    ``analysis.packing.coordination_number``); the plate is not a sphere and not counted."""
    return coordination_number(centres_m, radii_m, rel_tol=rel_tol, counted=mask)
