"""The references of the contact validation: Hertz theory and the independent integrator."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from core import schema
from validation import contact_suite, hertz, integrator

# The integrator's error control (validation/integrator.py): DOP853 keeps each step's local error
# within RTOL of each component's scale (integrate's atol: the Hertz overlap and force, the impact
# speed |vn| + |vt|; its rtol: the value). A contact takes 27-45 steps (max_step caps one at
# tc / 20) and half an oscillation does not amplify their errors, so the global error is at most
# about 50 RTOL of those scales; reading event times and maxima from the dense output adds its
# own RTOL-sized error: 100 RTOL in all, relative to the normal quantities for a normal impact,
# times (|vn| + |vt|) / |vn| for an oblique one (``integration_bound``). The force, kn d^1.5,
# carries 1.5 times the overlap's relative error. Measured: up to 35 RTOL on normal impacts,
# 8 RTOL times that speed ratio on oblique ones, in proportion to RTOL from 1e-10 to 1e-12.
INTEGRATION = 100.0 * integrator.RTOL
# The relative error of float round-off over a contact's steps, for what the integrator keeps
# exactly (linear invariants): ~1e-16 per step, a few hundred steps at most.
ROUND_OFF = 1e-12
# 2 int_0^1 dx / sqrt(1 - x^(5/2)): t_c v / d_max of the Hertz impact (Johnson, Contact
# Mechanics, 1985, section 11.4: 2.94), by quadrature here, independent of validation/hertz.py.
CONTACT_TIME_FACTOR = 2.0 * quad(lambda x: 1.0 / math.sqrt(1.0 - x ** 2.5), 0.0, 1.0)[0]


def integration_bound(y0):
    """Relative error bound of the integrator's normal quantities for an impact from ``y0``."""
    vn, vt = abs(y0[3] - y0[8]), abs(y0[2] - y0[7])
    return INTEGRATION * (vn + vt) / vn


def johnson_hertz(contact, normal_speed):
    """The elastic Hertz impact of a contact case in closed form (Johnson 1985, section 11.4),
    with its own constants and effective properties, so that an error in validation/hertz.py
    or in the integrator's constants shows.

    d_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), F_max = 4/3 E* sqrt(R*) d_max^(3/2),
    t_c = CONTACT_TIME_FACTOR d_max / v, restitution 1. The wall and facet are half-spaces, the
    tube (its axis normal to the incidence plane) a fixed circle of radius ``radius2``.

    Returns
    -------
    dict
        ``contact_time`` (s), ``max_overlap`` (m), ``max_force`` (N), ``restitution``.
    """
    r1, r2 = contact["radius"], contact["radius2"]
    m1 = 4.0 / 3.0 * math.pi * r1 ** 3 * contact["density"]
    if contact["case"] == "sphere-sphere":
        young2, poisson2 = contact["young"], contact["poisson"]
        m_star = 1.0 / (1.0 / m1 + 1.0 / (4.0 / 3.0 * math.pi * r2 ** 3 * contact["density"]))
    else:
        young2, poisson2 = contact["wall_young"], contact["wall_poisson"]
        m_star = m1
    r_star = 1.0 / (1.0 / r1 + 1.0 / r2) if contact["case"] in ("sphere-sphere",
                                                               "sphere-tube") else r1
    e_star = 1.0 / ((1.0 - contact["poisson"] ** 2) / contact["young"]
                    + (1.0 - poisson2 ** 2) / young2)
    max_overlap = (15.0 * m_star * normal_speed ** 2 / (16.0 * e_star * math.sqrt(r_star))) ** 0.4
    return {"contact_time": CONTACT_TIME_FACTOR * max_overlap / normal_speed,
            "max_overlap": max_overlap,
            "max_force": 4.0 / 3.0 * e_star * math.sqrt(r_star) * max_overlap ** 1.5,
            "restitution": 1.0}


def test_contact_time_factor_is_the_hertz_integral():
    assert hertz.CONTACT_TIME_FACTOR == pytest.approx(CONTACT_TIME_FACTOR, rel=1e-12)  # quad's
    assert hertz.CONTACT_TIME_FACTOR == pytest.approx(2.9432, abs=1e-4)


def test_sphere_against_plane_is_the_infinite_sphere_limit():
    plane = hertz.impact(3.0, 5e10, hertz.effective(1e-5, math.inf),
                         hertz.effective(2e-9, math.inf))
    big = hertz.impact(3.0, 5e10, hertz.effective(1e-5, 1e7), hertz.effective(2e-9, 1e9))
    for name in ("max_overlap", "max_force", "contact_time"):
        # R* and m* differ by 1e-12 relative: the results by less (powers 1/5, 2/5)
        assert big[name] == pytest.approx(plane[name], rel=1e-11, abs=0.0)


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
    ref = johnson_hertz(contact, contact["speed"])
    bound = integration_bound(y0)
    for name, factor in (("contact_time", 1.0), ("max_overlap", 1.0), ("max_force", 1.5),
                         ("restitution", 1.0)):
        assert got[name] == pytest.approx(ref[name], rel=factor * bound, abs=0.0), name


