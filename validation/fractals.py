"""Exact fractal test sets and profiles of known dimension, drawn with numpy only.

Every set is drawn into a square canvas of ``canvas_px`` x ``canvas_px`` pixels. Pixel (row r,
column c) covers [c, c+1) x [r, r+1) in pixel coordinates (x to the right, y down). A set is
defined on the unit square; ``size_px`` is the side of that square in pixels, ``shift_px`` moves
its centre away from the canvas centre and ``angle_deg`` rotates it about its centre, so the same
set can be placed on or off the pixel grid.

Digit sets (Sierpinski carpet, Sierpinski triangle, Vicsek) test each pixel centre against the
digits of its unit-square coordinates: grid-aligned (``size_px == canvas_px == base**level``) the
image is exact and box counts at sizes ``base**k`` are exact integers (8**k, 3**k, 5**k). Curves
(Koch, quadratic Koch, circle) are polylines drawn segment by segment (4-connected by default);
regions (Koch snowflake, disk, square) are filled polygons (even-odd rule at pixel centres).

Profiles: Weierstrass-Mandelbrot functions and fractional Brownian motion (Davies-Harte exact
synthesis), whose graphs have dimension D = 2 - H.
"""

import math

import numpy as np

# Exact dimensions of the sets below.
DIM_CARPET = math.log(8) / math.log(3)
DIM_TRIANGLE = math.log(3) / math.log(2)
DIM_VICSEK = math.log(5) / math.log(3)
DIM_KOCH = math.log(4) / math.log(3)
DIM_QUADRATIC_KOCH = 1.5
DIM_QUADRATIC_KOCH_1 = math.log(5) / math.log(3)
DIM_CANTOR_DUST = math.log(4) / math.log(3)
DIM_CARPET_4 = math.log(12) / math.log(4)


def _unit_coordinates(canvas_px, size_px, shift_px, angle_deg):
    """Unit-square coordinates (u, v) of every pixel centre, each shape (canvas_px, canvas_px)."""
    centre = canvas_px / 2.0
    c = (np.arange(canvas_px) + 0.5) - centre
    x = c[None, :] - shift_px[0]
    y = c[:, None] - shift_px[1]
    a = math.radians(angle_deg)
    # inverse rotation, then scale: the unit square [0, 1)^2 sits centred on the set's centre
    u = (math.cos(a) * x + math.sin(a) * y) / size_px + 0.5
    v = (-math.sin(a) * x + math.cos(a) * y) / size_px + 0.5
    return u, v


def _digit_set(base, level, excluded, canvas_px, size_px, shift_px, angle_deg):
    """Pixels whose centre lies in the unit square and whose base-``base`` digit pairs
    (first ``level`` digits) avoid ``excluded(dx, dy)`` at every level."""
    size_px = canvas_px if size_px is None else size_px
    u, v = _unit_coordinates(canvas_px, size_px, shift_px, angle_deg)
    inside = (u >= 0) & (u < 1) & (v >= 0) & (v < 1)
    n = base ** level
    iu = np.clip(np.floor(u * n), 0, n - 1).astype(np.int64)
    iv = np.clip(np.floor(v * n), 0, n - 1).astype(np.int64)
    keep = inside
    for _ in range(level):
        keep &= ~excluded(iu % base, iv % base)
        iu //= base
        iv //= base
    return keep


def sierpinski_carpet(level, canvas_px=None, size_px=None, shift_px=(0.0, 0.0), angle_deg=0.0):
    """Sierpinski carpet (D = log 8 / log 3) after ``level`` subdivisions, bool (n, n).

    ``canvas_px`` defaults to 3**level (grid-aligned: exact counts 8**k at box size 3**(level-k)).
    """
    canvas_px = 3 ** level if canvas_px is None else canvas_px
    return _digit_set(3, level, lambda dx, dy: (dx == 1) & (dy == 1), canvas_px, size_px,
                      shift_px, angle_deg)


def sierpinski_triangle(level, canvas_px=None, size_px=None, shift_px=(0.0, 0.0), angle_deg=0.0):
    """Sierpinski triangle as Pascal's triangle mod 2 (D = log 3 / log 2), bool (n, n).

    Pixel (r, c) of the grid-aligned image (``canvas_px`` = 2**level) is set when r & c == 0:
    exactly 3**k boxes of size 2**(level-k) are occupied.
    """
    canvas_px = 2 ** level if canvas_px is None else canvas_px
    return _digit_set(2, level, lambda dx, dy: (dx == 1) & (dy == 1), canvas_px, size_px,
                      shift_px, angle_deg)


