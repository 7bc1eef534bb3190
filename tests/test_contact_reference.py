"""The references of the contact validation: Hertz theory and the independent integrator."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from fouling import schema
from validation import contact_suite, hertz, integrator

# The integrator runs at rtol 1e-11 with events at every switch; against the closed-form Hertz
# impact it is exact to what that tolerance, the dense-output interpolation and the bounded
# search for the maxima leave: a few 1e-10 measured, so 1e-8 is a wide but still sharp bound.
EXACT = 1e-8


def test_contact_time_factor_is_the_hertz_integral():
    integral, _ = quad(lambda x: 1.0 / math.sqrt(1.0 - x ** 2.5), 0.0, 1.0)
    assert hertz.CONTACT_TIME_FACTOR == pytest.approx(2.0 * integral, rel=1e-12)
    assert hertz.CONTACT_TIME_FACTOR == pytest.approx(2.9432, abs=1e-4)


def test_sphere_against_plane_is_the_infinite_sphere_limit():
    plane = hertz.impact(3.0, 5e10, hertz.effective(1e-5, math.inf),
                         hertz.effective(2e-9, math.inf))
    big = hertz.impact(3.0, 5e10, hertz.effective(1e-5, 1e7), hertz.effective(2e-9, 1e9))
    for name in ("max_overlap", "max_force", "contact_time"):
        assert big[name] == pytest.approx(plane[name], rel=1e-11)


@pytest.mark.parametrize("values", [
    {"case": "sphere-wall"},
    {"case": "sphere-facet", "radius": 100e-6, "speed": 2.0},
    {"case": "sphere-sphere"},
    {"case": "sphere-sphere", "radius": 40e-6, "radius2": 10e-6, "speed": 15.0},
    {"case": "sphere-sphere", "radius": 10e-6, "radius2": 100e-6},  # once skipped the contact
    {"case": "sphere-tube", "radius": 100e-6, "radius2": 0.5e-3, "speed": 2.0},
    {"case": "sphere-wall", "young": 4.8e10, "poisson": 0.2, "density": 2800.0,
     "radius": 0.01, "speed": 10.0},
])
def test_integrator_matches_hertz_for_elastic_normal_impacts(values):
    contact = schema.resolve_contact(values)
    model, y0 = integrator.from_case(contact, beta=0.0)
    got = integrator.integrate(model, y0)
    ref = hertz.impact(contact["speed"], model.e_star, model.r_star, model.m_star)
    for name in ("contact_time", "max_overlap", "max_force", "restitution"):
        assert got[name] == pytest.approx(ref[name], rel=EXACT), name


@pytest.mark.parametrize("angle_deg", [20.0, 50.0, 80.0])
def test_frictionless_oblique_impact_keeps_tangential_velocity_and_spin(angle_deg):
    contact = schema.resolve_contact({"angle_deg": angle_deg, "friction": 0.0})
    model, y0 = integrator.from_case(contact, beta=0.0)
    got = integrator.integrate(model, y0)
    assert got["vt1"] == y0[2]
    assert got["spin1"] == 0.0
    vn = contact["speed"] * math.cos(math.radians(angle_deg))
    ref = hertz.impact(vn, model.e_star, model.r_star, model.m_star)
    assert got["contact_time"] == pytest.approx(ref["contact_time"], rel=EXACT)


@pytest.mark.parametrize("angle_deg", [5.0, 30.0, 60.0, 85.0])
def test_elastic_oblique_impact_conserves_energy_and_angular_momentum(angle_deg):
    # No dashpot: the energy a Mindlin spring stores is given back only if the contact ends
    # sticking; sliding dissipates. Angular momentum about the contact point on the plane is
    # conserved exactly (the contact force passes through it) for the model's lever arm R.
    contact = schema.resolve_contact({"angle_deg": angle_deg})
    model, y0 = integrator.from_case(contact, beta=0.0)
    got = integrator.integrate(model, y0)
    assert got["restitution"] == pytest.approx(1.0, rel=EXACT)
    m, r, i = model.m1, model.r1, model.i1
    before = m * r * y0[2] - i * y0[4]
    after = m * r * got["vt1"] - i * got["spin1"]
    assert after == pytest.approx(before, rel=EXACT)


def test_gross_sliding_gives_coulomb_impulse():
    # At 80 deg the contact slides throughout: the tangential impulse is mu times the normal one.
    contact = schema.resolve_contact({"angle_deg": 80.0, "friction": 0.3})
    model, y0 = integrator.from_case(contact, beta=0.0)
    got = integrator.integrate(model, y0)
    assert got["switches"] == []
    normal_impulse = model.m1 * 2.0 * -y0[3]
    assert model.m1 * (y0[2] - got["vt1"]) == pytest.approx(0.3 * normal_impulse, rel=EXACT)


@pytest.mark.parametrize("restitution", [0.95, 0.7, 0.5, 0.2, 0.05])
def test_beta_for_restitution_inverts_the_dimensionless_impact(restitution):
    beta = integrator.beta_for_restitution(restitution)
    assert integrator.dimensionless_restitution(beta) == pytest.approx(restitution, abs=1e-10)


@pytest.fixture(scope="module")
def beta_for_04():
    return integrator.beta_for_restitution(0.4)


@pytest.mark.parametrize("speed", [0.5, 5.0, 50.0])
def test_restitution_of_the_model_does_not_depend_on_speed_or_size(speed, beta_for_04):
    beta = beta_for_04
    contact = schema.resolve_contact({"speed": speed, "radius": 80e-6, "beta": beta})
    model, y0 = integrator.from_case(contact, beta=beta)
    assert integrator.integrate(model, y0)["restitution"] == pytest.approx(0.4, abs=1e-9)


@pytest.mark.parametrize("bad", [1.5, 0.0, -0.2])
def test_beta_for_restitution_refuses_values_outside_the_unit_interval(bad):
    with pytest.raises(ValueError, match="restitution"):
        integrator.beta_for_restitution(bad)


@pytest.mark.parametrize("restitution", [0.1, 0.5])
def test_yade_leapfrog_converges_to_the_model_at_first_order(restitution):
    # The leapfrog (validation's replica of YADE's scheme) against the model's ODE (DOP853):
    # two independent integrators of the same impact. Its error falls as the step: error / h
    # is the same constant at h = 0.008 and 0.002 (measured -0.666, -0.665 at e 0.1).
    betan = integrator.beta_for_restitution(restitution) / math.sqrt(1.5)
    slopes = []
    for step in (0.008, 0.002):
        e = np.mean(integrator.leapfrog_restitution(betan, step, integrator.LEAPFROG_PHASES))
        slopes.append((e / restitution - 1.0) / step)
    assert slopes[0] < 0.0  # the half-step-old dashpot dissipates more than the ODE
    assert slopes[1] == pytest.approx(slopes[0], rel=0.01)


def test_yade_leapfrog_without_damping_is_elastic_to_its_step():
    # no dashpot: the leapfrog conserves energy up to O(h^2) oscillations; the rebound speed
    # differs from 1 by 9e-6 at h = 0.032 (100 steps per contact) over the phases
    e = integrator.leapfrog_restitution(0.0, 0.032, integrator.LEAPFROG_PHASES)
    assert np.all(np.abs(e - 1.0) < 2e-5)


def test_replica_of_yade_stepping_converges_to_the_integrator_at_first_order():
    # Stick at vt 0.5 on vn 5 m/s: the replica (YADE's order of operations) against the
    # integrator with YADE's lever and branch. Its shear stiffness is taken at the end of each
    # increment, a first-order error: halving dt halves it (measured ratio 2.02; -14 % of the
    # spin at the default step).
    values = dict(contact_suite.oblique_at_normal_speed(5.0, 0.5), case="sphere-wall")
    contact = schema.resolve_contact(values)
    exact = integrator.integrate(*integrator.from_case(contact, 0.0, geometry="yade"))["spin1"]
    p_wave = contact["radius"] / math.sqrt(contact["young"] / contact["density"])
    errors = [integrator.yade_leapfrog_impact(contact, 0.0, f * p_wave, 0.5)["spin1"]
              - exact for f in (0.05, 0.025)]
    assert errors[0] < 0.0
    assert errors[0] / errors[1] == pytest.approx(2.0, rel=0.05)
