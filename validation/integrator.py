"""Independent integrator of the model's two-body contact equations (no YADE).

The model (SI units, 2-D motion in the x-z incidence plane, spins about y):

- normal: Fn = max(0, kn d^1.5 + eta_n d'), kn = 4/3 E* sqrt(R*), eta_n = 2 beta sqrt(m* kn
  sqrt(d)) (damping on the secant stiffness kn sqrt(d)); d the overlap, positive in contact;
  with DMT adhesion (surface energy gamma) Fn = max(0, kn d^1.5 + eta_n d') - 4 pi gamma R*,
  for normal impacts only (YADE's Coulomb limit with adhesion is not the model's, see
  docs/contact-validation.md); a sphere whose normal energy falls below what leaving needs is
  captured;
- tangential: a Mindlin spring, dFt/dt = -kt vs with kt = 8 G* sqrt(R* d), G* Mindlin's
  [(2 - nu1)/G1 + (2 - nu2)/G2]^-1, vs the slip velocity of the contact point (branch lengths
  R1, R2); no tangential dashpot;
- Coulomb: |Ft| <= mu Fn; at the bound the contact slides with Ft = s mu Fn (s = sign of the
  sliding force) until the spring would unload faster than the bound changes;
- torques: -R Ft on each sphere.

``geometry="yade"`` replaces the sphere radius R in the torque's lever arm and in the slip
velocity's branch by what YADE 2023.02a uses (measured, see docs/contact-validation.md): for a
wall the lever is R - d (the force acts on the plane), the branch R; for a facet both R - d/2;
for two spheres the lever is R - d/2, the branch R and the translational slip velocity scaled
by (R1 + R2) / (R1 + R2 - d) (YADE's protection against ratcheting). With adhesion it also takes YADE's normal
force: where the model's force is attractive, YADE drops the dashpot and subtracts the pull-off
force twice, Fn = kn d^1.5 - 2 * 4 pi gamma R* (measured).

A wall or facet is an infinite, fixed half-space: R2 = m2 = inf, its material in E* and G*. The
tube (its axis along y, normal to the incidence plane) is a fixed circle: R2 its radius, m2 = inf;
YADE meets it as a sphere of that radius at the nearest axis point (the two-sphere geometry).

The equations are piecewise smooth (stick, slide, force clipped at zero); each piece is
integrated by scipy's DOP853 with tight tolerances, and every switch is located by event detection
and restarts the integration, so no step straddles a kink.
"""

import functools
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from validation import hertz

RTOL = 1e-11
# Dense samples per contact for the time series and the search for the force maximum.
SAMPLES = 2000

# Modes of the piecewise-smooth equations: tangential spring sticking, sliding at the Coulomb
# bound, no tangential force (mu = 0), normal force clipped at zero (no force at all).
_STICK, _SLIDE, _FRICTIONLESS, _CLIPPED = "stick", "slide", "frictionless", "clipped"
# A contact that switches between stick and slide more often than this is chattering: a bug.
MAX_SWITCHES = 1000


