"""The seeded particle feed: diameters, inlet positions, and where a particle can first touch.

Pure numpy and standard library (no YADE): the deposit scene calls it between runs of the
engines. Particles are spread uniformly over an inlet rectangle perpendicular to the flow, far
upstream, and fly without gas on the parabola p(t) = p0 + v0 t + g t^2 / 2. With ``lean`` the
scene inserts each one just before the first point where it can touch the target or another
particle, with the exact position and velocity it has there, instead of integrating the flight.

Coordinates: x along the tube axis, z up, gravity along -z; the flow direction is
u = (0, sin a, -cos a) for inlet angle a.
"""

import math

import numpy as np

# parabola_first_hit's refinement: the finer cast's sag is the first's over REFINE_FACTOR, over
# the next REFINE_WINDOW_SAGS sags of flight. Head-on the first cast stops at most ~4 sags short
# of the contact, on a grazing path (its widened reach caught earlier) ~4 / cos(incidence); the
# window costs nothing extra while it is one chord (sqrt(8 sag / g) of flight, ~80 um at 2 m/s).
REFINE_FACTOR, REFINE_WINDOW_SAGS = 10.0, 50.0


class Inlet:
    """Geometry of the far inlet and of the domain every particle is kept in.

    Parameters
    ----------
    params : dict
        Resolved parameters (core.schema.resolve).
    far_distance_m : float
        Distance of the inlet plane upstream of the target's centre, metres.
    """

    def __init__(self, params, far_distance_m):
        a = math.radians(params["inlet_angle_deg"])
        self.flow = np.array([0.0, math.sin(a), -math.cos(a)])      # unit flow direction u
        self.cross = np.array([0.0, math.cos(a), math.sin(a)])      # across the flow, in y-z
        self.speed = params["inlet_speed"]
        self.gravity = np.array([0.0, 0.0, -params["gravity"]])
        self.length = params["section_length"]
        if params["scene"] == "tube":
            # A little wider than the tube, so the grazing trajectories are fed too.
            self.width = params["tube_diameter"] + 2.0 * params["d_max"]
        else:
            self.width = params["plate_width"]
        self.centre = np.array([0.5 * self.length, 0.0, 0.0]) - far_distance_m * self.flow
        self.far_distance = far_distance_m
        self.margin = params["d_max"]

    def upstream(self, points):
        """Upstream coordinate s = -u . p of points (n, 3), metres (the target centre is s=0)."""
        return -(points - np.array([0.5 * self.length, 0.0, 0.0])) @ self.flow

    def start_point(self, rng):
        """A random point of the inlet rectangle (x along the axis, s across the flow)."""
        x = rng.uniform(0.0, self.length)
        s = rng.uniform(-0.5 * self.width, 0.5 * self.width)
        return self.centre + (x - 0.5 * self.length) * np.array([1.0, 0.0, 0.0]) + s * self.cross

    def state_at(self, p0, t):
        """Position and velocity (m, m/s) at time t after leaving p0 with the inlet velocity."""
        v0 = self.speed * self.flow
        return p0 + v0 * t + 0.5 * self.gravity * t * t, v0 + self.gravity * t


def sample_diameters(rng, params, n):
    """``n`` particle diameters (m) from the schema's distribution, drawn from ``rng``.

    ``rng`` is a ``random.Random``: its Mersenne Twister stream is the same on every platform, so
    a seed fixes the packing.
    """
    d_min, d_max = params["d_min"], params["d_max"]
    if params["size_dist"] == "uniform" or d_min == d_max:
        return [rng.uniform(d_min, d_max) for _ in range(n)]
    median = math.sqrt(d_min * d_max)
    out = []
    while len(out) < n:
        d = median * math.exp(rng.gauss(0.0, params["d_log_sigma"]))
        if d_min <= d <= d_max:
            out.append(d)
    return out


def mean_particle_mass(params):
    """Mean particle mass (kg) of the size distribution, from its first moments (uniform) or by a
    fixed quadrature of the truncated log-normal."""
    d_min, d_max = params["d_min"], params["d_max"]
    if params["size_dist"] == "uniform" or d_min == d_max:
        mean_d3 = (d_max ** 4 - d_min ** 4) / (4.0 * (d_max - d_min)) if d_max > d_min else d_min ** 3
    else:
        sigma = max(params["d_log_sigma"], 1e-12)
        median = math.sqrt(d_min * d_max)
        grid = np.linspace(math.log(d_min), math.log(d_max), 2001)
        weight = np.exp(-0.5 * ((grid - math.log(median)) / sigma) ** 2)
        mean_d3 = float(np.sum(weight * np.exp(3.0 * grid)) / np.sum(weight))
    return params["density"] * math.pi / 6.0 * mean_d3


