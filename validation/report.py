"""Markdown report and PNG figures of the contact validation suite.

``write_report(results, out_dir, header, compare)`` takes ``contact_suite.run_suite`` output and
writes ``report.md``, ``results.json`` and one figure per test (YADE and the references on the
same axes, another code's values too when ``compare`` is given) into ``out_dir``.
"""

import json
import math
import os
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from analysis.plots import save_png  # noqa: E402
from core import schema  # noqa: E402
from validation import contact_suite, integrator  # noqa: E402

UNITS = {"contact_time": "s", "max_overlap": "m", "max_force": "N", "restitution": "-",
         "vt1": "m/s", "spin1": "rad/s", "vt2": "m/s", "spin2": "rad/s",
         "rolling_deceleration": "m/s^2", "twisting_deceleration": "rad/s^2"}


def _figure(n_axes):
    fig, axes = plt.subplots(1, n_axes, figsize=(5.2 * n_axes, 4.0), squeeze=False)
    return fig, list(axes[0])


def _title(ax, test):
    ax.set_title("\n".join(textwrap.wrap("%s: %s" % (test["id"], test["title"]), 60)),
                 fontsize=9)


def _save(fig, out_dir, name):
    fig.tight_layout()
    save_png(fig, os.path.join(out_dir, name), dpi=110)
    return name


def plot_force_overlap(test, out_dir, compare=None):
    """Normal force against overlap, each case scaled by its Hertz maxima."""
    fig, (ax,) = _figure(1)
    x = np.linspace(0.0, 1.0, 200)
    ax.plot(x, x ** 1.5, "k-", lw=1.2, label="Hertz: F/F_max = (d/d_max)^1.5")
    for k, rec in enumerate(test["variants"]):
        ref = rec["hertz"] or rec["model"]
        s = rec["series"]
        ax.plot(np.asarray(s["yade_overlap"]) / ref["max_overlap"],
                np.asarray(s["yade_fn"]) / ref["max_force"], "o", ms=3.5, mfc="none",
                color="C%d" % k, label="YADE: %s" % rec["label"])
        other = (compare or {}).get("series", {}).get((test["id"], rec["label"]))
        if other:
            ax.plot(np.asarray(other["overlap"]) / ref["max_overlap"],
                    np.asarray(other["fn"]) / ref["max_force"], "x", ms=4, color="C%d" % k,
                    label="%s: %s" % (compare["name"], rec["label"]))
    ax.set_xlabel("overlap / Hertz max overlap")
    ax.set_ylabel("normal force / Hertz max force")
    _title(ax, test)
    ax.legend(fontsize=7)
    return _save(fig, out_dir, "%s_force_overlap.png" % test["id"])


def _other_values(compare, test_id, records, quantity):
    summary = (compare or {}).get("summary", {})
    return [summary.get((test_id, r["label"]), {}).get(quantity, math.nan) for r in records]


def plot_damping(test, out_dir, compare=None):
    """Restitution against the model's damping ratio beta, and YADE's relative error."""
    fig, (ax, ax_err) = _figure(2)
    betas = np.linspace(0.0, 1.1 * max(r["beta_model"] for r in test["variants"]), 41)
    ax.plot(betas, [integrator.dimensionless_restitution(b) for b in betas], "k-", lw=1.2,
            label="model (integrator)")
    groups = {}
    for rec in test["variants"]:
        groups.setdefault(rec["contact"]["dt_fraction"], []).append(rec)
    for k, (fraction, recs) in enumerate(sorted(groups.items(), reverse=True)):
        b = [r["beta_model"] for r in recs]
        e = [r["yade"]["restitution"] for r in recs]
        ax.plot(b, e, "o", mfc="none", color="C%d" % k, label="YADE, dt_fraction %.3g" % fraction)
        ax_err.plot(b, [100 * r["table"]["restitution"]["rel_error"] for r in recs], "o-",
                    color="C%d" % k, label="YADE, dt_fraction %.3g" % fraction)
        # what YADE gave before the leapfrog compensation (the scheme reproduces YADE to 1e-10)
        plain = [integrator.leapfrog_restitution(r["beta_model"] / math.sqrt(1.5),
                                                 r["leapfrog"]["step"],
                                                 [contact_suite.SCENE_PHASE])[0]
                 / r["table"]["restitution"]["reference"] - 1.0 for r in recs]
        ax_err.plot(b, 100 * np.asarray(plain), "x--", color="C%d" % k, lw=0.8,
                    label="leapfrog with betan = beta / sqrt(1.5) (uncompensated)")
        other = _other_values(compare, test["id"], recs, "restitution")
        if not all(math.isnan(v) for v in other):
            ax.plot(b, other, "x", color="C%d" % k, label="%s" % compare["name"])
    ax_err.axhspan(-100 * test["variants"][0]["table"]["restitution"]["target"],
                   100 * test["variants"][0]["table"]["restitution"]["target"], color="0.9",
                   label="target")
    ax.set_xlabel("model damping ratio beta (secant form)")
    ax.set_ylabel("normal restitution e_n")
    ax_err.set_xlabel("model damping ratio beta (secant form)")
    ax_err.set_ylabel("YADE e_n relative error vs model (%)")
    _title(ax, test)
    for a in (ax, ax_err):
        a.legend(fontsize=7)
    return _save(fig, out_dir, "%s_restitution.png" % test["id"])