class Contact:
    """Parameters of one two-body impact, in SI units (built by ``from_case``)."""

    def __init__(self, r1, m1, r2, m2, e_star, g_star, beta, mu, lever_shift=0.0,
                 branch_shift=0.0, adhesion=0.0, yade_adhesion=False, ratchet_scale=False):
        self.r1, self.m1, self.r2, self.m2 = r1, m1, r2, m2
        self.plane = math.isinf(r2)
        self.i1 = 0.4 * m1 * r1 ** 2
        self.i2 = math.inf if self.plane else 0.4 * m2 * r2 ** 2
        self.r_star = hertz.effective(r1, r2)
        self.m_star = hertz.effective(m1, m2)
        self.kn = hertz.normal_stiffness(e_star, self.r_star)
        self.kt_coef = 8.0 * g_star * math.sqrt(self.r_star)
        self.e_star, self.g_star = e_star, g_star
        self.c = 2.0 * beta * math.sqrt(self.m_star * self.kn)
        self.mu = mu
        self.adhesion = adhesion  # DMT pull-off force 4 pi gamma R* (N)
        self.yade_adhesion = yade_adhesion
        # lever arm and slip branch of each sphere: R - shift * d
        self.lever_shift, self.branch_shift = lever_shift, branch_shift
        # YADE's slip velocity of two spheres (ScGeom::getIncidentVel against ratcheting) scales
        # the translational part by (R1 + R2) / (R1 + R2 - d)
        self.ratchet_scale = ratchet_scale and not self.plane

    def kinematics(self, y):
        """Overlap d (m), its rate (m/s), unit normal n and tangent t (x, z), relative velocity,
        slip velocity vs (m/s) and centre distance (m, inf for a plane)."""
        x1, z1, vx1, vz1, w1, x2, z2, vx2, vz2, w2 = y[:10]
        v = np.array([vx1 - vx2, vz1 - vz2])
        if self.plane:
            n, dist, d = np.array([0.0, 1.0]), math.inf, self.r1 - z1
        else:
            sep = np.array([x1 - x2, z1 - z2])
            dist = math.hypot(sep[0], sep[1])
            n, d = sep / dist, self.r1 + self.r2 - dist
        t = np.array([n[1], -n[0]])
        cut = self.branch_shift * max(d, 0.0)
        scale = ((self.r1 + self.r2) / (self.r1 + self.r2 - max(d, 0.0)) if self.ratchet_scale
                 else 1.0)
        vs = scale * (v @ t) - (self.r1 - cut) * w1 - (0.0 if self.plane
                                                       else (self.r2 - cut) * w2)
        return d, -(v @ n), n, t, v, vs, dist

    def normal_force_raw(self, d, d_rate):
        """Normal force (N): elastic plus dashpot (to be clipped at zero by the caller); with
        adhesion, clipped here and minus the pull-off force (or YADE's law, see the module)."""
        d = max(d, 0.0)
        force = self.kn * d ** 1.5 + self.c * d ** 0.25 * d_rate
        if not self.adhesion:
            return force
        if self.yade_adhesion:
            return (force - self.adhesion if force >= self.adhesion
                    else self.kn * d ** 1.5 - 2.0 * self.adhesion)
        return max(0.0, force) - self.adhesion

    def forces(self, y, mode, sign, clip=True):
        """(Fn, Ft) on body 1 in N; ``clip=False`` leaves the normal force unclipped (see
        ``rhs``)."""
        d, d_rate, *_ = self.kinematics(y)
        fn = self.normal_force_raw(d, d_rate)
        if clip and not self.adhesion:
            fn = max(0.0, fn)
        if mode == _STICK:
            return fn, y[10]
        if mode == _SLIDE:
            return fn, sign * self.mu * fn
        if mode == _FRICTIONLESS:
            return fn, 0.0
        return 0.0, 0.0

    def rhs(self, mode, sign):
        # The normal force unclipped: a piece ends where it crosses zero (the clip event), so
        # clipping would act only in the solver's step that overshoots that event, whose dense
        # output the event's state is taken from; that step must see the smooth force, not the
        # kink (clipped, it cost up to 4e-9 of the restitution at rtol 1e-11).
        def f(_, y):
            d, _, n, t, v, vs, _ = self.kinematics(y)
            fn, ft = self.forces(y, mode, sign, clip=False)
            force = fn * n + ft * t
            lever1, lever2 = self.levers(d)
            dy = np.zeros(11)
            dy[0:2] = y[2:4]
            dy[2:4] = force / self.m1
            dy[4] = -lever1 * ft / self.i1
            if not self.plane:
                dy[5:7] = y[7:9]
                dy[7:9] = -force / self.m2
                dy[9] = -lever2 * ft / self.i2
            if mode == _STICK:
                dy[10] = -self.kt_coef * math.sqrt(max(d, 0.0)) * vs
            return dy
        return f

    def levers(self, d):
        """Torque lever arms (m) of the two bodies at overlap d."""
        shift = self.lever_shift * max(d, 0.0)
        return self.r1 - shift, (math.inf if self.plane else self.r2 - shift)

    def normal_force_rate(self, y):
        """dFn/dt (N/s) of the unclipped normal force."""
        d, d_rate, _, _, v, _, dist = self.kinematics(y)
        d = max(d, 1e-300)
        fn = max(0.0, self.normal_force_raw(d, d_rate))
        tangential_speed2 = 0.0 if self.plane else (v @ v - d_rate ** 2)
        d_acc = -fn / self.m_star - (0.0 if self.plane else tangential_speed2 / dist)
        return (1.5 * self.kn * d ** 0.5 * d_rate
                + self.c * (0.25 * d ** -0.75 * d_rate ** 2 + d ** 0.25 * d_acc))

    def events(self, mode, sign):
        """Terminal events of a mode: contact end, and the switches out of it."""
        def end(_, y):
            return self.kinematics(y)[0]

        def clip(_, y):
            d, d_rate, *_ = self.kinematics(y)
            return self.normal_force_raw(d, d_rate) if d > 0 else 1.0

        def stick_to_slide(_, y):
            fn, ft = self.forces(y, mode, sign)
            return self.mu * fn - abs(ft)

        def slide_to_stick(_, y):
            d, _, _, _, _, vs, _ = self.kinematics(y)
            kt = self.kt_coef * math.sqrt(max(d, 0.0))
            return -sign * kt * vs - self.mu * self.normal_force_rate(y)

        found = {_STICK: [end, clip, stick_to_slide], _SLIDE: [end, clip, slide_to_stick],
                 _FRICTIONLESS: [end, clip], _CLIPPED: [end]}[mode]
        if self.adhesion:
            # no clipping (from_case allows adhesion for normal impacts only); captured once the
            # energy is below what leaving needs
            found = [end, self.captured_event()]
        for ev in found:
            ev.terminal, ev.direction = True, -1
        return found

    def captured_event(self):
        """Event: the normal energy 1/2 m* d'^2 + 2/5 kn d^2.5 - Fa d (zero at separation at
        rest) falls below zero. The model's dashpot only dissipates, so the sphere can never leave:
        it is captured. With YADE's adhesive force (Fa doubled where its force pulls, dashpot
        off) the same test with 2 Fa is a good, not a strict, criterion."""
        pull = 2.0 * self.adhesion if self.yade_adhesion else self.adhesion

        def captured(_, y):
            d, d_rate, *_ = self.kinematics(y)
            d = max(d, 0.0)
            return 0.5 * self.m_star * d_rate ** 2 + 0.4 * self.kn * d ** 2.5 - pull * d
        captured.terminal, captured.direction = True, -1
        return captured

    def initial_mode(self, y):
        """Mode at first touch (d = 0), from the limits of Ft / (mu Fn) as d -> 0."""
        _, d_rate, _, _, _, vs, _ = self.kinematics(y)
        if self.mu == 0.0 or self.kt_coef == 0.0 or self.adhesion:
            return _FRICTIONLESS, 0.0
        if self.c > 0 or vs == 0.0:
            return _STICK, 0.0  # the dashpot's d^0.25 dominates the spring's d^1.5 at first
        ratio = 4.0 * self.g_star * abs(vs) / (self.e_star * d_rate)
        if ratio > self.mu:
            return _SLIDE, -math.copysign(1.0, vs)
        return _STICK, 0.0


