"""Sphere packings: reading them from files, and small synthetic ones.

A packing is three arrays: ``ids`` (n,) int, ``centres_m`` (n, 3) float in metres and
``radii_m`` (n,) float in metres. Two file formats are read:

- the project's ``packing.csv``: a header naming at least the columns ``x,y,z,r`` (``id``
  optional, any order, extra columns ignored), one sphere a line, SI units;
- a LIGGGHTS/LAMMPS dump: ``ITEM: ATOMS id ... x y z ... radius`` (the last snapshot is read).

Every read is checked: missing columns, unparsable or non-finite numbers and non-positive radii
are refused with a ``ValueError`` naming the file and the line.

The synthetic packings (regular lattices, ballistic deposits) serve the tests and the benchmarks:
their geometry is known, so the analysis can be checked against exact values.
"""

import math
import os
from dataclasses import dataclass

import numpy as np

from core.jsonfile import atomic_path

REQUIRED_COLUMNS = ("x", "y", "z", "r")


@dataclass(frozen=True)
class Packing:
    """Spheres: ``ids`` (n,) int, ``centres_m`` (n, 3) m, ``radii_m`` (n,) m."""

    ids: np.ndarray
    centres_m: np.ndarray
    radii_m: np.ndarray

    def __len__(self):
        return len(self.radii_m)


def _parse_rows(path, lines, first_lineno, columns, wanted):
    """Parse whitespace/comma separated data lines into a float array of the ``wanted`` columns.

    ``lines`` are the data lines, the first of which is line ``first_lineno`` (1-based) of
    ``path``; ``columns`` names every field of a line. Blank lines are skipped.
    """
    index = [columns.index(name) for name in wanted]
    rows = []
    for k, line in enumerate(lines):
        text = line.strip()
        if not text:
            continue
        fields = text.replace(",", " ").split()
        lineno = first_lineno + k
        if len(fields) != len(columns):
            raise ValueError("%s line %d: %d fields, the header names %d (%s)"
                             % (path, lineno, len(fields), len(columns), ",".join(columns)))
        try:
            values = [float(fields[i]) for i in index]
        except ValueError:
            raise ValueError("%s line %d: not a number in %r; columns %s must be numbers"
                             % (path, lineno, text, ",".join(wanted))) from None
        for name, value in zip(wanted, values):
            if not math.isfinite(value):
                raise ValueError("%s line %d: %s=%s; every value must be finite"
                                 % (path, lineno, name, fields[columns.index(name)]))
        if values[wanted.index("r")] <= 0.0:
            raise ValueError("%s line %d: radius r=%s; radii must be > 0"
                             % (path, lineno, fields[columns.index("r")]))
        rows.append(values)
    if not rows:
        raise ValueError("%s: no spheres after the header (line %d)" % (path, first_lineno - 1))
    return np.array(rows, dtype=float)


def _packing_from_table(table, wanted):
    ids = (table[:, wanted.index("id")].astype(np.int64) if "id" in wanted
           else np.arange(len(table), dtype=np.int64))
    centres = np.ascontiguousarray(table[:, [wanted.index(c) for c in "xyz"]])
    return Packing(ids, centres, np.ascontiguousarray(table[:, wanted.index("r")]))


def read_csv(path):
    """Read a ``packing.csv``: header with columns ``x,y,z,r`` (``id`` optional), SI units.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Packing
        Spheres in file order; ids 0..n-1 when the file has no ``id`` column.
    """
    with open(path) as fh:
        lines = fh.read().splitlines()
    head = 0
    while head < len(lines) and (not lines[head].strip() or lines[head].lstrip().startswith("#")):
        head += 1
    if head == len(lines):
        raise ValueError("%s: empty file; expected a header naming columns id,x,y,z,r" % path)
    columns = [c.strip().lower() for c in lines[head].replace(",", " ").split()]
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise ValueError("%s line %d: header %r lacks column(s) %s; required x,y,z,r (id optional)"
                         % (path, head + 1, lines[head].strip(), ",".join(missing)))
    wanted = (["id"] if "id" in columns else []) + list(REQUIRED_COLUMNS)
    table = _parse_rows(path, lines[head + 1:], head + 2, columns, wanted)
    return _packing_from_table(table, wanted)


