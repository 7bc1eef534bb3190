"""core.stability: the rule refuses what the measured stability map found wrong or unstable,
and accepts the defaults (the map: docs/results/performance/stability.json,
benchmarks/stability.py)."""

import json
import math
import os

import pytest

from core import schema, stability

MAP_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs",
                        "results", "performance", "stability.json")
with open(MAP_PATH) as f:
    MAP = json.load(f)


def deposit_params(record):
    """The deposit parameter set whose impacts are the map record's sphere-wall impact."""
    c = record["contact"]
    values = {"inlet_speed": c["speed"], "dt_fraction": c["dt_fraction"],
              "stiffness_scale": c.get("young", 7e10) / 7e10}
    values.update({k: c[k] for k in ("beta", "restitution") if c.get(k) is not None})
    return schema.resolve(values)


def normal_wall_records(keep):
    """The map's records of normal sphere-wall impacts whose class passes ``keep``."""
    return [r for r in MAP["records"] if keep(r["class"]) and r["contact"]["case"] ==
            "sphere-wall" and r["contact"].get("angle_deg", 0) == 0]


FAILED = normal_wall_records(lambda c: c != "stable")


def assert_accepted(params):
    """Both rules pass, and the time-step rule decides here: dt_fraction just past its limit
    is refused (when that limit is below the schema's cap of 1)."""
    assert stability.worst_overlap_ratio(params) <= stability.OVERLAP_LIMIT
    limit = stability.max_dt_fraction(params)
    assert params["dt_fraction"] <= limit
    assert stability.check_stability(params) is None
    if limit < 1.0:
        with pytest.raises(schema.ParamError, match="dt_fraction"):
            stability.check_stability(dict(params, dt_fraction=1.01 * limit))


def test_defaults_are_accepted():
    params = schema.resolve({})
    assert_accepted(params)
    # and the map measured them: a stable sphere-wall impact at least as hard on every axis
    # (speed, softness, step, damping)
    stable = map(deposit_params, normal_wall_records(lambda c: c == "stable"))
    assert any(p["inlet_speed"] >= params["inlet_speed"]
               and p["stiffness_scale"] <= params["stiffness_scale"]
               and p["dt_fraction"] >= params["dt_fraction"]
               and stability.damping_beta(p) >= stability.damping_beta(params) for p in stable)


@pytest.mark.parametrize("values", [
    {"stiffness_scale": 0.01}, {"stiffness_scale": 0.01, "dt_fraction": 0.5},
    {"restitution": 0.5, "dt_fraction": 0.9}, {"inlet_speed": 10.0},
    # rows of studies/tube.table: 10 and 15 m/s at stiffness 0.01, restitution 0.8
    {"stiffness_scale": 0.01, "inlet_speed": 15.0},
    {"stiffness_scale": 0.01, "inlet_speed": 10.0, "restitution": 0.8}])
def test_settings_inside_the_map_are_accepted(values):
    assert_accepted(schema.resolve(values))


def test_the_map_has_failures_to_refuse():
    # without failing cases the next test would pass vacuously
    assert {r["class"] for r in FAILED} >= {"overlap", "inaccurate"}


@pytest.mark.parametrize("record", FAILED, ids=lambda r: "%s-%s" % (r["sweep"], r["class"]))
def test_every_failure_of_the_map_is_refused(record):
    with pytest.raises(schema.ParamError) as err:
        stability.check_stability(deposit_params(record))
    message = str(err.value)
    assert "\n" not in message and "allowed" in message


def test_rule_constants_are_the_maps():
    assert stability.ONSET == MAP["rule"]["onset_min_unstable"]
    assert stability.DAMPING_ROWS == tuple(tuple(row) for row in MAP["damping_rows"])


PAIRS = list(zip(stability.DAMPING_ROWS, stability.DAMPING_ROWS[1:]))


@pytest.mark.parametrize("less, more", PAIRS)
@pytest.mark.parametrize("key, name", [(0, "restitution"), (1, "beta")])
def test_damping_between_rows_is_bracketed_by_them(less, more, key, name):
    middle = 0.5 * (less[key] + more[key])
    other = "beta" if name == "restitution" else "restitution"
    assert stability.damping_bracket({name: middle, other: None}) == (less, more)
    assert stability.damping_bracket({name: more[key], other: None}) == (more, more)


def test_restitution_below_the_map_is_refused():
    smallest = stability.DAMPING_ROWS[-1][0]
    with pytest.raises(schema.ParamError, match="restitution"):
        stability.damping_bracket({"beta": None, "restitution": 0.5 * smallest})


@pytest.mark.parametrize("speed, e_star, density, mass_factor, radius_factor", [
    (2.0, 3.7e10, 2300.0, 1.0, 1.0), (100.0, 5.6e7, 2300.0, 0.5, 0.5)])
def test_elastic_overlap_is_hertz(speed, e_star, density, mass_factor, radius_factor):
    # energy balance of the elastic Hertz impact: m* v^2 / 2 = (8/15) E* sqrt(R*) delta^(5/2)
    r = 25e-6
    delta = r * stability.elastic_overlap_ratio(speed, e_star, density, mass_factor,
                                                radius_factor)
    m_star = mass_factor * 4.0 / 3.0 * math.pi * r ** 3 * density
    work = 8.0 / 15.0 * e_star * math.sqrt(radius_factor * r) * delta ** 2.5
    # float round-off only (the work is ~1e-10 J: abs=0)
    assert work == pytest.approx(0.5 * m_star * speed ** 2, rel=1e-12, abs=0.0)


@pytest.mark.parametrize("beta", [0.0, 1.0, 5.0, 10.0])
def test_more_damping_allows_a_smaller_step(beta):
    params = schema.resolve({"beta": beta})
    assert (stability.max_dt_fraction(params)
            > stability.max_dt_fraction(dict(params, beta=beta + 0.5)))