# (lever shift, branch shift) in units of the overlap, per case, as YADE 2023.02a computes them.
YADE_GEOMETRY = {"sphere-wall": (1.0, 0.0), "sphere-facet": (0.5, 0.5),
                 "sphere-sphere": (0.5, 0.0), "sphere-tube": (0.5, 0.0)}


def from_case(contact, beta, geometry="model"):
    """Contact and initial state for a contact case (core.schema.resolve_contact output).

    Parameters
    ----------
    contact : dict
        Contact parameters (SI).
    beta : float
        The model's damping ratio (secant form), already resolved from ``restitution``.
    geometry : {"model", "yade"}
        Lever arm and slip branch of the spheres, see the module docstring.

    Returns
    -------
    (Contact, ndarray of shape (11,))
        The state is x1, z1, vx1, vz1, w1, x2, z2, vx2, vz2, w2, Ft at first touch, in the
        centre-of-mass frame for two spheres (as the YADE scene).
    """
    r1 = contact["radius"]
    m1 = hertz.sphere_mass(r1, contact["density"])
    if contact["case"] == "sphere-sphere":
        r2 = contact["radius2"]
        m2 = hertz.sphere_mass(r2, contact["density"])
        young2, poisson2 = contact["young"], contact["poisson"]
    elif contact["case"] == "sphere-tube":
        # the tube's axis is normal to the incidence plane: in it, a fixed circle of radius R2
        r2, m2 = contact["radius2"], math.inf
        young2, poisson2 = contact["wall_young"], contact["wall_poisson"]
    else:
        r2, m2 = math.inf, math.inf
        young2, poisson2 = contact["wall_young"], contact["wall_poisson"]
    if geometry not in ("model", "yade"):
        raise ValueError("geometry=%r: allowed model|yade" % geometry)
    if contact["surface_energy"] > 0 and (contact["angle_deg"] > 0 or contact["spin"] != 0):
        raise ValueError("surface_energy > 0 has a reference for normal impacts only (angle_deg=0, "
                         "spin=0): YADE's Coulomb limit with adhesion differs from the model's")
    shifts = YADE_GEOMETRY[contact["case"]] if geometry == "yade" else (0.0, 0.0)
    args = (contact["young"], contact["poisson"], young2, poisson2)
    model = Contact(r1, m1, r2, m2, hertz.effective_modulus(*args),
                    hertz.effective_shear_modulus(*args), beta, contact["friction"], *shifts,
                    adhesion=4.0 * math.pi * contact["surface_energy"] * hertz.effective(r1, r2),
                    yade_adhesion=geometry == "yade", ratchet_scale=geometry == "yade")
    angle = math.radians(contact["angle_deg"])
    vn, vt = contact["speed"] * math.cos(angle), contact["speed"] * math.sin(angle)
    y0 = np.zeros(11)
    share1 = 1.0 if math.isinf(m2) else m2 / (m1 + m2)
    y0[1] = r1 if model.plane else r1 + r2
    y0[2:4] = vt * share1, -vn * share1
    y0[4] = contact["spin"]
    if not model.plane:
        y0[7:9] = -vt * (1.0 - share1), vn * (1.0 - share1)
    return model, y0