def _sweep_axis(test_id, contact):
    """x value and label of an oblique sweep."""
    vn = contact["speed"] * math.cos(math.radians(contact["angle_deg"]))
    if test_id == "T5":
        vt = contact["speed"] * math.sin(math.radians(contact["angle_deg"]))
        return vt / vn, "initial tangential / normal speed"
    if test_id == "T6":
        return contact["spin"] * contact["radius"] / vn, "initial spin * R / normal speed"
    return contact["angle_deg"], "incident angle (deg)"


def _initial_tangential_or_normal(contact):
    """Sphere 1's tangential speed before the impact (m/s), or its normal speed when zero."""
    angle = math.radians(contact["angle_deg"])
    share = 1.0
    if contact["case"] == "sphere-sphere":
        share = contact["radius2"] ** 3 / (contact["radius"] ** 3 + contact["radius2"] ** 3)
    vt = contact["speed"] * math.sin(angle) * share
    return vt if vt > 0 else contact["speed"] * math.cos(angle) * share


def _series_key(label):
    """Group label of a sweep's case: the label without its swept value."""
    return label.rsplit(" ", 1)[0]


def _series_groups(test):
    """A sweep's records by series (``_series_key`` of their labels), in table order."""
    groups = {}
    for rec in test["variants"]:
        groups.setdefault(_series_key(rec["label"]), []).append(rec)
    return groups


def plot_oblique(test, out_dir, compare=None):
    """Rebound tangential velocity and spin (scaled by the impact speed) along a sweep."""
    fig, (ax_v, ax_w) = _figure(2)
    groups = _series_groups(test)
    xlabel = ""
    for k, (name, recs) in enumerate(groups.items()):
        xs, xlabel = zip(*[_sweep_axis(test["id"], r["contact"]) for r in recs])
        xlabel = xlabel[0]
        vt_scale = np.array([_initial_tangential_or_normal(r["contact"]) for r in recs])
        spin_scale = np.array([r["contact"]["speed"] / r["contact"]["radius"] for r in recs])
        for ax, key, scale in ((ax_v, "vt1", vt_scale), (ax_w, "spin1", spin_scale)):
            ax.plot(xs, [r["model"][key] for r in recs] / scale, "-", color="C%d" % k,
                    label="model: %s" % name)
            ax.plot(xs, [r["model_yade_geometry"][key] for r in recs] / scale, ":",
                    color="C%d" % k, label="model, YADE lever/branch")
            ax.plot(xs, [r["yade"][key] for r in recs] / scale, "o", mfc="none",
                    color="C%d" % k, label="YADE")
            if all(r["yade_scheme"] for r in recs):
                ax.plot(xs, [r["yade_scheme"][key] for r in recs] / scale, "+", ms=7,
                        color="C%d" % k, label="replica of YADE's stepping")
            other = np.array(_other_values(compare, test["id"], recs, key))
            if not np.all(np.isnan(other)):
                ax.plot(xs, other / scale, "x", color="C%d" % k, label=compare["name"])
    ax_v.set_ylabel("tangential restitution: vt1 after / before\n(over the normal speed if "
                    "vt1 before = 0)")
    ax_w.set_ylabel("rebound spin * R / impact speed")
    for ax in (ax_v, ax_w):
        ax.set_xlabel(xlabel)
        ax.axhline(0.0, color="0.8", lw=0.8)
        ax.legend(fontsize=6)
    _title(ax_v, test)
    return _save(fig, out_dir, "%s_oblique.png" % test["id"])