@pytest.mark.parametrize("angle_deg", [20.0, 50.0, 80.0])
def test_frictionless_oblique_impact_keeps_tangential_velocity_and_spin(angle_deg):
    contact = schema.resolve_contact({"angle_deg": angle_deg, "friction": 0.0})
    model, y0 = integrator.from_case(contact, beta=0.0)
    got = integrator.integrate(model, y0)
    assert got["vt1"] == y0[2]
    assert got["spin1"] == 0.0
    vn = contact["speed"] * math.cos(math.radians(angle_deg))
    ref = johnson_hertz(contact, vn)
    assert got["contact_time"] == pytest.approx(ref["contact_time"], rel=integration_bound(y0),
                                                abs=0.0)


@pytest.mark.parametrize("angle_deg", [5.0, 30.0, 60.0, 85.0])
def test_elastic_oblique_impact_conserves_energy_and_angular_momentum(angle_deg):
    # No dashpot: the normal motion on a plane is the elastic Hertz one, whatever the friction.
    # Angular momentum about the contact point on the plane, L_y = m R vx + I w (the centre
    # is R above it: (R z) x (m vx x) = +m R vx y), is conserved (the contact force passes
    # through that point) for the model's lever arm R: m R vx' = R Ft, I w' = -R Ft. It is
    # linear in the state, and Runge-Kutta steps and their dense output keep linear invariants
    # exactly: only round-off remains. (m R vx - I w changes by 6-78 % through these.)
    contact = schema.resolve_contact({"angle_deg": angle_deg})
    model, y0 = integrator.from_case(contact, beta=0.0)
    got = integrator.integrate(model, y0)
    assert got["restitution"] == pytest.approx(1.0, rel=integration_bound(y0), abs=0.0)
    m, r, i = model.m1, model.r1, model.i1
    before = m * r * y0[2] + i * y0[4]
    after = m * r * got["vt1"] + i * got["spin1"]
    assert after == pytest.approx(before, rel=ROUND_OFF, abs=0.0)


def test_gross_sliding_gives_coulomb_impulse():
    # At 80 deg the contact slides throughout: the tangential impulse is mu times the normal one
    # (a linear invariant of the sliding equations, exact to round-off), and the normal impulse
    # the elastic 2 m vn (to the integration error).
    contact = schema.resolve_contact({"angle_deg": 80.0, "friction": 0.3})
    model, y0 = integrator.from_case(contact, beta=0.0)
    got = integrator.integrate(model, y0)
    assert got["switches"] == []
    normal_impulse = model.m1 * (got["restitution"] + 1.0) * -y0[3]
    assert model.m1 * (y0[2] - got["vt1"]) == pytest.approx(0.3 * normal_impulse, rel=ROUND_OFF,
                                                            abs=0.0)
    assert normal_impulse == pytest.approx(model.m1 * 2.0 * -y0[3],
                                           rel=integration_bound(y0), abs=0.0)


# The root solve is the same at every e: the near-elastic end, the middle and the most damped
# case (where the bracket is doubled most) cover it; they are also damping the YADE tests run,
# and beta_for_restitution caches its roots.
@pytest.mark.parametrize("restitution", [0.9, 0.5, 0.05])
def test_beta_for_restitution_inverts_the_dimensionless_impact(restitution):
    beta = integrator.beta_for_restitution(restitution)
    # brentq stops within 1e-12 (+ 1e-12 relative) of the root of this very function, whose
    # slope |de/dbeta| is below 3: 1e-11 is a bound with room
    assert integrator.dimensionless_restitution(beta) == pytest.approx(restitution, rel=0.0,
                                                                       abs=1e-11)


@pytest.fixture(scope="module")
def beta_for_04():
    return integrator.beta_for_restitution(0.4)


@pytest.mark.parametrize("speed", [0.5, 5.0, 50.0])
def test_restitution_of_the_model_does_not_depend_on_speed_or_size(speed, beta_for_04):
    beta = beta_for_04
    contact = schema.resolve_contact({"speed": speed, "radius": 80e-6, "beta": beta})
    model, y0 = integrator.from_case(contact, beta=beta)
    # beta was solved from the dimensionless impact, integrated to its own error (INTEGRATION),
    # and this impact adds its own
    assert integrator.integrate(model, y0)["restitution"] == pytest.approx(
        0.4, rel=0.0, abs=2.0 * INTEGRATION)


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