def integrate(model, y0, rtol=RTOL):
    """Integrate one impact from first touch to separation.

    Returns
    -------
    dict
        ``contact_time`` (s, inf when captured), ``max_overlap`` (m), ``max_force`` (N,
        normal), ``captured`` (bool), ``restitution`` (normal, along z, the normal at first
        touch; 0 when captured), ``vt1``, ``vt2`` (m/s, final x velocities),
        ``spin1``, ``spin2`` (rad/s, final), ``switches`` (list of (time s, new mode)) and
        ``series``: dict of arrays ``t`` (s), ``overlap`` (m), ``fn``, ``ft`` (N) of shape
        (samples,).
    """
    return _summary(model, y0, *_pieces(model, y0, rtol))


def _pieces(model, y0, rtol):
    """The impact's smooth pieces: (final state, end time s, [(solution, mode, sign)],
    switches, captured)."""
    hz = hertz.impact(-y0[3] + y0[8], model.e_star, model.r_star, model.m_star)
    scale = np.array([hz["max_overlap"]] * 2 + [abs(y0[3] - y0[8]) + abs(y0[2] - y0[7])] * 2
                     + [1.0 / model.r1] + [hz["max_overlap"]] * 2
                     + [abs(y0[3] - y0[8]) + abs(y0[2] - y0[7])] * 2 + [1.0 / model.r1]
                     + [hz["max_force"]])
    scale[[4, 9]] *= scale[2]
    atol = rtol * scale
    mode, sign = model.initial_mode(y0)
    t0, y, pieces, switches = 0.0, y0.copy(), [], []
    span = 50.0 * hz["contact_time"]  # far longer than any damped contact; the end event stops it
    # At first touch the force and its derivatives vanish, so the step-size control sees free
    # flight; a step cap keeps the first steps from jumping past a contact.
    max_step = hz["contact_time"] / 20.0
    while True:
        sol = solve_ivp(model.rhs(mode, sign), (t0, t0 + span), y, method="DOP853", rtol=rtol,
                        atol=atol, events=model.events(mode, sign), dense_output=True,
                        max_step=max_step)
        if model.adhesion and sol.status == 1 and len(sol.t_events[1]):
            pieces.append((sol, mode, sign))
            return sol.y_events[1][0], sol.t_events[1][0], pieces, switches, True
        if sol.status != 1:
            raise RuntimeError("contact did not end within %g s (solver: %s)" % (span, sol.message))
        pieces.append((sol, mode, sign))
        which = next(k for k, te in enumerate(sol.t_events) if len(te))
        t0, y = sol.t_events[which][0], sol.y_events[which][0].copy()
        if which == 0:
            break
        if which == 1:
            new_mode, new_sign = _CLIPPED, 0.0
        elif mode == _STICK:
            new_mode, new_sign = _SLIDE, math.copysign(1.0, y[10])
        else:
            new_mode, new_sign = _STICK, 0.0
            y[10] = sign * model.mu * model.forces(y, mode, sign)[0]
        mode, sign = new_mode, new_sign
        switches.append((t0, mode))
        if len(switches) > MAX_SWITCHES:
            raise RuntimeError("more than %d stick/slide switches: chattering" % MAX_SWITCHES)
    return y, t0, pieces, switches, False