def plot_adhesion(test, out_dir, compare=None):
    """Restitution against impact speed with adhesion (0 = captured), one colour per series of
    the sweep: the model, the model with YADE's adhesive force, and YADE."""
    fig, (ax,) = _figure(1)
    groups = _series_groups(test)
    for k, (name, recs) in enumerate(groups.items()):
        base, colour = recs[0]["contact"], "C%d" % k
        v = [r["contact"]["speed"] for r in recs]
        speeds = np.geomspace(min(v), max(v), 30)
        beta = contact_suite.model_beta(base)
        for geometry, style, kind in (("model", "-", "model"),
                                      ("yade", ":", "model, YADE's adhesive force")):
            e = [integrator.integrate(*integrator.from_case(dict(base, speed=u), beta, geometry))
                 ["restitution"] for u in speeds]
            ax.plot(speeds, e, style, color=colour, lw=1.2, label="%s: %s" % (kind, name))
        ax.plot(v, [r["yade"]["restitution"] for r in recs], "o", mfc="none", color=colour,
                label="YADE")
        other = _other_values(compare, test["id"], recs, "restitution")
        if not all(math.isnan(x) for x in other):
            ax.plot(v, other, "x", color=colour, label=compare["name"])
    ax.set_xscale("log")
    ax.set_xlabel("impact speed (m/s)")
    ax.set_ylabel("normal restitution (0 = captured)")
    _title(ax, test)
    ax.legend(fontsize=7)
    return _save(fig, out_dir, "%s_adhesion.png" % test["id"])


def plot_resistance(test, out_dir, compare=None):
    """Rolling speed or spin about the plate normal against time: YADE at each check and the
    theory's uniform deceleration from the same start. (``compare`` has no time series for
    these cases: its rates go into the table.)"""
    fig, (ax,) = _figure(1)
    for k, rec in enumerate(test["variants"]):
        s = rec["series"]
        t = 1e6 * np.asarray(s["t"])
        ax.plot(t, s["yade"], "o", ms=3.5, mfc="none", color="C%d" % k,
                label="YADE: %s" % rec["label"])
        ax.plot(t, s["theory"], "-", color="C%d" % k, lw=1.0, label="theory")
    ax.set_xlabel("time (us)")
    ax.set_ylabel("rolling speed (m/s)" if test["variants"][0]["mode"] == "roll"
                  else "spin about the plate normal (rad/s)")
    ax.axhline(0.0, color="0.8", lw=0.8)
    _title(ax, test)
    ax.legend(fontsize=7)
    return _save(fig, out_dir, "%s_resistance.png" % test["id"])


PLOTS = {"elastic": plot_force_overlap, "damping": plot_damping, "oblique": plot_oblique,
         "adhesion": plot_adhesion, "resistance": plot_resistance}


def _fmt(x):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else "%.6g" % x


def _parameters_table(test):
    """Markdown table of each case's parameters that differ between cases or from defaults."""
    if test["kind"] == "resistance":
        return _resistance_parameters(test)
    contacts = [r["contact"] for r in test["variants"]]
    # radius2 is the second sphere's or the tube's; a wall or facet has none
    has_radius2 = any(c["case"] in ("sphere-sphere", "sphere-tube") for c in contacts)
    names = [p for p in schema.CONTACT_PARAMS
             if (any(c[p] != schema.CONTACT_PARAMS[p].default for c in contacts)
                 or p in ("case", "radius", "speed")) and (p != "radius2" or has_radius2)]
    lines = ["| case | " + " | ".join("%s (%s)" % (n, schema.CONTACT_PARAMS[n].unit)
                                     for n in names) + " |",
             "|---" * (len(names) + 1) + "|"]
    for rec in test["variants"]:
        lines.append("| %s | " % rec["label"] + " | ".join(
            str(rec["contact"][n]) if isinstance(rec["contact"][n], str)
            else _fmt(rec["contact"][n]) for n in names) + " |")
    unchanged = [p for p in schema.CONTACT_PARAMS if p not in names]
    lines.append("")
    lines.append("Other parameters at their defaults: " + ", ".join(
        "%s = %s %s" % (p, schema.CONTACT_PARAMS[p].default, schema.CONTACT_PARAMS[p].unit)
        for p in unchanged) + ".")
    return lines