def vicsek(level, canvas_px=None, size_px=None, shift_px=(0.0, 0.0), angle_deg=0.0):
    """Vicsek fractal, cross form (D = log 5 / log 3), bool (n, n); exact counts 5**k."""
    canvas_px = 3 ** level if canvas_px is None else canvas_px
    return _digit_set(3, level, lambda dx, dy: (dx != 1) & (dy != 1), canvas_px, size_px,
                      shift_px, angle_deg)


def carpet_4(level, canvas_px=None, size_px=None, shift_px=(0.0, 0.0), angle_deg=0.0):
    """Carpet of base 4 with the central 2 x 2 of every 4 x 4 removed (D = log 12 / log 4),
    bool (n, n); exact counts 12**k."""
    canvas_px = 4 ** level if canvas_px is None else canvas_px
    return _digit_set(4, level, lambda dx, dy: ((dx == 1) | (dx == 2)) & ((dy == 1) | (dy == 2)),
                      canvas_px, size_px, shift_px, angle_deg)


def cantor_dust(level, canvas_px=None, size_px=None, shift_px=(0.0, 0.0), angle_deg=0.0):
    """Cantor dust, the product of two middle-thirds Cantor sets (D = log 4 / log 3), bool
    (n, n); exact counts 4**k."""
    canvas_px = 3 ** level if canvas_px is None else canvas_px
    return _digit_set(3, level, lambda dx, dy: (dx == 1) | (dy == 1), canvas_px, size_px,
                      shift_px, angle_deg)


def _iterate_polyline(generator, level):
    """Vertices (complex, from 0 to 1) of the curve whose every segment is replaced ``level``
    times by ``generator`` (complex vertices from 0 to 1)."""
    gen = np.asarray(generator, dtype=complex)
    pts = np.array([0.0, 1.0], dtype=complex)
    for _ in range(level):
        start = pts[:-1, None]
        step = (pts[1:] - pts[:-1])[:, None]
        new = (start + step * gen[None, :-1]).ravel()
        pts = np.append(new, pts[-1])
    return pts


_KOCH = [0, 1 / 3, 0.5 + 1j * math.sqrt(3) / 6, 2 / 3, 1]
_QUADRATIC_KOCH = [0, 0.25, 0.25 + 0.25j, 0.5 + 0.25j, 0.5, 0.5 - 0.25j, 0.75 - 0.25j, 0.75, 1]
_QUADRATIC_KOCH_1 = [0, 1 / 3, 1 / 3 + 1j / 3, 2 / 3 + 1j / 3, 2 / 3, 1]


def _centred(pts):
    """Move vertices so their bounding box is centred on (0.5, 0.5)."""
    return pts + (0.5 + 0.5j) - ((pts.real.min() + pts.real.max()) / 2
                                  + 1j * (pts.imag.min() + pts.imag.max()) / 2)


def koch_vertices(level):
    """Koch curve of unit span (complex, 4**level + 1 vertices), its bounding box centred on
    (0.5, 0.5); bumps towards +imaginary."""
    return _centred(_iterate_polyline(_KOCH, level))


def quadratic_koch_vertices(level):
    """Quadratic Koch curve, type 2 (D = 1.5), of unit span (complex, 8**level + 1 vertices),
    centred on (0.5, 0.5)."""
    return _centred(_iterate_polyline(_QUADRATIC_KOCH, level))


def koch_angle_vertices(level, angle_deg):
    """Koch curve whose bump rises at ``angle_deg`` (60 is the Koch curve), of unit span,
    centred on (0.5, 0.5), complex, 4**level + 1 vertices. Its four segments have length
    r = 1 / (2 + 2 cos angle): D = log 4 / log(1 / r) (self-avoiding below 90 degrees)."""
    a = math.radians(angle_deg)
    r = 1.0 / (2.0 + 2.0 * math.cos(a))
    generator = [0, r, 0.5 + 1j * r * math.sin(a), 1 - r, 1]
    return _centred(_iterate_polyline(generator, level))


def koch_angle_dimension(angle_deg):
    """D = log 4 / log(2 + 2 cos angle) of ``koch_angle_vertices``."""
    return math.log(4) / math.log(2.0 + 2.0 * math.cos(math.radians(angle_deg)))


def quadratic_koch1_vertices(level):
    """Quadratic Koch curve, type 1 (D = log 5 / log 3), of unit span (complex, 5**level + 1
    vertices), centred on (0.5, 0.5); bumps towards +imaginary."""
    return _centred(_iterate_polyline(_QUADRATIC_KOCH_1, level))