def ray_hit_spheres(p0, direction, reach, centres, radii):
    """Distance along a ray to the first sphere it comes within ``reach`` + radius of.

    Parameters
    ----------
    p0 : (3,) array, m
    direction : (3,) unit array
    reach : float, m
        Radius of the moving particle plus any safety margin.
    centres : (n, 3) array, m
    radii : (n,) array, m

    Returns
    -------
    float
        Distance (m) along the ray, 0 if p0 is already within reach, inf if nothing is hit.
    """
    if len(radii) == 0:
        return math.inf
    w = centres - p0
    b = w @ direction
    rho2 = (radii + reach) ** 2
    c2 = np.einsum("ij,ij->i", w, w) - b * b
    hit = (c2 < rho2) & (b + np.sqrt(np.maximum(rho2 - c2, 0.0)) > 0.0)
    if not np.any(hit):
        return math.inf
    s = b[hit] - np.sqrt(rho2[hit] - c2[hit])
    return max(0.0, float(s.min()))


def ray_hit_slab_interval(origin, direction, low, high):
    """Interval [t_in, t_out] of a ray's distance inside low <= origin + t direction <= high,
    per coordinate arrays of shape (k,); (inf, -inf) when it never is."""
    t_in, t_out = -math.inf, math.inf
    for o, d, lo, hi in zip(origin, direction, low, high):
        if d == 0.0:
            if not lo <= o <= hi:
                return math.inf, -math.inf
            continue
        t1, t2 = (lo - o) / d, (hi - o) / d
        t_in, t_out = max(t_in, min(t1, t2)), min(t_out, max(t1, t2))
    return t_in, t_out


def ray_hit_tube(p0, direction, reach, radius, x_range):
    """Distance along a ray to where a sphere of radius ``reach`` first touches the tube (axis
    along x through y=z=0, x in ``x_range``), or inf on a miss.

    The tube is taken as the solid cylinder of radius ``radius + reach`` between the ends
    widened by ``reach``, so a sphere that comes at an open end or runs along the rim counts as
    a hit (conservative: it is then integrated step by step from there).
    """
    q0 = p0[1:]
    e = direction[1:]
    a = float(e @ e)
    b = float(q0 @ e)
    c = float(q0 @ q0) - (radius + reach) ** 2
    if a == 0.0:  # parallel to the axis: inside the cylinder for all t, or never
        if c > 0.0:
            return math.inf
        t_in, t_out = -math.inf, math.inf
    else:
        disc = b * b - a * c
        if disc < 0.0:
            return math.inf
        t_in, t_out = (-b - math.sqrt(disc)) / a, (-b + math.sqrt(disc)) / a
    x_in, x_out = ray_hit_slab_interval([p0[0]], [direction[0]], [x_range[0] - reach],
                                        [x_range[1] + reach])
    t_in, t_out = max(t_in, x_in), min(t_out, x_out)
    if t_in > t_out or t_out < 0.0:
        return math.inf
    return max(t_in, 0.0)


def ray_hit_plate(p0, direction, reach, point, normal, in_plane, half_extents):
    """Distance along a ray to where a sphere of radius ``reach`` first touches a finite
    rectangular plate facing ``normal``, or inf on a miss.

    ``in_plane`` is a (2, 3) array of the plate's in-plane unit axes, ``half_extents`` their
    half lengths (m). The plate is taken as the box of its rectangle widened by ``reach`` and
    ``reach`` either side of its plane, so a sphere that comes at the rim from the side, or
    grazes it, counts as a hit (conservative: it is then integrated step by step from there).
    """
    axes = np.vstack([in_plane, normal])
    half = np.append(np.asarray(half_extents, dtype=float) + reach, reach)
    t_in, t_out = ray_hit_slab_interval(axes @ (p0 - point), axes @ direction, -half, half)
    if t_in > t_out or t_out < 0.0:
        return math.inf
    return max(t_in, 0.0)


def within_widened_tube(points, reach, radius, x_range):
    """Bool array (n,): whether each point of ``points`` (n, 3) m lies inside the tube's solid
    cylinder widened by its ``reach`` (n,) m, as ray_hit_tube takes it (there its distance is 0)."""
    axial = points[:, 0]
    return (np.einsum("ij,ij->i", points[:, 1:], points[:, 1:]) <= (radius + reach) ** 2) & \
        (axial >= x_range[0] - reach) & (axial <= x_range[1] + reach)