def _resistance_parameters(test):
    """The deposit parameters each resistance case sets (the others are the schema's
    defaults), and what the scene derived from them."""
    names = sorted({n for r in test["variants"] for n in r["given"]})
    lines = ["| case | " + " | ".join("%s (%s)" % (n, schema.PARAMS[n].unit) for n in names)
             + " | radius (m) | load F (N) | steps per check |",
             "|---" * (len(names) + 4) + "|"]
    for rec in test["variants"]:
        lines.append("| %s | " % rec["label"] + " | ".join(_fmt(rec["params"][n]) for n in names)
                     + " | %s | %s | %d |" % (_fmt(rec["radius"]), _fmt(rec["load"]),
                                              rec["check_steps"]))
    lines += ["", "Other deposit parameters at the schema's defaults (surface_energy %g J/m^2, "
              "so the load is the Hertz load of adhesion plus weight). Scene: "
              "yade_scripts/resistance.py, run as a subprocess; theory: "
              "validation/resistance.py. The rate is the mean fall from the first check until "
              "the speed (spin) first drops below %g of its start." % (
                  schema.PARAMS["surface_energy"].default, contact_suite.STOP_FRACTION)]
    return lines


def _results_table(test, compare):
    other = compare["name"] if compare else None
    head = "| case | quantity | YADE | reference | rel. error | target | ok |"
    rule = "|---|---|---|---|---|---|---|"
    if other:
        head += " %s | its rel. error |" % other
        rule += "---|---|"
    lines = [head, rule]
    for rec in test["variants"]:
        ref_name = ("theory" if test["kind"] == "resistance"
                    else "Hertz" if rec["hertz"] else "model")
        for q, row in rec["table"].items():
            ok = "—" if row["ok"] is None else ("yes" if row["ok"] else "**NO**")
            target = "—" if row["target"] is None else "%.1f%%" % (100 * row["target"])
            line = "| %s | %s (%s, %s) | %s | %s | %+.3f%% | %s | %s |" % (
                rec["label"], q, UNITS[q], ref_name, _fmt(row["yade"]), _fmt(row["reference"]),
                100 * row["rel_error"], target, ok)
            if other:
                value = compare["summary"].get((test["id"], rec["label"]), {}).get(q)
                err = "—" if value is None else "%+.3f%%" % (
                    100 * (value - row["reference"]) / abs(row["reference"]))
                line += " %s | %s |" % (_fmt(value), err)
            lines.append(line)
    return lines


def _oblique_lines(test):
    """Where YADE's oblique rebound differs from the model's: the lever arm and slip branch
    (the integrator with YADE's, against the model), YADE's stepping (the replica against that
    integrator), and what is left (YADE against the replica)."""
    recs = [r for r in test["variants"] if r.get("yade_scheme")]
    if not recs:
        return []
    lines = ["Decomposition of YADE's difference from the model (relative, for spin1 and vt1): "
             "**lever** = the integrator with YADE's lever arm and slip branch against the "
             "model; **step** = the replica of YADE's stepping (validation/integrator.py "
             "`yade_leapfrog_impact`, same betan, dt and phase) against that integrator; "
             "**rest** = YADE against the replica.", "",
             "| case | spin1 lever | spin1 step | spin1 rest | vt1 lever | vt1 step | vt1 rest |",
             "|---|---|---|---|---|---|---|"]
    for r in recs:
        cells = []
        for key in ("spin1", "vt1"):
            model, geom = r["model"][key], r["model_yade_geometry"][key]
            scheme, yade = r["yade_scheme"][key], r["yade"][key]
            cells += ["%+.3f%%" % (100 * contact_suite.rel_error(geom, model)),
                      "%+.3f%%" % (100 * contact_suite.rel_error(scheme, geom)),
                      "%+.1e" % contact_suite.rel_error(yade, scheme)]
        lines.append("| %s | " % r["label"] + " | ".join(cells) + " |")
    return lines + [""]


