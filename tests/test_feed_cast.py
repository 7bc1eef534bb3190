"""The flight cast (core/feed.py, parabola_first_hit): safe, and close to the contact.

The lean scene inserts a particle, and moves a free one, to the time the cast returns: no contact
may come before it (the cast is safe), and the particle should touch soon after (each check it
flies on untouched is a check the landing rule waits). Plain numpy, on exact geometry: a sphere
falling onto a plane and parabolas aimed at a sphere from many directions.
"""

import math

import numpy as np
import pytest

from core import feed


@pytest.fixture(scope="module")
def casts():
    """Each case's gaps along the parabola before and at the cast's time, m."""
    g = np.array([0.0, 0.0, -9.81])
    r, sag = 15e-6, 0.15e-6            # the default r_min and its sag (1 %)
    up = np.array([0.0, 0.0, 1.0])
    out = {"sag": sag, "plane": {}, "sphere": {}, "near_miss": {}}

    def first_gap(p0, v0, t, gap_of):
        # the smallest gap on the parabola before t (fine sampling) and the gap at t
        ts = np.linspace(0.0, t, 2001)
        pts = p0 + np.outer(ts, v0) + 0.5 * np.outer(ts * ts, g)
        gaps = gap_of(pts)
        return float(gaps.min()), float(gaps[-1])

    # a sphere falling at 2 m/s onto the plane z = 0 (a plate 1 mm square, far wider than the
    # path)
    plate = (np.zeros(3), up, np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
             np.array([5e-4, 5e-4]))
    plane_hit = lambda p, d, reach: feed.ray_hit_plate(p, d, reach, *plate)
    plane_gap = lambda pts: pts[:, 2] - r
    for refinements in (0, 1):
        rows = []
        for height in np.linspace(50e-6, 400e-6, 15):
            p0, v0 = np.array([0.0, 0.0, r + height]), np.array([0.0, 0.0, -2.0])
            t = feed.parabola_first_hit(p0, v0, g, r, plane_hit, 0.0, up, 1e-3, sag,
                                        refinements=refinements)
            rows.append(first_gap(p0, v0, t, plane_gap))
        out["plane"][str(refinements)] = rows

    # parabolas aimed at a resting sphere (radius 20 um at the origin) from random directions and
    # offsets (head-on to grazing), speeds 0.5-20 m/s
    rng = np.random.default_rng(5)
    centre, big = np.zeros((1, 3)), np.array([20e-6])
    sphere_hit = lambda p, d, reach: feed.ray_hit_spheres(p, d, reach, centre, big)
    sphere_gap = lambda pts: np.linalg.norm(pts, axis=1) - big[0] - r
    for refinements in (0, 1):
        rows = []
        for _ in range(40):
            towards = rng.normal(size=3)
            towards /= np.linalg.norm(towards)
            side = np.cross(towards, rng.normal(size=3))
            side /= np.linalg.norm(side)
            offset = rng.uniform(0.0, 0.9) * (big[0] + r)
            speed = rng.uniform(0.5, 20.0)
            p0 = -towards * 300e-6 + side * offset
            t = feed.parabola_first_hit(p0, speed * towards, g, r, sphere_hit, 1.0, -towards,
                                        1e-3, sag, refinements=refinements)
            rows.append(first_gap(p0, speed * towards, t, sphere_gap))
        out["sphere"][str(refinements)] = rows

    # a horizontal path passing 1.5 sags above a sphere's top (within the first cast's widened
    # reach, outside the finer one's): no contact at all on the path
    p0, v0 = np.array([-300e-6, 0.0, big[0] + r + 1.5 * sag]), np.array([20.0, 0.0, 0.0])
    t = feed.parabola_first_hit(p0, v0, np.zeros(3), r, sphere_hit, 1.0, np.array([-1.0, 0, 0]),
                                30e-6, sag)
    out["near_miss"] = {"t": t, "gaps": first_gap(p0, v0, t, sphere_gap) if t < math.inf else None}
    return out


@pytest.mark.parametrize("case", ["plane", "sphere"])
def test_the_cast_never_passes_a_contact(casts, case):
    for refinements in ("0", "1"):
        for before, at in casts[case][refinements]:
            assert before > 0.0 and at > 0.0


@pytest.mark.parametrize("case", ["plane", "sphere"])
def test_the_refined_cast_stops_within_half_a_sag_of_the_contact(casts, case):
    sag = casts["sag"]
    coarse = [at for _, at in casts[case]["0"]]
    fine = [at for _, at in casts[case]["1"]]
    # the first cast stops 1-4 sags short (its reach widened by 2, backed off 1, the chord's bow
    # up to 1 either way); the refinement casts again with a tenth of the sag: 0.1-0.4
    assert min(coarse) >= 1.0 * sag and max(coarse) <= 4.0 * sag
    assert max(fine) <= 0.4 * sag


def test_a_near_miss_of_the_first_cast_keeps_its_safe_time(casts):
    # the finer cast finds nothing in its window: the first cast's time is kept, still safe
    miss = casts["near_miss"]
    assert miss["t"] < float("inf")
    before, at = miss["gaps"]
    assert before > 0.0 and at > 0.0