def minkowski_island_vertices(level):
    """Closed Minkowski island: a square whose sides are quadratic Koch curves of type 2
    (boundary D = 1.5), complex, 4 * 8**level vertices (first not repeated), inside the unit
    square, centred on (0.5, 0.5)."""
    corners = np.array([0, 1j, 1 + 1j, 1])  # clockwise in (x, y down): the bumps point out
    edge = _iterate_polyline(_QUADRATIC_KOCH, level)[:-1]
    pts = np.concatenate([corners[i] + (corners[(i + 1) % 4] - corners[i]) * edge
                          for i in range(4)])
    width = max(np.ptp(pts.real), np.ptp(pts.imag))
    return _centred(pts / width)


def snowflake_vertices(level):
    """Closed Koch snowflake (complex, 3 * 4**level vertices, first not repeated), inside the
    unit square, centred on (0.5, 0.5)."""
    corners = np.exp(1j * (math.pi / 2 + np.array([0, 2, 4]) * math.pi / 3)) / math.sqrt(3)
    edge = _iterate_polyline(_KOCH, level)[:-1]
    # the bump of a Koch curve from a to b points left of a->b; going clockwise puts it outside
    sides = []
    for i in range(3):
        a, b = corners[-i % 3], corners[(-i - 1) % 3]
        sides.append(a + (b - a) * edge)
    pts = np.concatenate(sides)
    width = max(np.ptp(pts.real), np.ptp(pts.imag))
    return _centred(pts / width)


def circle_vertices(n_vertices=4096):
    """Circle of diameter 1 centred on (0.5, 0.5), closed (complex, n_vertices + 1)."""
    t = np.linspace(0.0, 2 * math.pi, n_vertices + 1)
    return 0.5 + 0.5j + 0.5 * np.exp(1j * t)


def square_vertices():
    """The unit square, closed (complex, 5 vertices)."""
    return np.array([0, 1, 1 + 1j, 1j, 0], dtype=complex)


def to_pixels(vertices, canvas_px, size_px, shift_px=(0.0, 0.0), angle_deg=0.0):
    """Map unit-square vertices (complex) to pixel coordinates, float (n, 2) of (x, y).

    The unit square becomes a square of side ``size_px`` centred on the canvas centre plus
    ``shift_px``, rotated by ``angle_deg`` about its centre (the inverse of the map the digit
    sets use, so both kinds of set are placed alike).
    """
    z = (np.asarray(vertices) - (0.5 + 0.5j)) * size_px * np.exp(1j * math.radians(angle_deg))
    z = z + canvas_px / 2.0 + shift_px[0] + 1j * (canvas_px / 2.0 + shift_px[1])
    return np.column_stack([z.real, z.imag])


def draw_polyline(shape, xy, connectivity=4):
    """Draw a polyline as 1-px segments, bool ``shape``.

    A DDA samples each segment once per pixel step along its major axis, rounded to pixel
    indices (an 8-connected line); with ``connectivity=4`` the corner pixel of every diagonal
    step is added, the digital curve that covers like the continuous one under box counting
    (the same rule as ``analysis.contours.four_connected``, written apart so that the test
    sets do not depend on the code they test).

    ``xy`` : float (n, 2) of (x, y) in pixel coordinates (pixel (r, c) spans [c, c+1) x [r, r+1)).
    Points outside the canvas are dropped.
    """
    if connectivity not in (4, 8):
        raise ValueError("connectivity must be 4 or 8, got %r" % (connectivity,))
    xy = np.asarray(xy, dtype=float) - 0.5  # pixel centres at integer coordinates
    d = np.diff(xy, axis=0)
    steps = np.maximum(np.ceil(np.abs(d).max(axis=1)), 1).astype(np.int64)
    seg = np.repeat(np.arange(len(d)), steps)
    first = np.cumsum(steps) - steps
    t = (np.arange(steps.sum()) - np.repeat(first, steps)) / np.repeat(steps, steps)
    pts = xy[seg] + d[seg] * t[:, None]
    pts = np.vstack([pts, xy[-1:]])
    pix = np.rint(pts).astype(np.int64)
    if connectivity == 4:
        # the corner (x1, y0) of each diagonal step joins the two pixels by an edge
        step = np.diff(pix, axis=0)
        diagonal = (step[:, 0] != 0) & (step[:, 1] != 0)
        pix = np.vstack([pix, np.column_stack([pix[1:][diagonal, 0], pix[:-1][diagonal, 1]])])
    col, row = pix[:, 0], pix[:, 1]
    ok = (row >= 0) & (row < shape[0]) & (col >= 0) & (col < shape[1])
    out = np.zeros(shape, dtype=bool)
    out[row[ok], col[ok]] = True
    return out