def _damping_lines(test):
    """Table of the damping physics.py gave YADE in the damped normal cases, against the
    leapfrog scheme it was solved for."""
    recs = [r for r in test["variants"] if r.get("beta_model", 0) > 0 and r["leapfrog"]]
    if not recs:
        return []
    lines = ["Damping: the model's beta (the integrator's root of e(beta)); YADE's betan * "
             "sqrt(1.5) as physics.py solved it for YADE's leapfrog at this impact's step "
             "(steps: Hertz contact time / dt); the leapfrog's restitution at that betan, mean "
             "over the phase of the first contact step (what physics.py solves to the model's "
             "e) and at this scene's phase (0.5), against YADE's:", "",
             "| case | beta (model) | betan sqrt(1.5) (YADE) | compensation | steps | e leapfrog "
             "phase mean | e leapfrog phase 0.5 | e YADE | YADE - leapfrog 0.5 |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in recs:
        lf = r["leapfrog"]
        lines.append("| %s | %.6f | %.6f | %+.2f%% | %.0f | %.6f | %.8f | %.8f | %+.1e |" % (
            r["label"], r["beta_model"], r["beta_yade"],
            100 * (r["beta_yade"] / r["beta_model"] - 1),
            contact_suite.steps_per_contact(lf["step"]), lf["phase_mean"], lf["scene"],
            r["yade"]["restitution"], r["yade"]["restitution"] - lf["scene"]))
    return lines + [""]


# The deposit residual table: sizes across the default range (d_min, mean, d_max) and impact
# speeds from settling to fast impacts.
RESIDUAL_DIAMETERS_M = (30e-6, 45e-6, 60e-6)
RESIDUAL_SPEEDS = (0.2, 0.5, 1.0, 2.0, 5.0)


def _deposit_residual_lines(rows, params):
    lines = ["### The deposits' damping at other sizes and speeds", "",
             "physics.py solves betan for a deposit's design impacts (a mean particle, d = "
             "%.0f um, at the inlet speed %g m/s, on another particle and on the target) at its "
             "step (dt_fraction %g of the P-wave step of d_min = %.0f um). Other impacts have "
             "other step counts (~ r^-1 v^-1/5), so their phase-mean restitution differs from "
             "the model's e = %g by (leapfrog scheme, which reproduces YADE to 1e-10 above):"
             % (0.5e6 * (params["d_min"] + params["d_max"]), params["inlet_speed"],
                params["dt_fraction"], 1e6 * params["d_min"],
                params["restitution"]), "",
             "| pair | d (um) | v (m/s) | steps | rel. error | uncompensated | range over "
             "phase |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| %s | %.0f | %g | %.0f | %+.2f%% | %+.2f%% | %+.2f%% .. %+.2f%% |" % (
            "two particles" if r["kind"] == "particle" else "on the target",
            1e6 * r["diameter"], r["speed"], r["steps"], 100 * r["rel_error"],
            100 * r["rel_error_uncompensated"], 100 * r["phase_min"], 100 * r["phase_max"]))
    return lines + [""]


def summary_counts(results):
    """(checks with a target, checks outside it) over all tests."""
    rows = [row for test in results for rec in test["variants"] for row in rec["table"].values()
            if row["ok"] is not None]
    return len(rows), sum(1 for row in rows if not row["ok"])


def write_report(results, out_dir, header, compare=None):
    """Write report.md, results.json and the figures into out_dir (which must exist).

    Parameters
    ----------
    results : list of dict
        ``contact_suite.run_suite`` output.
    header : list of str
        Lines put first (the command, machine, date, YADE version).
    compare : dict, optional
        ``contact_suite.read_compare`` output.

    Returns
    -------
    list of str
        Names of the files written.
    """
    n_checks, n_failed = summary_counts(results)
    deposit = schema.resolve({})
    residuals = contact_suite.deposit_damping_residuals(deposit, RESIDUAL_DIAMETERS_M,
                                                        RESIDUAL_SPEEDS)
    lines = ["# Contact-physics validation: YADE Hertz-Mindlin against Hertz theory and the "
             "model's integrator", ""] + header + [
        "", "%d checks with a target, %d outside it." % (n_checks, n_failed), "",
        "Reference: Hertz theory for elastic normal impacts, otherwise the independent "
        "integrator of the model (validation/integrator.py). Oblique figures also show the "
        "integrator with YADE's lever arm and slip branch (dotted), which isolates that "
        "difference. Restitution is the normal one along the normal at first touch; rebound "
        "velocities and spins are those of sphere 1 (the impacting sphere). Where the reference is 0 "
        "(a captured sphere's restitution) the rel. error column holds the absolute "
        "difference; a captured sphere's contact time is inf.", ""]
    written = []
    for test in results:
        lines += ["## %s: %s" % (test["id"], test["title"]), ""]
        lines += _parameters_table(test) + [""]
        name = PLOTS[test["kind"]](test, out_dir, compare)
        written.append(name)
        lines += ["![%s](%s)" % (test["id"], name), ""]
        lines += _results_table(test, compare) + [""]
        lines += _damping_lines(test) + _oblique_lines(test)
        if test["kind"] == "damping":
            lines += _deposit_residual_lines(residuals, deposit)
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump({"header": header, "tests": results, "deposit_damping": residuals}, f,
                  default=float)
    return written + ["report.md", "results.json"]