def _restitution(y0, y_end, captured):
    """Normal restitution: relative velocity along z after over before (0 when captured)."""
    return 0.0 if captured else -(y_end[3] - y_end[8]) / (y0[3] - y0[8])


def _summary(model, y0, y_end, t_end, pieces, switches, captured):
    def evaluate(t):
        for sol, mode, sign in pieces:
            if t <= sol.t[-1]:
                yt = sol.sol(t)
                d, d_rate, *_ = model.kinematics(yt)
                fn, ft = model.forces(yt, mode, sign)
                return d, fn, ft
        raise ValueError("time %g s after the contact" % t)

    times = np.linspace(0.0, t_end, SAMPLES)
    values = np.array([evaluate(t) for t in times])
    k = int(np.argmax(values[:, 1]))
    lo, hi = times[max(k - 1, 0)], times[min(k + 1, SAMPLES - 1)]
    max_force = -minimize_scalar(lambda t: -evaluate(t)[1], bounds=(lo, hi), method="bounded",
                                 options={"xatol": 1e-9 * t_end}).fun
    k = int(np.argmax(values[:, 0]))
    lo, hi = times[max(k - 1, 0)], times[min(k + 1, SAMPLES - 1)]
    max_overlap = -minimize_scalar(lambda t: -evaluate(t)[0], bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-9 * t_end}).fun
    return {"contact_time": math.inf if captured else t_end, "max_overlap": max_overlap,
            "max_force": max_force, "captured": captured,
            "restitution": _restitution(y0, y_end, captured),
            "vt1": y_end[2], "vt2": y_end[7], "spin1": y_end[4], "spin2": y_end[9],
            "switches": switches,
            "series": {"t": times, "overlap": values[:, 0], "fn": values[:, 1],
                       "ft": values[:, 2]}}


def dimensionless_restitution(beta, rtol=RTOL):
    """Normal restitution of the model's damped Hertz impact with damping ratio ``beta``.

    Velocity- and size-independent: in units of d_max-like length (m v^2 / kn)^0.4 the impact is
    X'' = -max(0, X^1.5 + 2 beta X^0.25 X'), X(0) = 0, X'(0) = 1.
    """
    unit = Contact(1.0, 1.0, math.inf, math.inf, 0.75, 0.0, beta, 0.0)
    y0 = np.zeros(11)
    y0[1], y0[3] = 1.0, -1.0
    y_end, _, _, _, captured = _pieces(unit, y0, rtol)  # no time series: only the rebound
    return _restitution(y0, y_end, captured)


