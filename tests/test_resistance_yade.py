"""Rolling and twisting resistance in YADE (yade_scripts/resistance.py) against theory.

One adhesive sphere (d 30 or 60 um, 1 J/m^2) on the steel plate, with the deposits' physics,
check interval and moment caps: it rolls along the plate or spins about its normal and must stop
at the rate of validation/resistance.py; without resistance it must keep moving. (eta_t 0.01
in the twist test: at the default 0.2 the spin stops within three checks, too fast to time.) Each run is a
YADE subprocess of a few seconds.
"""

import json
import shutil

import numpy as np
import pytest

from core import yadelaunch
from validation import contact_suite, resistance

pytestmark = pytest.mark.skipif(shutil.which("yade") is None, reason="yade not installed")

SIZES = [{"d_min": 30e-6, "d_max": 60e-6, "inlet_speed": 2.0},
         {"d_min": 60e-6, "d_max": 90e-6, "inlet_speed": 0.5}]


def run(tmp_path, mode, values, checks=None, after=None):
    out = tmp_path / ("%s.json" % mode)
    args = [mode, out]
    if checks:
        args += ["--checks", str(checks)]
    if after:
        args += ["--after", str(after)]
    args += ["%s=%r" % item for item in values.items()]
    done = yadelaunch.run(contact_suite.RESISTANCE_SCRIPT, args, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    record = json.loads(out.read_text())
    rows = np.array(record["rows"])
    return record, rows


def slope_to_stop(t, x):
    """validation.contact_suite.stopping_rate, which the contact report uses too: the mean rate
    of fall over the whole stop averages out the elastic springs' per-check oscillation."""
    rate = contact_suite.stopping_rate(t, x)
    assert rate is not None, "never stopped, or within three checks: too fast to time"
    return rate


@pytest.mark.parametrize("size", SIZES)
def test_rolling_sphere_stops_at_the_rate_of_its_rolling_cap(tmp_path, size):
    record, rows = run(tmp_path, "roll", dict(size, rolling_resistance=0.2))
    expected = resistance.rolling_deceleration(record["mass"], record["radius"], 0.2,
                                               record["load"])
    measured = slope_to_stop(rows[:, 0], rows[:, 1])
    # the cap lags the contact by up to WATCH_STEPS steps at the start, and the per-check
    # oscillation of the rolling spring (about +-12 %) averages over the ~10 checks of the stop:
    # measured -3.7 % at d 30 um, -1.6 % at 60 um
    assert measured == pytest.approx(expected, rel=0.05)
    assert abs(rows[-1, 1]) < 0.01 * size["inlet_speed"]


def test_without_rolling_resistance_a_sphere_rolls_on(tmp_path):
    record, rows = run(tmp_path, "roll", dict(SIZES[0], rolling_resistance=0.0), checks=30)
    # nothing resists rolling without slip (gravity is normal to the plate): the speed stays
    # exact up to round-off and the sub-nanometre Hertz rocking of the start
    assert rows[-1, 1] == pytest.approx(SIZES[0]["inlet_speed"], rel=1e-3)


@pytest.mark.parametrize("eta_twist", [0.01, 0.0])
def test_twisting_resistance_stops_a_spinning_sphere_at_the_rate_of_its_cap(tmp_path, eta_twist):
    size = SIZES[0]
    record, rows = run(tmp_path, "twist", dict(size, twisting_resistance=eta_twist),
                       checks=None if eta_twist else 30)
    spin0 = size["inlet_speed"] / record["radius"]
    if not eta_twist:
        # a point contact exerts no torque about its normal: the spin is conserved exactly
        assert rows[-1, 3] == pytest.approx(spin0, rel=1e-9)
        return
    expected = resistance.twisting_deceleration(record["mass"], record["radius"], eta_twist,
                                                record["load"])
    measured = slope_to_stop(rows[:, 0], rows[:, 3])
    # the twisting moment is cut back to its cap between checks after growing at most
    # TWIST_OVERSHOOT = 5 % past it: the mean torque is up to 5 % high
    assert expected <= measured <= 1.05 * expected


def test_a_stopped_spin_never_comes_back(tmp_path):
    """The twisting spring must not give back more than it stored. Before the rule in
    physics.cap_contact_moments that a softened spring never lets go, the softened spring,
    loaded to the cap, drove the spin back each time it reversed: at the default eta_t 0.2 this
    sphere's spin took 63 checks to fall below 1 % (with the rule: 2), and then came back to
    1.6 x the bound below."""
    size = SIZES[0]
    record, rows = run(tmp_path, "twist", dict(size), checks=300, after=300)
    radius, inertia = record["radius"], 0.4 * record["mass"] * record["radius"] ** 2
    stopped = np.flatnonzero(np.abs(rows[:, 3]) * radius < 0.01 * size["inlet_speed"])
    assert stopped.size and len(rows) == 300
    # What may stay is the undamped stiff spring ringing with at most the energy the cap lets it
    # hold, cap^2 / (2 ktw): a spin of cap / sqrt(ktw I). Reached, not passed (measured ratio
    # 1.0002 over 2000 checks: the moment grows a little past the cap within a check).
    cap = record["params"]["twisting_resistance"] * radius * record["load"]
    ringing = cap / np.sqrt(record["twist_stiffness"] * inertia)
    assert np.max(np.abs(rows[stopped[0]:, 3])) <= 1.01 * ringing
    assert ringing * radius < 0.02 * size["inlet_speed"]  # the bound itself is small
