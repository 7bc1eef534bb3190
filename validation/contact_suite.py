"""Contact-physics validation: YADE impacts against Hertz theory and the independent integrator.

``run_case`` runs one impact in YADE (yade_scripts/impact.py, a subprocess; the two exchange
JSON files) and compares its summary with the references; ``SUITE`` lists the tests modelled on
the eight benchmark tests of Chung & Ooi (Granular Matter 13 (2011) 643), plus adhesion (T9)
and the rolling and twisting resistance of one sphere on the plate (T10, T11: ``run_resistance``
runs yade_scripts/resistance.py); ``run_suite`` runs them all. ``deposit_damping_residuals``
tells how far a deposit's other impacts are from the restitution its damping was solved for.

Summary quantities (SI): ``contact_time`` (s), ``max_overlap`` (m), ``max_force`` (N),
``restitution`` (normal, relative velocity along z, the normal at first touch), ``vt1``
(rebound x velocity of sphere 1, m/s), ``spin1`` (its rebound spin about y, rad/s), and for two
spheres ``vt2``, ``spin2``.
"""

import csv
import json
import math
import os
import subprocess
import tempfile

import numpy as np

from core import schema, yadelaunch
from core.errors import UserError
from core.paths import REPO
from validation import hertz, integrator

IMPACT_SCRIPT = os.path.join(REPO, "yade_scripts", "impact.py")
RESISTANCE_SCRIPT = os.path.join(REPO, "yade_scripts", "resistance.py")
NORMAL_QUANTITIES = ("contact_time", "max_overlap", "max_force", "restitution")
OBLIQUE_QUANTITIES = ("vt1", "spin1")
# Overlap at the first step in contact, in steps of travel: impact.py starts the sphere
# START_GAP_STEPS = 3.5 steps of normal travel from touching, so the 4th step overlaps by 0.5.
SCENE_PHASE = 0.5
# Steps of a YADE impact kept for the force-overlap figures (a captured sphere runs thousands).
SERIES_POINTS = 100
# A run of a few hundred steps takes about a second (most of it YADE's start), so a minute means
# it hangs.
YADE_TIMEOUT_S = 120.0


def run_yade(contact, workdir=None):
    """Run one impact in YADE and return impact.py's result (dict, see its docstring).

    Raises
    ------
    UserError
        When yade is missing, fails or does not separate the bodies (exit code 1).
    """
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        case_path = os.path.join(tmp, "case.json")
        with open(case_path, "w") as f:
            json.dump(contact, f)
        return _run_yade_script([IMPACT_SCRIPT, case_path, None], "out.json", workdir)


def _crossing(t, y, k):
    """Time where y crosses zero between samples k and k+1 (linear: the overlap is linear in
    time over a step in which no force acts, which is the case on both sides of a contact)."""
    return t[k] + (t[k + 1] - t[k]) * y[k] / (y[k] - y[k + 1])


def _peak(t, y):
    """Maximum of y through a parabola on the largest sample and its two neighbours."""
    k = int(np.argmax(y))
    if k == 0 or k == len(y) - 1:
        return float(y[k])
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    curvature = y0 - 2.0 * y1 + y2
    if curvature >= 0:
        return float(y1)
    return float(y1 - 0.125 * (y2 - y0) ** 2 / curvature)


def yade_summary(result):
    """Summary quantities of a YADE impact from its time series (see the module docstring).

    The contact start and end are interpolated between the steps around the zero crossings of
    the geometric overlap; the maxima of overlap and force through a parabola on three steps.
    A sphere captured by adhesion has contact time inf and restitution 0.
    """
    s = result["series"]
    t = np.asarray(s["t"])
    overlap = np.asarray(s["overlap"])
    inside = np.nonzero(overlap > 0)[0]
    start, end = inside[0] - 1, inside[-1]
    vel1, vel2 = np.asarray(s["vel1"]), np.asarray(s["vel2"])
    spin1, spin2 = np.asarray(s["angvel1"])[:, 1], np.asarray(s["angvel2"])[:, 1]
    captured = result["stop"] == "captured"
    out = {"contact_time": math.inf if captured
           else _crossing(t, overlap, end) - _crossing(t, overlap, start),
           "max_overlap": _peak(t, overlap), "max_force": _peak(t, np.asarray(s["fn"])),
           "restitution": 0.0 if captured
           else -(vel1[-1, 2] - vel2[-1, 2]) / (vel1[0, 2] - vel2[0, 2]),
           "captured": captured, "vt1": vel1[-1, 0], "spin1": spin1[-1]}
    if result["contact"]["case"] == "sphere-sphere":
        out.update(vt2=vel2[-1, 0], spin2=spin2[-1])
    return out