def read_liggghts_dump(path):
    """Read the last snapshot of a LIGGGHTS/LAMMPS dump with ``ITEM: ATOMS ... x y z ... radius``.

    Unscaled coordinates ``x y z`` and a ``radius`` column (or ``diameter``) are required; ``id``
    is used when present. Returns a ``Packing`` of the snapshot's atoms in file order.
    """
    with open(path) as fh:
        lines = fh.read().splitlines()
    starts = [k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS")]
    if not starts:
        raise ValueError("%s: no 'ITEM: ATOMS' line; expected a LIGGGHTS dump" % path)
    k = starts[-1]
    columns = lines[k].split()[2:]
    if "radius" not in columns and "diameter" in columns:
        columns = ["radius_from_diameter" if c == "diameter" else c for c in columns]
    renamed = ["r" if c in ("radius", "radius_from_diameter") else c for c in columns]
    missing = [c for c in ("x", "y", "z", "radius") if
               (c if c != "radius" else "r") not in renamed]
    if missing:
        raise ValueError("%s line %d: ATOMS columns %s lack %s; required x y z radius "
                         "(unscaled coordinates)" % (path, k + 1, " ".join(columns),
                                                     ",".join(missing)))
    end = next((j for j in range(k + 1, len(lines)) if lines[j].startswith("ITEM:")), len(lines))
    wanted = (["id"] if "id" in renamed else []) + list(REQUIRED_COLUMNS)
    table = _parse_rows(path, lines[k + 1:end], k + 2, renamed, wanted)
    if "radius_from_diameter" in columns:
        table[:, wanted.index("r")] *= 0.5
    return _packing_from_table(table, wanted)


def read_packing(path):
    """Read a packing file: a LIGGGHTS dump if it starts with ``ITEM:``, else a packing CSV."""
    if not os.path.isfile(path):
        raise ValueError("%s: no such file; expected a packing.csv (id,x,y,z,r) or a LIGGGHTS dump"
                         % path)
    with open(path) as fh:
        first = fh.readline()
    if first.startswith("ITEM:"):
        return read_liggghts_dump(path)
    return read_csv(path)


def write_csv(path, packing):
    """Write ``packing`` as ``id,x,y,z,r`` with full precision (%.17g), atomically."""
    table = np.column_stack([packing.ids, packing.centres_m, packing.radii_m])
    with atomic_path(path) as tmp:
        np.savetxt(tmp, table, fmt=["%d"] + ["%.17g"] * 4, delimiter=",", header="id,x,y,z,r",
                   comments="")


def contact_pairs(centres_m, radii_m, rel_tol=1e-3):
    """Pairs of spheres that overlap or touch.

    Parameters
    ----------
    centres_m : (n, 3) float
    radii_m : (n,) float
    rel_tol : float
        A pair is in contact when its centre distance is at most (r_i + r_j)(1 + rel_tol): the
        tolerance admits touching pairs whose distance was rounded in a file (%.6g exports
        shift a touching pair by ~1e-6 relative).

    Returns
    -------
    i, j : (k,) int
        Indices with i < j.
    distance_m : (k,) float
        Centre distances, m.
    """
    from scipy.spatial import cKDTree

    if len(radii_m) < 2:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    reach = 2.0 * float(np.max(radii_m)) * (1.0 + rel_tol)
    pairs = cKDTree(centres_m).query_pairs(reach, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dist = np.linalg.norm(centres_m[i] - centres_m[j], axis=1)
    close = dist <= (radii_m[i] + radii_m[j]) * (1.0 + rel_tol)
    return i[close], j[close], dist[close]



def connected_to(centres_m, radii_m, seeds, gap_fraction):
    """Spheres joined to a seed sphere by a chain of contacts.

    Parameters
    ----------
    centres_m : (n, 3) float
    radii_m : (n,) float
    seeds : (n,) bool
        The spheres the chains start from (those touching the target).
    gap_fraction : float
        Two spheres are in contact when the gap between their surfaces is at most this
        fraction of the smaller radius (overlapping pairs have a negative gap).

    Returns
    -------
    (n,) bool
        True for every sphere in a cluster of contacts that holds a seed. Cost O(n log n): the
        pairs from a k-d tree, the clusters from the graph's connected components.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = len(radii_m)
    seeds = np.asarray(seeds, bool)
    if n < 2:
        return seeds.copy()
    reach = float(np.max(radii_m)) * (2.0 + gap_fraction)
    pairs = cKDTree(centres_m).query_pairs(reach, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    gap = (np.linalg.norm(centres_m[i] - centres_m[j], axis=1) - radii_m[i] - radii_m[j])
    touch = gap <= gap_fraction * np.minimum(radii_m[i], radii_m[j])
    graph = coo_matrix((np.ones(np.count_nonzero(touch)), (i[touch], j[touch])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    return np.isin(label, np.unique(label[seeds]))


def subset(packing, keep):
    """The spheres of ``packing`` where ``keep`` (n,) bool is True, as a Packing."""
    return Packing(packing.ids[keep], packing.centres_m[keep], packing.radii_m[keep])


def coordination_number(centres_m, radii_m, rel_tol=1e-3, counted=None):
    """Mean number of sphere contacts per sphere (``contact_pairs``), over ``counted`` spheres.

    ``counted`` is a bool mask (default all): each counted sphere's contacts with any sphere
    are averaged, so spheres near a cut boundary can be left out without losing their partners.
    """
    counted = np.ones(len(radii_m), bool) if counted is None else np.asarray(counted, bool)
    if not counted.any():
        raise ValueError("no spheres to count contacts of")
    i, j, _ = contact_pairs(centres_m, radii_m, rel_tol)
    contacts = np.bincount(i, minlength=len(radii_m)) + np.bincount(j, minlength=len(radii_m))
    return float(np.mean(contacts[counted]))


# --- synthetic packings ---------------------------------------------------------------------

# Lattice sites in the unit cube cell and the touching radius over the cell edge a.
LATTICES = {
    "sc": (np.array([[0.0, 0.0, 0.0]]), 0.5),
    "bcc": (np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]), math.sqrt(3.0) / 4.0),
    "fcc": (np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]]),
            math.sqrt(2.0) / 4.0),
}


def lattice_packing(kind, cell_m, cells, radius_m=None, origin_m=(0.0, 0.0, 0.0)):
    """Spheres on a cubic lattice: simple cubic, body- or face-centred.

    Parameters
    ----------
    kind : {"sc", "bcc", "fcc"}
    cell_m : float
        Edge a of the cubic cell, m.
    cells : (3,) ints
        Cells along x, y, z; sites at ``origin + a * (i + site)`` for i in range(cells).
    radius_m : float, optional
        Sphere radius, m; default the touching radius (a/2, sqrt(3)a/4, sqrt(2)a/4).
    origin_m : (3,) floats
        Position of the first site, m.

    Returns
    -------
    Packing
    """
    if kind not in LATTICES:
        raise ValueError("lattice %r: allowed %s" % (kind, "|".join(LATTICES)))
    sites, touching = LATTICES[kind]
    grid = np.stack(np.meshgrid(*[np.arange(n) for n in cells], indexing="ij"), -1).reshape(-1, 3)
    centres = (grid[:, None, :] + sites[None, :, :]).reshape(-1, 3) * cell_m + np.asarray(origin_m)
    radius = touching * cell_m if radius_m is None else radius_m
    n = len(centres)
    return Packing(np.arange(n), centres, np.full(n, float(radius)))


def ballistic_deposit(n, radius_range_m, target, seed=0):
    """Random sequential ballistic deposit: spheres fall along -z and stick where they first touch.

    Each sphere (radius uniform in ``radius_range_m``) starts above the target at a uniformly
    random (x, y) over the target's footprint and falls straight down until it touches the target
    or a sphere already placed, where it stays (no rolling): a porous, dendritic deposit.

    Parameters
    ----------
    n : int
        Number of spheres.
    radius_range_m : (2,) floats
        Smallest and largest radius, m.
    target : dict
        scene.json ``target``: a plate with normal +z (``point``, ``x_range``, ``y_range``) or a
        tube along x (``axis_point``, ``radius``, ``x_range``).
    seed : int

    Returns
    -------
    Packing
    """
    rng = np.random.default_rng(seed)
    r_lo, r_hi = radius_range_m
    radii = rng.uniform(r_lo, r_hi, n)
    x0, x1 = target["x_range"]
    if target["type"] == "plate":
        y0, y1 = target["y_range"]
        floor_z = target["point"][2]
    else:
        axis_y, axis_z = target["axis_point"][1], target["axis_point"][2]
        tube_r = target["radius"]
        y0, y1 = axis_y - tube_r, axis_y + tube_r
    xs = rng.uniform(x0, x1, n)
    ys = rng.uniform(y0, y1, n)
    centres = np.empty((n, 3))
    cell = 2.0 * r_hi
    columns = {}  # (i, j) column of the xy grid -> list of sphere indices in it
    for k in range(n):
        x, y, r = xs[k], ys[k], radii[k]
        if target["type"] == "plate":
            z = floor_z + r
        else:
            dy = y - axis_y
            z = axis_z + math.sqrt(max((tube_r + r) ** 2 - dy * dy, 0.0))
        ci, cj = int(math.floor(x / cell)), int(math.floor(y / cell))
        near = [j for di in (-1, 0, 1) for dj in (-1, 0, 1)
                for j in columns.get((ci + di, cj + dj), ())]
        if near:
            near = np.array(near)
            reach = (radii[near] + r) ** 2 - ((centres[near, 0] - x) ** 2
                                               + (centres[near, 1] - y) ** 2)
            hit = reach > 0.0
            if hit.any():
                z = max(z, float(np.max(centres[near[hit], 2] + np.sqrt(reach[hit]))))
        centres[k] = (x, y, z)
        columns.setdefault((ci, cj), []).append(k)
    return Packing(np.arange(n), centres, radii)