@functools.lru_cache(maxsize=256)  # a pure function of its arguments; the suite asks repeatedly
def beta_for_restitution(restitution, rtol=RTOL):
    """The model's damping ratio beta (secant form) giving normal restitution ``restitution``.

    Root of dimensionless_restitution(beta) = restitution (monotonic decreasing in beta).
    """
    if not 0.0 < restitution <= 1.0:
        raise ValueError("restitution=%g: allowed (0, 1]" % restitution)
    if restitution == 1.0:
        return 0.0
    hi = 0.1
    while dimensionless_restitution(hi, rtol) > restitution:
        hi *= 2.0
        if hi > 1e3:
            raise ValueError("restitution=%g is below what the model's damping reaches"
                             % restitution)
    return brentq(lambda b: dimensionless_restitution(b, rtol) - restitution, 0.0, hi,
                  xtol=1e-12, rtol=1e-12)


def leapfrog_restitution(betan, step, phases):
    """Restitution of the damped Hertz impact under YADE's discrete scheme, per phase.

    An independent implementation (numpy, all phases at once) of the scheme physics.py solves
    its damping for: YADE's leapfrog with the dashpot on the previous half step's velocity,
    V(k+1/2) = V(k-1/2) - h max(0, X^1.5 + 2 betan sqrt(1.5) X^0.25 V(k-1/2)),
    X(k+1) = X(k) + h V(k+1/2), in the units of ``dimensionless_restitution``.

    Parameters
    ----------
    betan : float
        YADE's betan (tangent-stiffness form: the model's beta / sqrt(1.5) in the ODE).
    step : float
        Time step h in units of (m* v^2 / kn)^0.4 / v, v the normal impact speed.
    phases : array_like of shape (n,)
        Overlap at the first step in contact, in steps of free travel, in (0, 1].

    Returns
    -------
    ndarray of shape (n,)
        -V at the first step out of contact.
    """
    x = np.asarray(phases, dtype=float) * step
    v = np.ones_like(x)
    c = 2.0 * betan * math.sqrt(1.5)
    inside = x > 0.0
    while inside.any():
        xi, vi = x[inside], v[inside]
        vi = vi - step * np.maximum(0.0, xi ** 1.5 + c * xi ** 0.25 * vi)
        x[inside], v[inside] = xi + step * vi, vi
        inside = x > 0.0
    return -v


# Phases averaged over for a deposit's impacts (they start anywhere within a step); midpoints.
LEAPFROG_PHASES = (np.arange(64) + 0.5) / 64


def leapfrog_betan(restitution, step):
    """YADE betan whose phase-mean leapfrog restitution at ``step`` is ``restitution``."""
    if restitution == 1.0:
        return 0.0

    def excess(b):
        return float(np.mean(leapfrog_restitution(b, step, LEAPFROG_PHASES))) - restitution

    hi = 0.1
    while excess(hi) > 0.0:
        hi *= 2.0
    return brentq(excess, 0.0, hi, xtol=1e-13, rtol=1e-12)


def _cross_y(w, v):
    """(0, w, 0) x (vx, vz) in the x-z plane."""
    return np.array([w * v[1], -w * v[0]])


