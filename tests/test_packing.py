"""Packing files (packing.csv, LIGGGHTS dumps), contacts and the synthetic packings."""

import math

import numpy as np
import pytest

from analysis.packing import (Packing, ballistic_deposit, contact_pairs, coordination_number,
                              lattice_packing, read_csv, read_liggghts_dump, read_packing,
                              write_csv)


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_csv_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(3)
    packing = Packing(np.arange(50) + 7, rng.normal(size=(50, 3)) * 1e-4,
                      rng.uniform(1e-5, 3e-5, 50))
    path = str(tmp_path / "packing.csv")
    write_csv(path, packing)
    back = read_packing(path)
    np.testing.assert_array_equal(back.ids, packing.ids)
    np.testing.assert_array_equal(back.centres_m, packing.centres_m)  # %.17g round-trips
    np.testing.assert_array_equal(back.radii_m, packing.radii_m)


@pytest.mark.parametrize("text, ids", [
    ("id,x,y,z,r\n5,1,2,3,0.5\n6,4,5,6,0.25\n", [5, 6]),
    ("r,z,y,x,extra\n0.5,3,2,1,9\n0.25,6,5,4,9\n", [0, 1]),   # any order, extra columns, no id
    ("# comment\n\nx y z r id\n1 2 3 0.5 5\n\n4 5 6 0.25 6\n", [5, 6]),
])
def test_csv_columns_are_found_by_name(tmp_path, text, ids):
    packing = read_csv(_write(tmp_path, "p.csv", text))
    np.testing.assert_array_equal(packing.ids, ids)
    np.testing.assert_array_equal(packing.centres_m, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(packing.radii_m, [0.5, 0.25])


@pytest.mark.parametrize("text, words", [
    ("id,x,y,r\n1,0,0,1\n", ["line 1", "lacks column(s) z"]),
    ("id,x,y,z,r\n1,0,0,0,1\n2,0,nan,0,1\n", ["line 3", "y=nan", "finite"]),
    ("id,x,y,z,r\n1,0,0,0,1\n2,0,0,0,inf\n", ["line 3", "r=inf"]),
    ("id,x,y,z,r\n1,0,0,0,0\n", ["line 2", "r=0", "> 0"]),
    ("id,x,y,z,r\n1,0,0,0,-1e-5\n", ["line 2", "r=-1e-5"]),
    ("id,x,y,z,r\n1,0,0,0,1\n1,0,abc,0,1\n", ["line 3", "not a number"]),
    ("id,x,y,z,r\n1,0,0,0\n", ["line 2", "4 fields"]),
    ("id,x,y,z,r\n", ["no spheres"]),
    ("", ["empty file"]),
])
def test_bad_csv_is_refused_naming_file_and_line(tmp_path, text, words):
    path = _write(tmp_path, "bad.csv", text)
    with pytest.raises(ValueError) as info:
        read_packing(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(path)
    for word in words:
        assert word in message


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        read_packing(str(tmp_path / "nothing.csv"))


DUMP = """ITEM: TIMESTEP
0
ITEM: NUMBER OF ATOMS
1
ITEM: BOX BOUNDS ff ff ff
0 1
0 1
0 1
ITEM: ATOMS id type x y z radius
1 1 9 9 9 0.1
ITEM: TIMESTEP
100
ITEM: NUMBER OF ATOMS
2
ITEM: BOX BOUNDS ff ff ff
0 1
0 1
0 1
ITEM: ATOMS id type x y z vx vy vz {size}
3 1 0.1 0.2 0.3 0 0 0 {a}
4 1 0.4 0.5 0.6 0 0 0 {b}
"""


@pytest.mark.parametrize("size, a, b", [("radius", "0.01", "0.02"), ("diameter", "0.02", "0.04")])
def test_liggghts_dump_last_snapshot(tmp_path, size, a, b):
    path = _write(tmp_path, "dump.liggghts", DUMP.format(size=size, a=a, b=b))
    packing = read_packing(path)
    np.testing.assert_array_equal(packing.ids, [3, 4])
    np.testing.assert_array_equal(packing.centres_m, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    np.testing.assert_allclose(packing.radii_m, [0.01, 0.02], rtol=1e-15)


@pytest.mark.parametrize("header, row, words", [
    ("ITEM: ATOMS id type xs ys zs radius", "1 1 0 0 0 1", ["line 19", "lack x,y,z"]),
    ("ITEM: ATOMS id type x y z", "1 1 0 0 0", ["line 19", "lack radius"]),
    ("ITEM: ATOMS id x y z radius", "1 0 0 0 -2", ["line 20", "r=-2"]),
])
def test_bad_liggghts_dump_is_refused(tmp_path, header, row, words):
    text = DUMP.split("ITEM: ATOMS id type x y z vx")[0] + header + "\n" + row + "\n"
    path = _write(tmp_path, "dump", text)
    with pytest.raises(ValueError) as info:
        read_liggghts_dump(path)
    for word in words:
        assert word in str(info.value)


@pytest.mark.parametrize("kind, neighbours", [("sc", 6), ("bcc", 8), ("fcc", 12)])
def test_lattice_coordination_is_exact(kind, neighbours):
    packing = lattice_packing(kind, 1e-4, (6, 6, 6))
    # Count only spheres a full cell away from the lattice's faces: they have all neighbours.
    inner = np.all((packing.centres_m >= 1e-4) & (packing.centres_m <= 4.5e-4), axis=1)
    assert coordination_number(packing.centres_m, packing.radii_m, counted=inner) == neighbours


def test_contact_tolerance_admits_rounded_touching_pairs():
    centres = np.array([[0.0, 0, 0], [2e-5 * (1 + 5e-7), 0, 0], [4.1e-5, 0, 0]])
    i, j, dist = contact_pairs(centres, np.full(3, 1e-5), rel_tol=1e-6)
    assert list(zip(i, j)) == [(0, 1)]
    i, j, dist = contact_pairs(centres, np.full(3, 1e-5), rel_tol=0.0)
    assert len(i) == 0


@pytest.mark.parametrize("target", [
    {"type": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "x_range": [0, 4e-4],
     "y_range": [-4e-4, 4e-4]},
    {"type": "tube", "axis_point": [0, 0, 0], "axis_dir": [1, 0, 0], "radius": 5e-4,
     "x_range": [0, 4e-4]},
])
def test_ballistic_deposit_spheres_rest_on_contact_without_overlap(target):
    packing = ballistic_deposit(300, (1e-5, 2e-5), target, seed=2)
    c, r = packing.centres_m, packing.radii_m
    dist = np.linalg.norm(c[:, None] - c[None], axis=2)
    gap = dist - (r[:, None] + r[None])
    np.fill_diagonal(gap, np.inf)
    # Contact heights come from a square root of differences of squares: a relative error of a
    # few 1e-16 of the coordinates (~1e-4 m) shows up as ~1e-18..1e-17 m of gap.
    assert gap.min() > -1e-15
    if target["type"] == "plate":
        wall_gap = c[:, 2] - r
    else:
        wall_gap = np.hypot(c[:, 1], c[:, 2]) - target["radius"] - r
    assert wall_gap.min() > -1e-15
    touching = (np.min(gap, axis=1) < 1e-15) | (wall_gap < 1e-15)
    assert touching.all()


def test_lattice_packing_refuses_unknown_kind():
    with pytest.raises(ValueError, match="allowed sc|bcc|fcc"):
        lattice_packing("hcp", 1.0, (1, 1, 1))


def test_lattice_touching_radius():
    for kind, factor in (("sc", 0.5), ("bcc", math.sqrt(3) / 4), ("fcc", math.sqrt(2) / 4)):
        packing = lattice_packing(kind, 2.0, (2, 2, 2))
        assert packing.radii_m[0] == pytest.approx(2.0 * factor, rel=1e-15)