def fill_polygon(shape, xy):
    """Fill a closed polygon (even-odd rule, tested at pixel centres), bool ``shape``.

    ``xy`` : float (n, 2) of (x, y) vertices in pixel coordinates; the last vertex connects to
    the first. Scanline fill: each row's crossings with the edges are sorted and paired.
    """
    xy = np.asarray(xy, dtype=float)
    x0, y0 = xy[:, 0], xy[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    lo, hi = np.minimum(y0, y1), np.maximum(y0, y1)
    # rows whose centre y = r + 0.5 lies in [lo, hi) of an edge (half-open: vertices count once)
    r_first = np.ceil(lo - 0.5).astype(np.int64)
    r_last = np.ceil(hi - 0.5).astype(np.int64) - 1
    n = np.maximum(r_last - r_first + 1, 0)
    edge = np.repeat(np.arange(len(xy)), n)
    row = np.repeat(r_first, n) + (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n))
    yc = row + 0.5
    t = (yc - y0[edge]) / (y1[edge] - y0[edge])
    xc = x0[edge] + t * (x1[edge] - x0[edge])
    order = np.lexsort((xc, row))
    row, xc = row[order], xc[order]
    # pixels with centre x = c + 0.5 in [x_enter, x_leave) of each pair
    c_in = np.ceil(xc[0::2] - 0.5).astype(np.int64)
    c_out = np.ceil(xc[1::2] - 0.5).astype(np.int64)
    r = row[0::2]
    h, w = shape
    ok = (r >= 0) & (r < h)
    r, c_in, c_out = r[ok], np.clip(c_in[ok], 0, w), np.clip(c_out[ok], 0, w)
    diff = np.zeros((h, w + 1), dtype=np.int32)
    np.add.at(diff, (r, c_in), 1)
    np.add.at(diff, (r, c_out), -1)
    return np.cumsum(diff[:, :w], axis=1) > 0


def weierstrass_mandelbrot(n_samples, dimension, rng, gamma=1.5, max_frequency=None):
    """Weierstrass-Mandelbrot function on [0, 1) with random phases, float (n_samples,).

    W(t) = sum_n gamma**(-(2 - D) n) [cos(phi_n) - cos(2 pi gamma**n t + phi_n)], summed over
    frequencies gamma**n from below 1/(extent) to 8 times the sampling rate (default), so the
    sampled graph carries the function's roughness at every sampled scale (the omitted tail
    above that is smaller than the terms kept by gamma**(-(2-D)) per term). With
    ``max_frequency`` (cycles over the profile) the sum stops there: the profile is smooth over
    fewer than n_samples / max_frequency samples, its finest detail.
    """
    t = np.arange(n_samples) / n_samples
    n_lo = -4
    top = 8 * n_samples if max_frequency is None else max_frequency
    n_hi = int(math.floor(math.log(top) / math.log(gamma) + 1e-9)) if max_frequency else \
        int(math.ceil(math.log(top) / math.log(gamma)))
    h = np.zeros(n_samples)
    for k in range(n_lo, n_hi + 1):
        phi = rng.uniform(0, 2 * math.pi)
        f = gamma ** k
        h += f ** (-(2 - dimension)) * (math.cos(phi) - np.cos(2 * math.pi * f * t + phi))
    return h


def fbm(n_samples, dimension, rng):
    """Fractional Brownian motion with Hurst exponent H = 2 - D, float (n_samples,).

    Davies-Harte: exact Gaussian fractional noise by circulant embedding of its autocovariance,
    summed into the motion (sample spacing 1, so the scale is arbitrary: D does not depend on it).
    """
    hurst = 2.0 - dimension
    if not 0.0 < hurst < 1.0:
        raise ValueError("fbm: dimension must lie in (1, 2), got %g" % dimension)
    n = n_samples
    k = np.arange(n + 1, dtype=float)
    gamma = 0.5 * (np.abs(k + 1) ** (2 * hurst) - 2 * np.abs(k) ** (2 * hurst)
                   + np.abs(k - 1) ** (2 * hurst))
    row = np.concatenate([gamma, gamma[-2:0:-1]])
    eig = np.fft.fft(row).real
    # the embedding is non-negative definite for fractional Gaussian noise (Craigmile 2003)
    eig = np.clip(eig, 0.0, None)
    m = len(row)
    z = rng.standard_normal(m) + 1j * rng.standard_normal(m)
    noise = np.fft.fft(np.sqrt(eig / m) * z).real[:n]
    return np.concatenate([[0.0], np.cumsum(noise)])[:n]