def yade_leapfrog_impact(contact, betan, dt, phase):
    """An impact as YADE 2023.02a steps it (2-D, the incidence plane), for every case.

    A replica of NewtonIntegrator's leapfrog and Law2_ScGeom_MindlinPhys_Mindlin's order, to
    tell YADE's discretisation from the model's equations. Each step: the normal n and overlap
    d from the positions; Fn = max(0, kn d^1.5 - 2 betan sqrt(1.5 m* kn sqrt(d)) n.dv) with dv
    the previous half step's relative velocity; the elastic shear force is turned with the
    normal (ScGeom::rotate: Fs -= Fs x (n_old x n)) and takes the increment -kt(d) vs dt, kt
    at the step's (end-of-increment) overlap, vs the previous half step's slip velocity:
    branch R - branch shift * d and, for two spheres, the translational part scaled by
    (R1 + R2) / (R1 + R2 - d) (ScGeom::getIncidentVel against ratcheting; the dashpot does not
    see that scale, measured); Coulomb caps |Fs| at mu |Fn|; torques with lever R - lever shift
    * d (YADE_GEOMETRY); then velocities and spins, then positions.

    Parameters
    ----------
    contact : dict
        A contact case (core.schema.resolve_contact output).
    betan : float
        YADE's betan (as physics.py gave it).
    dt : float
        Time step (s).
    phase : float
        Overlap at the first step in contact, in steps of normal travel (0 < phase <= 1).

    Returns
    -------
    dict
        ``restitution`` (normal, along z), ``vt1``, ``vt2`` (m/s) and ``spin1``, ``spin2``
        (rad/s) after the contact (a wall's or facet's are 0).
    """
    model, y0 = from_case(contact, 0.0, geometry="yade")
    lever_shift, branch_shift = YADE_GEOMETRY[contact["case"]]
    # body b is sphere 1, body a the target: both start 'phase' steps of travel into contact
    pos_b, vel_b, w_b = y0[0:2].copy(), y0[2:4].copy(), y0[4]
    pos_a, vel_a, w_a = y0[5:7].copy(), y0[7:9].copy(), y0[9]
    pos_b += vel_b * phase * dt
    pos_a += vel_a * phase * dt
    fs = np.zeros(2)
    normal = None
    while True:
        if model.plane:
            n, d = np.array([0.0, 1.0]), model.r1 - pos_b[1]
        else:
            sep = pos_b - pos_a
            dist = math.hypot(sep[0], sep[1])
            n, d = sep / dist, model.r1 + model.r2 - dist
        if d <= 0.0:
            break
        if normal is not None:  # Fs -= Fs x axis, axis = n_old x n along y
            fs = fs + _cross_y(normal[1] * n[0] - normal[0] * n[1], fs)
        normal = n
        rel = vel_b - vel_a
        branch = model.r1 - branch_shift * d
        spin_part = -_cross_y(w_b, branch * n) - (0.0 if model.plane
                                                 else _cross_y(w_a, model.r2 * n))
        ratchet = 1.0 if model.plane else (model.r1 + model.r2) / (model.r1 + model.r2 - d)
        slip = ratchet * rel + spin_part
        slip = slip - (n @ slip) * n
        fn = max(0.0, model.kn * d ** 1.5 - 2.0 * betan * math.sqrt(
            1.5 * model.m_star * model.kn * math.sqrt(d)) * (n @ rel))
        fs = fs - model.kt_coef * math.sqrt(d) * slip * dt
        if math.hypot(fs[0], fs[1]) > model.mu * fn:
            fs = fs * (model.mu * fn / math.hypot(fs[0], fs[1]))
        force_b = fn * n + fs  # on sphere 1; the target takes the opposite
        lever_b = -(model.r1 - lever_shift * d) * n
        vel_b = vel_b + force_b / model.m1 * dt
        w_b += (lever_b[1] * force_b[0] - lever_b[0] * force_b[1]) / model.i1 * dt
        if not model.plane:
            lever_a = (model.r2 - lever_shift * d) * n
            vel_a = vel_a - force_b / model.m2 * dt
            w_a -= (lever_a[1] * force_b[0] - lever_a[0] * force_b[1]) / model.i2 * dt
            pos_a = pos_a + vel_a * dt
        pos_b = pos_b + vel_b * dt
    return {"restitution": -(vel_b[1] - vel_a[1]) / (y0[3] - y0[8]), "vt1": vel_b[0],
            "vt2": vel_a[0], "spin1": w_b, "spin2": w_a}