def model_beta(contact):
    """The model's damping ratio of a contact case (beta, or from restitution)."""
    if contact["beta"] is not None:
        return contact["beta"]
    return integrator.beta_for_restitution(contact["restitution"])


def references(contact, geometry="model"):
    """Reference summary of a contact case: the integrator's, and Hertz's when it applies.

    Returns
    -------
    (dict, dict or None, dict)
        integrator summary (with ``series``), Hertz summary for an elastic normal impact without
        spin (else None), and the integrator's model constants (kn, kt coefficient, R*, m*).
    """
    model, y0 = integrator.from_case(contact, model_beta(contact), geometry)
    ref = integrator.integrate(model, y0)
    elastic_normal = (contact["angle_deg"] == 0 and contact["spin"] == 0
                      and model_beta(contact) == 0 and contact["surface_energy"] == 0)
    hz = None
    if elastic_normal:
        hz = hertz.impact(contact["speed"], model.e_star, model.r_star, model.m_star)
    constants = {"kno": model.kn, "kso": model.kt_coef, "r_star": model.r_star,
                 "m_star": model.m_star}
    return ref, hz, constants


def rel_error(value, reference):
    """(value - reference) / |reference|; for a zero reference the absolute difference; 0 when
    both are inf (both captured), inf when one is."""
    if math.isinf(reference) or math.isinf(value):
        return 0.0 if value == reference else math.inf
    if reference == 0:
        return float(value)
    return float((value - reference) / abs(reference))


def target(contact, quantity):
    """Relative-error target of a quantity in a case (None: reported, no target stated)."""
    if quantity == "restitution":
        return TARGET_RESTITUTION
    if quantity in OBLIQUE_QUANTITIES:
        return TARGET_OBLIQUE
    return TARGET_ELASTIC if contact["beta"] == 0 else None


def is_oblique(contact):
    """True when the impact has a tangential velocity or spin."""
    return contact["angle_deg"] > 0 or contact["spin"] != 0


def _plain(summary):
    return {k: v for k, v in summary.items() if k not in ("series", "switches")}