# The exact sets by name, for drawing at a chosen number of pixels per finest element:
# name -> (exact D, kind, make). Kinds: "digit" (make(level, canvas_px, size_px, shift_px,
# angle_deg), sampled at pixel centres; its finest element is a cell of side base**-level),
# "curve" (open polyline of make(level)), "outline" (closed polygon make(level) drawn as a
# line), "region" (the same polygon filled: its boundary is the fractal), "smooth" (make() a
# polygon of no finest element: circle, disk, square; the level is ignored).
EXACT_SETS = {  # name: (D, kind, make, scale of one level)
    "Sierpinski carpet": (DIM_CARPET, "digit", sierpinski_carpet, 3),
    "Sierpinski triangle": (DIM_TRIANGLE, "digit", sierpinski_triangle, 2),
    "Vicsek": (DIM_VICSEK, "digit", vicsek, 3),
    "Cantor dust": (DIM_CANTOR_DUST, "digit", cantor_dust, 3),
    "carpet of base 4": (DIM_CARPET_4, "digit", carpet_4, 4),
    "Koch curve": (DIM_KOCH, "curve", koch_vertices, 3),
    "quadratic Koch curve": (DIM_QUADRATIC_KOCH, "curve", quadratic_koch_vertices, 4),
    "quadratic Koch curve type 1": (DIM_QUADRATIC_KOCH_1, "curve", quadratic_koch1_vertices, 3),
    "Koch curve of 75 degrees": (koch_angle_dimension(75.0), "curve",
                                 lambda level: koch_angle_vertices(level, 75.0),
                                 2.0 + 2.0 * math.cos(math.radians(75.0))),
    "Koch snowflake, outline": (DIM_KOCH, "outline", snowflake_vertices, 3),
    "Koch snowflake, filled": (DIM_KOCH, "region", snowflake_vertices, 3),
    "Minkowski island, outline": (DIM_QUADRATIC_KOCH, "outline", minkowski_island_vertices, 4),
    "Minkowski island, filled": (DIM_QUADRATIC_KOCH, "region", minkowski_island_vertices, 4),
    "circle": (1.0, "smooth", lambda level: circle_vertices(8192), None),
    "disk": (2.0, "smooth", lambda level: circle_vertices(8192), None),
    "square": (2.0, "smooth", lambda level: square_vertices(), None),
}


def finest_element(name, level):
    """Side of the finest element of ``EXACT_SETS[name]`` at ``level``, in units of the unit
    square the set is drawn in: a digit set's cell, a polyline's shortest segment."""
    _, kind, make, scale = EXACT_SETS[name]
    if kind == "digit":
        return float(scale) ** -level
    if kind == "smooth":
        return 1.0
    return float(np.abs(np.diff(make(level))).min())


def draw_exact_set(name, px_per_element, canvas_px, angle_deg=0.0, shift_px=(0.0, 0.0)):
    """``EXACT_SETS[name]`` drawn at the finest level whose elements are ``px_per_element`` px
    and that still fits the canvas rotated by ``angle_deg`` and moved by ``shift_px``.

    The set's unit square becomes ``px_per_element / finest_element(level)`` px: exactly that
    many pixels per finest element (below 1: a level finer than the pixels). Smooth sets are
    drawn at 90 % of what fits.

    Returns
    -------
    image : ndarray of bool, shape (canvas_px, canvas_px)
        The set ("region" kind: the filled polygon).
    level : int
        The level drawn (0 for smooth sets).
    size_px : float
        Side of the set's unit square, px.
    """
    _, kind, make, _ = EXACT_SETS[name]
    a = math.radians(angle_deg)
    room = (canvas_px - 2.0 * max(abs(shift_px[0]), abs(shift_px[1])) - 4.0) / (
        abs(math.cos(a)) + abs(math.sin(a)))  # the rotated unit square's side that fits
    if kind == "smooth":
        level, size = 0, 0.9 * room
    else:
        level = 1
        while px_per_element / finest_element(name, level + 1) <= room:
            level += 1
        size = px_per_element / finest_element(name, level)
        if size > room:
            raise ValueError("%s at %g px per element does not fit a %d px canvas"
                             % (name, px_per_element, canvas_px))
    shape = (canvas_px, canvas_px)
    if kind == "digit":
        return make(level, canvas_px, size, shift_px, angle_deg), level, size
    xy = to_pixels(make(level), canvas_px, size, shift_px, angle_deg)
    if kind == "curve" or (kind == "smooth" and name == "circle"):
        return draw_polyline(shape, xy), level, size
    if kind == "outline":
        return draw_polyline(shape, np.vstack([xy, xy[:1]])), level, size
    return fill_polygon(shape, xy), level, size