def within_widened_plate(points, reach, point, normal, in_plane, half_extents):
    """Bool array (n,): whether each point of ``points`` (n, 3) m lies inside the plate's box
    widened by its ``reach`` (n,) m, as ray_hit_plate takes it (there its distance is 0)."""
    axes = np.vstack([in_plane, normal])
    half = np.append(np.asarray(half_extents, dtype=float), 0.0)[None, :] + reach[:, None]
    return np.all(np.abs((points - point) @ axes.T) <= half, axis=1)


def overlaps(point, reach, centres, radii):
    """Whether a sphere of radius ``reach`` at ``point`` overlaps any of the spheres."""
    if len(radii) == 0:
        return False
    d2 = np.einsum("ij,ij->i", centres - point, centres - point)
    return bool(np.any(d2 < (radii + reach) ** 2))


def parabola_first_hit(p0, v0, gravity, reach, chord_hit, front_s, upstream_dir, t_end, sag_m,
                       refinements=1):
    """A safe time just before the first possible contact on p0 + v0 t + g t^2/2, or inf.

    The parabola is cut into chords short enough that each bows at most ``sag_m`` from its
    chord (and runs at most ``sag_m`` ahead of or behind its chord's uniform time parameter);
    each chord is cast with the reach widened by that sag, so no contact is missed. Chords wholly
    upstream of every obstacle (upstream coordinate beyond ``front_s``) are skipped. That cast
    stops 1-4 ``sag_m`` short of the first contact; each of ``refinements`` casts again from there,
    over the next REFINE_WINDOW_SAGS sags of flight, with a sag REFINE_FACTOR times smaller. At
    the returned time the particle is clear of every obstacle and, after one refinement, at most
    ~0.4 ``sag_m`` from the first contact (without it 1-4; on the thick plate 3.5, 0.52 um, more
    than the 0.40 um a 2 m/s particle flies in a check there, so it touched one check later:
    docs/deposition.md, "How the scene skips work").

    Parameters
    ----------
    p0, v0 : (3,) arrays, m and m/s
    gravity : (3,) array, m/s^2
    reach : float, m
        Radius of the flying particle.
    chord_hit : callable (point, unit direction, reach) -> distance (m) or inf
    front_s : float, m
        Largest upstream coordinate (along ``upstream_dir``) any obstacle reaches.
    upstream_dir : (3,) array
        Unit vector against the flow.
    t_end : float, s
        Flight time after which the particle has left the domain.
    sag_m : float, m
    refinements : int
        Finer casts after the first (0: the first cast's time).

    Returns
    -------
    float
        Time (s) after leaving p0; 0 if it is already within reach; inf when nothing is hit
        before t_end.
    """
    g = float(np.linalg.norm(gravity))
    seg = t_end if g == 0.0 else min(t_end, math.sqrt(8.0 * sag_m / g))
    times = np.linspace(0.0, t_end, max(1, int(math.ceil(t_end / seg))) + 1)
    pts = p0 + np.outer(times, v0) + 0.5 * np.outer(times * times, gravity)
    s_pts = pts @ upstream_dir
    near = np.minimum(s_pts[:-1], s_pts[1:]) <= front_s + reach + 2.0 * sag_m
    for k in np.flatnonzero(near):
        chord = pts[k + 1] - pts[k]
        length = float(np.linalg.norm(chord))
        if length == 0.0:
            continue
        hit = chord_hit(pts[k], chord / length, reach + 2.0 * sag_m)
        if hit <= length:
            speed = float(np.linalg.norm(v0 + gravity * times[k]))
            t = times[k] + (times[k + 1] - times[k]) * hit / length - sag_m / max(speed, 1e-300)
            t = max(0.0, float(t))
            if t == 0.0 or refinements == 0:
                return t
            speed = float(np.linalg.norm(v0 + gravity * t))
            window = min(t_end - t, REFINE_WINDOW_SAGS * sag_m / max(speed, 1e-300))
            closer = parabola_first_hit(
                p0 + v0 * t + 0.5 * gravity * t * t, v0 + gravity * t, gravity, reach, chord_hit,
                front_s, upstream_dir, window, sag_m / REFINE_FACTOR, refinements - 1)
            # inf: the coarse cast's widened reach caught a near miss; its time stays safe
            return t + closer if closer < math.inf else t
    return math.inf