def evaluate(contact, yade_result):
    """Compare one YADE impact with its references.

    The reference is Hertz theory for elastic normal impacts (restitution 1 exactly), the
    integrator of the model otherwise. Oblique cases and cases with adhesion also carry the
    integrator with YADE's lever arms, slip branches and adhesive force (``model_yade_geometry``),
    which isolates those differences.

    Returns
    -------
    dict
        ``table``: for each compared quantity ``yade``, ``reference``, ``rel_error``, ``target``
        and ``ok`` (None without a target); ``yade``, ``model``, ``hertz``,
        ``model_yade_geometry`` summaries; ``beta_model`` and ``beta_yade`` (YADE's betan times
        sqrt(1.5): the model's beta less the leapfrog's compensation); for oblique impacts
        without adhesion ``yade_scheme``: the replica of YADE's stepping
        (``integrator.yade_leapfrog_impact``) at YADE's betan and step; for normal impacts
        without adhesion ``leapfrog``: the restitution of YADE's discrete scheme at its betan
        (``integrator.leapfrog_restitution``), at the scene's phase (``scene``) and the mean
        over phases (``phase_mean``), with the dimensionless ``step``; YADE's ``phys`` and the
        model's constants; the force-overlap ``series`` of YADE (in contact) and the model.
    """
    ys = yade_summary(yade_result)
    ref, hz, constants = references(contact)
    names = list(NORMAL_QUANTITIES) + (list(OBLIQUE_QUANTITIES) if is_oblique(contact) else [])
    table = {}
    for name in names:
        reference = hz[name] if hz is not None else ref[name]
        err = rel_error(ys[name], reference)
        tol = target(contact, name)
        table[name] = {"yade": float(ys[name]), "reference": float(reference), "rel_error": err,
                       "target": tol, "ok": None if tol is None else abs(err) <= tol}
    geometry = None
    if is_oblique(contact) or contact["surface_energy"] > 0:
        geometry = _plain(references(contact, geometry="yade")[0])
    s = yade_result["series"]
    inside = [k for k, d in enumerate(s["overlap"]) if d > 0]
    shown = inside[::max(1, len(inside) // SERIES_POINTS)]
    phys = yade_result["phys"]
    leapfrog = None
    if not is_oblique(contact) and contact["surface_energy"] == 0:
        step = yade_result["design_step"]
        leapfrog = {"step": step, "scene": float(integrator.leapfrog_restitution(
            phys["betan"], step, [SCENE_PHASE])[0]), "phase_mean": float(np.mean(
                integrator.leapfrog_restitution(phys["betan"], step,
                                                integrator.LEAPFROG_PHASES)))}
    scheme = None
    if is_oblique(contact) and contact["surface_energy"] == 0:
        scheme = integrator.yade_leapfrog_impact(contact, phys["betan"], yade_result["dt"],
                                                 SCENE_PHASE)
    return {"contact": contact, "table": table, "yade": ys, "model": _plain(ref), "hertz": hz,
            "model_yade_geometry": geometry, "yade_scheme": scheme,
            "model_constants": constants, "phys": phys, "beta_model": model_beta(contact),
            "beta_yade": phys["betan"] * math.sqrt(1.5), "leapfrog": leapfrog,
            "dt": yade_result["dt"],
            "steps_in_contact": len(inside), "yade_version": yade_result["yade_version"],
            "series": {"yade_overlap": [s["overlap"][k] for k in shown],
                       "yade_fn": [s["fn"][k] for k in shown],
                       "model_overlap": ref["series"]["overlap"][::20].tolist(),
                       "model_fn": ref["series"]["fn"][::20].tolist()}}


def steps_per_contact(step):
    """Elastic Hertz contact time over dt for a dimensionless step ``step`` (the contact lasts
    2.9432 d_max / v with d_max = 1.25^0.4 (m* v^2/kn)^0.4)."""
    return hertz.CONTACT_TIME_FACTOR * 1.25 ** 0.4 / step


def deposit_design_steps(params):
    """The deposit's time step (s) and the dimensionless steps of its design impacts.

    Recomputed here from the schema (not read from physics.py, which runs inside YADE): the
    step dt_fraction r_min / sqrt(E/rho) of the smallest particle, a mean-size particle at the
    inlet speed on another (``"particle"``) and on the target (``"target"``).

    Returns
    -------
    (float, dict)
        dt (s) and {kind: h}, h = dt v / (m* v^2 / kn)^0.4.
    """
    young = params["young"] * params["stiffness_scale"]
    dt = params["dt_fraction"] * 0.5 * params["d_min"] / math.sqrt(young / params["density"])
    radius = 0.25 * (params["d_min"] + params["d_max"])
    return dt, {kind: _leapfrog_step(params, radius, params["inlet_speed"], kind, dt)
                for kind in ("particle", "target")}


def _leapfrog_step(params, radius_m, speed, kind, dt):
    """Dimensionless step dt v / (m* v^2/kn)^0.4 of a sphere of ``radius_m`` hitting an equal
    sphere (kind "particle") or the target ("target") at normal speed ``speed`` (m/s)."""
    scale = params["stiffness_scale"]
    mass = hertz.sphere_mass(radius_m, params["density"])
    if kind == "particle":
        e_star = hertz.effective_modulus(params["young"] * scale, params["poisson"],
                                         params["young"] * scale, params["poisson"])
        r_star, m_star = 0.5 * radius_m, 0.5 * mass
    else:
        e_star = hertz.effective_modulus(params["young"] * scale, params["poisson"],
                                         params["target_young"] * scale,
                                         params["target_poisson"])
        r_star, m_star = radius_m, mass
    kn = hertz.normal_stiffness(e_star, r_star)
    return dt * speed / (m_star * speed ** 2 / kn) ** 0.4


def deposit_damping_residuals(params, diameters_m, speeds):
    """Normal restitution a deposit's impacts get from YADE, against the model's.

    The damping is solved (as physics.py does) for the design impacts at the deposit's step;
    an impact of another size or speed has another step count per contact (~ r^-1 v^-1/5 at
    fixed dt) and so a residual. Computed with the leapfrog scheme (``integrator.
    leapfrog_restitution``), which reproduces YADE's restitution to 1e-10 (T3).

    Parameters
    ----------
    params : dict
        Deposit parameters (``core.schema.resolve``), without adhesion's effect (see the
        report: with adhesion YADE's law differs anyway).
    diameters_m, speeds : sequence of float
        Particle diameters (m) and normal impact speeds (m/s).

    Returns
    -------
    list of dict
        Per kind ("particle": two equal particles; "target"), diameter and speed: ``steps``
        (Hertz contact time over dt), ``rel_error`` of the phase-mean restitution with the
        compensated betan, ``rel_error_uncompensated`` (betan = beta / sqrt(1.5)), and
        ``phase_min``, ``phase_max``: the relative error's range over the phase of the first
        contact step.
    """
    e = params["restitution"] if params["restitution"] is not None else \
        integrator.dimensionless_restitution(params["beta"])
    dt, design = deposit_design_steps(params)
    plain = integrator.beta_for_restitution(e) / math.sqrt(1.5)
    rows = []
    for kind, design_step in design.items():
        betan = integrator.leapfrog_betan(e, design_step)
        for d in diameters_m:
            for v in speeds:
                h = _leapfrog_step(params, 0.5 * d, v, kind, dt)
                per_phase = integrator.leapfrog_restitution(betan, h, integrator.LEAPFROG_PHASES)
                uncompensated = integrator.leapfrog_restitution(plain, h,
                                                                integrator.LEAPFROG_PHASES)
                rows.append({"kind": kind, "diameter": d, "speed": v, "betan": betan,
                             "steps": steps_per_contact(h),
                             "rel_error": float(np.mean(per_phase)) / e - 1.0,
                             "rel_error_uncompensated": float(np.mean(uncompensated)) / e - 1.0,
                             "phase_min": float(per_phase.min()) / e - 1.0,
                             "phase_max": float(per_phase.max()) / e - 1.0})
    return rows


def run_case(values, workdir=None):
    """Resolve a contact case, run it in YADE and evaluate it (see ``evaluate``)."""
    contact = schema.resolve_contact(values)
    return evaluate(contact, run_yade(contact, workdir))


def _run_yade_script(args, out_name, workdir=None):
    """Run the YADE script ``args[0]`` with ``args[1:]`` (core.yadelaunch: no server
    listening; the output file's name is ``out_name`` in a temporary directory, passed where
    args hold None) and return the JSON it wrote."""
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        out_path = os.path.join(tmp, out_name)
        try:
            proc = yadelaunch.run(args[0], [out_path if a is None else a for a in args[1:]],
                                  capture_output=True, text=True, timeout=YADE_TIMEOUT_S, cwd=tmp)
        except subprocess.TimeoutExpired:
            raise UserError("yade %s did not finish in %g s" % (os.path.basename(args[0]),
                                                                YADE_TIMEOUT_S), exit_code=1)
        if proc.returncode != 0 or not os.path.exists(out_path):
            last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
            raise UserError("yade %s failed (exit %d): %s" % (os.path.basename(args[0]),
                                                              proc.returncode, last), exit_code=1)
        with open(out_path) as f:
            return json.load(f)


# Rolling and twisting resistance (the lead's scene, yade_scripts/resistance.py): a sphere on
# the plate rolls or spins and must stop at the theory's uniform rate (validation/resistance.py).
RESISTANCE_QUANTITIES = {"roll": "rolling_deceleration", "twist": "twisting_deceleration"}
# Target: the rate within 5 %. The moment caps act between checks (physics.run_check): the
# rolling spring oscillates by about +-12 % per check and the twisting moment overshoots its
# cap by up to TWIST_OVERSHOOT = 5 % (tests/test_resistance_yade.py).
TARGET_RESISTANCE = 0.05
# The stop is timed until the speed (spin) first falls below this fraction of its start.
STOP_FRACTION = 0.05


def stopping_rate(t, x):
    """Mean rate of fall of x (units/s) from the first check until x first drops below
    STOP_FRACTION of x[0]: an average over the per-check oscillation of the moment springs.

    Returns None when x never drops so far, or within three checks (too fast to time).
    """
    t, x = np.asarray(t), np.asarray(x)
    below = np.nonzero(x < STOP_FRACTION * x[0])[0]
    if len(below) == 0 or below[0] <= 3:
        return None
    k = below[0]
    return float((x[0] - x[k]) / (t[k] - t[0]))


def run_resistance(values, workdir=None):
    """Run the rolling or twisting case in YADE and compare its stopping rate with theory.

    Parameters
    ----------
    values : dict
        ``mode`` ("roll" or "twist") and deposit parameters (core.schema names).

    Returns
    -------
    dict
        ``mode``, ``params`` (resolved deposit parameters), ``table`` (one quantity, as
        ``evaluate``), ``series``: ``t`` (s), ``yade`` and ``theory`` (speed m/s when rolling,
        spin about the plate normal rad/s when twisting), and the scene's ``mass`` (kg),
        ``radius`` (m), ``load`` (N), ``check_steps``, ``dt`` (s).
    """
    from validation import resistance
    mode = values["mode"]
    params = {k: v for k, v in values.items() if k != "mode"}
    schema.resolve(params)  # a bad value is refused here, with its one-line message
    record = _run_yade_script([RESISTANCE_SCRIPT, mode, None]
                              + ["%s=%r" % item for item in params.items()],
                              "resistance.json", workdir)
    rows = np.asarray(record["rows"])
    eta = record["params"]["rolling_resistance" if mode == "roll" else "twisting_resistance"]
    if mode == "roll":
        x = rows[:, 1]
        rate = resistance.rolling_deceleration(record["mass"], record["radius"], eta,
                                               record["load"])
    else:
        x = rows[:, 3]
        rate = resistance.twisting_deceleration(record["mass"], record["radius"], eta,
                                                record["load"])
    t = rows[:, 0]
    measured = stopping_rate(t, x)
    err = math.inf if measured is None else rel_error(measured, rate)
    quantity = RESISTANCE_QUANTITIES[mode]
    return {"mode": mode, "params": record["params"], "given": params,
            "table": {quantity: {"yade": math.nan if measured is None else measured,
                                 "reference": rate, "rel_error": err,
                                 "target": TARGET_RESISTANCE,
                                 "ok": abs(err) <= TARGET_RESISTANCE}},
            "series": {"t": t.tolist(), "yade": x.tolist(),
                       "theory": np.maximum(0.0, x[0] - rate * (t - t[0])).tolist()},
            "mass": record["mass"], "radius": record["radius"], "load": record["load"],
            "check_steps": record["check_steps"], "dt": record["dt"]}


def run_suite(tests=None, progress=None, workdir=None):
    """Run the validation suite.

    Parameters
    ----------
    tests : list of str, optional
        Test ids to run (default all of SUITE).
    progress : callable(str), optional
        Called with a one-line note before each case.

    Returns
    -------
    list of dict
        Per test: ``id``, ``title``, ``kind`` and ``variants``, a list of ``evaluate`` records
        with a ``label``.
    """
    known = [t["id"] for t in SUITE]
    for name in tests or []:
        if name not in known:
            raise ValueError("unknown test %r: allowed %s" % (name, ", ".join(known)))
    out = []
    for test in SUITE:
        if tests and test["id"] not in tests:
            continue
        records = []
        for label, values in test["variants"]:
            if progress:
                progress("%s %s" % (test["id"], label))
            record = (run_resistance(values, workdir) if test["kind"] == "resistance"
                      else run_case(values, workdir))
            record["label"] = label
            records.append(record)
        out.append({"id": test["id"], "title": test["title"], "kind": test["kind"],
                    "variants": records})
    return out


# Targets of the issue, as relative errors: elastic normal impacts against Hertz, restitution
# against the integrator, oblique rebound (tangential velocity, spin) against the integrator.
TARGET_ELASTIC = 0.005
TARGET_RESTITUTION = 0.01
TARGET_OBLIQUE = 0.02

# Material sets (SI). Fly ash on a steel tube: the project's defaults. The others are of the
# kind Chung & Ooi use (glass, an aluminium and a magnesium alloy, alumina), values as commonly
# quoted for these materials; RIGID is the stiffest wall the schema allows, for their "rigid
# plane" (its 1/E still enters E*, in YADE and in the references alike).
FLY_ASH = {"young": 7.0e10, "poisson": 0.25, "density": 2300.0}
GLASS = {"young": 4.8e10, "poisson": 0.20, "density": 2800.0}
AL_ALLOY = {"young": 7.0e10, "poisson": 0.33, "density": 2700.0}
MG_ALLOY = {"young": 4.0e10, "poisson": 0.35, "density": 1800.0}
ALUMINA = {"young": 3.8e11, "poisson": 0.23, "density": 4000.0}
RIGID = {"wall_young": 1.0e13, "wall_poisson": 0.3}


def deposit_design_case(params):
    """Contact values of a deposit's design impact on the target: its mean particle at the
    inlet speed, the deposit's materials and damping, and its time step (the impact scene
    takes its step from the sphere's radius, the deposit from d_min: dt_fraction is scaled).
    Without adhesion: the damping is solved without it (docs/contact-validation.md)."""
    radius = 0.25 * (params["d_min"] + params["d_max"])
    damping = ({"restitution": params["restitution"]} if params["restitution"] is not None
               else {"beta": params["beta"]})
    return dict(damping, case="sphere-wall", radius=radius, speed=params["inlet_speed"],
                young=params["young"] * params["stiffness_scale"], poisson=params["poisson"],
                density=params["density"],
                wall_young=params["target_young"] * params["stiffness_scale"],
                wall_poisson=params["target_poisson"], friction=params["target_friction"],
                dt_fraction=params["dt_fraction"] * 0.5 * params["d_min"] / radius)
SWEEP_ANGLES_DEG = (5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)


def oblique_at_normal_speed(normal_speed, tangential_speed):
    """speed and angle_deg giving the normal and tangential speeds (m/s)."""
    return {"speed": math.hypot(normal_speed, tangential_speed),
            "angle_deg": math.degrees(math.atan2(tangential_speed, normal_speed))}


SUITE = [
    {"id": "T1", "title": "Elastic normal impact of two identical spheres",
     "kind": "elastic",
     "variants": [("fly ash R=25um v=10", dict(FLY_ASH, case="sphere-sphere")),
                  ("glass R=10mm v=10", dict(GLASS, case="sphere-sphere", radius=0.01))]},
    {"id": "T2", "title": "Elastic normal impact of a sphere with a wall, a facet and the tube",
     "kind": "elastic",
     "variants": [("fly ash on steel wall", dict(FLY_ASH, case="sphere-wall")),
                  ("fly ash on steel facet", dict(FLY_ASH, case="sphere-facet")),
                  ("fly ash on steel tube R2=10R", dict(FLY_ASH, case="sphere-tube")),
                  ("fly ash R=100um on steel tube R2=0.5mm v=2",
                   dict(FLY_ASH, case="sphere-tube", radius=100e-6, radius2=0.5e-3, speed=2.0)),
                  ("fly ash R=100um on steel wall v=2", dict(FLY_ASH, case="sphere-wall",
                                                             radius=100e-6, speed=2.0)),
                  ("Al alloy R=0.1m on rigid wall v=0.2", dict(AL_ALLOY, **RIGID,
                                                              case="sphere-wall", radius=0.1,
                                                              speed=0.2)),
                  ("Mg alloy R=0.1m on rigid wall v=0.2", dict(MG_ALLOY, **RIGID,
                                                              case="sphere-wall", radius=0.1,
                                                              speed=0.2)),
                  ("Mg alloy R=0.1m on rigid facet v=0.2", dict(MG_ALLOY, **RIGID,
                                                               case="sphere-facet", radius=0.1,
                                                               speed=0.2))]},
    {"id": "T3", "title": "Normal sphere-wall impact with damping: restitution against damping",
     "kind": "damping",
     "variants": [("e=%g" % e, dict(FLY_ASH, case="sphere-wall", restitution=e))
                  for e in (0.95, 0.9, 0.8, 0.7, 0.5, 0.3, 0.2, 0.1, 0.05)]
     + [("e=%g dt_fraction=0.05" % e, dict(FLY_ASH, case="sphere-wall", restitution=e,
                                           dt_fraction=0.05)) for e in (0.3, 0.2, 0.1)]
     + [("the default deposit's design impact on the target, at its dt",
         deposit_design_case(schema.resolve({})))]},
    {"id": "T4", "title": "Oblique sphere-wall (and sphere-tube) impact at constant speed over "
                         "incident angles",
     "kind": "oblique",
     "variants": [("fly ash e=0.5 angle=%g" % a, dict(FLY_ASH, case="sphere-wall",
                                                      restitution=0.5, angle_deg=a))
                  for a in SWEEP_ANGLES_DEG]
     + [("fly ash e=0.5 tube R2=10R angle=%g" % a, dict(FLY_ASH, case="sphere-tube",
                                                        restitution=0.5, angle_deg=a))
        for a in SWEEP_ANGLES_DEG]
     + [("alumina R=2.5mm v=3.9 mu=0.092 angle=%g" % a,
         dict(ALUMINA, case="sphere-wall", radius=2.5e-3, speed=3.9, friction=0.092,
              angle_deg=a)) for a in SWEEP_ANGLES_DEG]},
    {"id": "T5", "title": "Oblique sphere-wall impact at constant normal speed, varying "
                         "tangential speed",
     "kind": "oblique",
     "variants": [("fly ash vn=5 vt=%g" % vt, dict(FLY_ASH, case="sphere-wall", friction=0.4,
                                                   **oblique_at_normal_speed(5.0, vt)))
                  for vt in (0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 40.0)]},
    {"id": "T6", "title": "Normal sphere-wall impact with initial spin (constant normal speed)",
     "kind": "oblique",
     "variants": [("fly ash vn=5 spin*R/vn=%g" % s, dict(FLY_ASH, case="sphere-wall",
                                                         speed=5.0, spin=s * 5.0 / 25e-6))
                  for s in (-4.0, -2.0, -1.0, -0.5, 0.5, 1.0, 2.0, 4.0)]},
    {"id": "T7", "title": "Oblique impact of two identical spheres",
     "kind": "oblique",
     "variants": [("fly ash e=0.5 angle=%g" % a, dict(FLY_ASH, case="sphere-sphere",
                                                      restitution=0.5, angle_deg=a))
                  for a in SWEEP_ANGLES_DEG]},
    {"id": "T8", "title": "Impact of two spheres of different sizes",
     "kind": "elastic",
     "variants": [("R1=100um R2=10um normal", dict(FLY_ASH, case="sphere-sphere", radius=100e-6,
                                                   radius2=10e-6)),
                  ("R1=10um R2=100um normal", dict(FLY_ASH, case="sphere-sphere", radius=10e-6,
                                                   radius2=100e-6)),
                  ("R1=100um R2=10um angle=40", dict(FLY_ASH, case="sphere-sphere",
                                                     radius=100e-6, radius2=10e-6,
                                                     angle_deg=40.0))]},
]
SUITE.append(
    {"id": "T9", "title": "Normal sphere-wall (and sphere-tube) impact with DMT adhesion (the "
                         "deposits' gamma = 1 J/m^2, e = 0.1): restitution and capture against "
                         "impact speed",
     "kind": "adhesion",
     "variants": [("fly ash e=0.1 gamma=1 v=%g" % v, dict(FLY_ASH, case="sphere-wall",
                                                         restitution=0.1, surface_energy=1.0,
                                                         speed=v))
                  for v in (0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0)]
     + [("fly ash e=0.1 gamma=1 tube R2=10R v=%g" % v,
         dict(FLY_ASH, case="sphere-tube", restitution=0.1, surface_energy=1.0, speed=v))
        for v in (0.5, 1.0, 2.0, 5.0)]})


# The resistance cases run the deposits' physics on the plate: rolling at the default
# resistance for the smallest default particle at 2 m/s and a larger one at 0.5 m/s (as
# tests/test_resistance_yade.py); twisting at eta_t 0.01 (at the default 0.2 the spin stops
# within three checks, too fast to time).
_RESISTANCE_SIZES = (("d=30um v=2", {"d_min": 30e-6, "d_max": 60e-6, "inlet_speed": 2.0}),
                     ("d=60um v=0.5", {"d_min": 60e-6, "d_max": 90e-6, "inlet_speed": 0.5}))
SUITE.append(
    {"id": "T10", "title": "Rolling resistance: a sphere rolling on the plate (gamma 1 J/m^2) "
                          "stops at the rate of its rolling cap",
     "kind": "resistance",
     "variants": [("roll eta=0.2 %s" % label, dict(size, mode="roll", rolling_resistance=0.2))
                  for label, size in _RESISTANCE_SIZES]})
SUITE.append(
    {"id": "T11", "title": "Twisting resistance: a sphere spinning about the plate normal "
                          "stops at the rate of its twisting cap",
     "kind": "resistance",
     "variants": [("twist eta_t=0.01 %s" % _RESISTANCE_SIZES[0][0],
                   dict(_RESISTANCE_SIZES[0][1], mode="twist", twisting_resistance=0.01))]})


COMPARE_QUANTITIES = (NORMAL_QUANTITIES + OBLIQUE_QUANTITIES + ("vt2", "spin2")
                      + tuple(RESISTANCE_QUANTITIES.values()))


def read_compare(path):
    """Read another code's impact results for the same suite (CSV, SI units).

    Two layouts, told apart by the header:

    - summary values, ``test,variant,quantity,value``: one row per quantity of a case, with
      ``test`` a suite id (T1...), ``variant`` the case label as the report prints it and
      ``quantity`` one of COMPARE_QUANTITIES;
    - a time series, ``test,variant,t,overlap,fn``: the normal force (N) against the overlap (m)
      at times t (s) of a case, drawn on the force-overlap plots.

    Returns
    -------
    dict
        ``name`` (the file's base name), ``summary``: {(test, variant): {quantity: value}},
        ``series``: {(test, variant): {"t", "overlap", "fn": lists}}.

    Raises
    ------
    ValueError
        ``path:line: what is wrong`` for the first bad row or an unknown test, case or quantity.
    """
    labels = {t["id"]: [label for label, _ in t["variants"]] for t in SUITE}
    out = {"name": os.path.basename(path), "summary": {}, "series": {}}
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = [h.strip() for h in next(rows, [])]
        layouts = (["test", "variant", "quantity", "value"], ["test", "variant", "t", "overlap",
                                                              "fn"])
        if header not in layouts:
            raise ValueError("%s:1: header %s: expected %s or %s" % (
                path, ",".join(header), ",".join(layouts[0]), ",".join(layouts[1])))
        for line, row in enumerate(rows, start=2):
            if not row or row[0].startswith("#"):
                continue
            if len(row) != len(header):
                raise ValueError("%s:%d: %d fields, expected %d" % (path, line, len(row),
                                                                    len(header)))
            test, variant = row[0].strip(), row[1].strip()
            if test not in labels:
                raise ValueError("%s:%d: test %r: allowed %s" % (path, line, test,
                                                                 ", ".join(labels)))
            if variant not in labels[test]:
                raise ValueError("%s:%d: %s has no case %r (the report lists them)"
                                 % (path, line, test, variant))
            try:
                numbers = [float(x) for x in row[3 if header[2] == "quantity" else 2:]]
            except ValueError:
                raise ValueError("%s:%d: not a number in %s" % (path, line, ",".join(row)))
            if header[2] == "quantity":
                quantity = row[2].strip()
                if quantity not in COMPARE_QUANTITIES:
                    raise ValueError("%s:%d: quantity %r: allowed %s" % (
                        path, line, quantity, ", ".join(COMPARE_QUANTITIES)))
                out["summary"].setdefault((test, variant), {})[quantity] = numbers[0]
            else:
                series = out["series"].setdefault((test, variant),
                                                  {"t": [], "overlap": [], "fn": []})
                for key, value in zip(("t", "overlap", "fn"), numbers):
                    series[key].append(value)
    return out
