"""Markdown report and PNG figures of the deposit limits (``deposit_suite.run_suite`` output).

``write_report(results, out_dir, header)`` writes ``report.md``, ``results.json`` and the figures
into ``out_dir`` and returns their names.
"""

import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from core.jsonfile import write_json  # noqa: E402
from validation import deposit_limits as dl  # noqa: E402

# (quantity, case, literature key or None, label)
ROWS = (
    ("solid_fraction", "ballistic", "ballistic_solid_fraction", "bulk solid fraction"),
    ("coordination", "ballistic", "ballistic_coordination", "bulk mean coordination"),
    ("moved_fraction", "ballistic", None, "fraction moved > %g d after first contact"
     % dl.MOVED_TOL_D),
    ("alpha_probe", "ballistic", "kpz_roughness_exponent",
     "landing surface: roughness exponent alpha, C(r)"),
    ("profile_boxcount_d_probe", "ballistic", None,
     "landing surface: profile box-count D (KPZ: 2 - alpha = %.2f)" % dl.KPZ_PROFILE_DIMENSION),
    ("profile_higuchi_d_probe", "ballistic", None,
     "landing surface: profile Higuchi D (KPZ: 2 - alpha = %.2f)" % dl.KPZ_PROFILE_DIMENSION),
    ("alpha_line", "ballistic", None, "outer profile (analysis): alpha, C(r)"),
    ("profile_boxcount_d_line", "ballistic", None, "outer profile (analysis): box-count D"),
    ("profile_higuchi_d_line", "ballistic", None, "outer profile (analysis): Higuchi D"),
)


SURFACE_TITLES = {"probe": "landing surface", "line": "outer profile (analysis)"}


def _save(fig, out_dir, name):
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    plt.close(fig)
    return name


def _fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return "%.*f" % (digits, x)


def plot_solid_profiles(results, out_dir):
    """Slab solid fraction against height for every deposit, the bulk window marked."""
    fig, axes = plt.subplots(1, 1, figsize=(5.6, 4.0), squeeze=False)
    for ax, (case, key) in zip(axes[0], (("ballistic", "ballistic_solid_fraction"),)):
        d = results["cases"][case]["params"]["d_min"]
        for k, rec in enumerate(results["cases"][case]["seeds"]):
            prof = rec["solid_profile"]
            ax.plot(np.asarray(prof["z_m"]) / d, prof["fraction"], "-", color="C%d" % k,
                    lw=1, label="seed %d" % rec["seed"])
            z0, z1 = rec["window_m"]["z"]
            ax.axvspan(z0 / d, z1 / d, color="C%d" % k, alpha=0.08)
        ax.axhline(results["literature"][key]["value"], color="k", ls="--", lw=1,
                   label="literature %.2f" % results["literature"][key]["value"])
        ax.set_xlabel("height above the plate / d")
        ax.set_ylabel("solid fraction of a %.1f d slab" % 0.5)
        ax.set_title("%s: slab solid fraction (shaded: bulk windows)" % case, fontsize=9)
        ax.legend(fontsize=7)
    return _save(fig, out_dir, "solid_fraction_profile.png")


def plot_correlation(results, out_dir, surface):
    """C(r) of every deposit's ``surface`` ("probe" or "line") with the fit range, and the
    local slopes."""
    fig, axes = plt.subplots(1, 2, figsize=(10.4, 4.0), squeeze=False)
    ax, ax2 = axes[0]
    alpha_ref = results["literature"]["kpz_roughness_exponent"]["value"]
    for case, marker in (("ballistic", "o"),):
        d = results["cases"][case]["params"]["d_min"]
        for k, rec in enumerate(results["cases"][case]["seeds"]):
            s = rec["surface"][surface]
            r, c, mask = np.asarray(s["r_m"]) / d, np.asarray(s["c_m"]) / d, np.asarray(
                s["fit_mask"], bool)
            color = "C%d" % k
            ax.loglog(r, c, marker + "-", ms=3, mfc="none", lw=0.8, color=color,
                      label="%s seed %d" % (case, rec["seed"]))
            if mask.any():
                ax.loglog(r[mask], c[mask], marker, ms=4, color=color)
            if s["local_slopes"] is not None:
                mid = np.sqrt(r[1:] * r[:-1])
                ax2.semilogx(mid, s["local_slopes"], marker + "-", ms=3, lw=0.8, color=color)
    d = results["cases"]["ballistic"]["params"]["d_min"]
    rec = results["cases"]["ballistic"]["seeds"][0]["surface"][surface]
    r = np.asarray(rec["r_m"]) / d
    mask = np.asarray(rec["fit_mask"], bool)
    if mask.any():
        r0 = r[mask][0]
        c0 = np.asarray(rec["c_m"])[mask][0] / d
        rr = r[mask]
        ax.loglog(rr, c0 * (rr / r0) ** alpha_ref, "k--", lw=1.2,
                  label="slope %.2f (KPZ)" % alpha_ref)
        for a in (ax, ax2):
            a.axvspan(rr[0], rr[-1], color="0.5", alpha=0.1)
    ax.set_xlabel("r / d")
    ax.set_ylabel("C(r) / d")
    ax.set_title("%s: height-height correlation (filled: fitted lags, shaded: fit range)"
                 % SURFACE_TITLES[surface], fontsize=9)
    ax.legend(fontsize=6)
    ax2.axhline(alpha_ref, color="k", ls="--", lw=1, label="KPZ alpha %.2f" % alpha_ref)
    ax2.axhline(1.0, color="0.5", ls=":", lw=1, label="smooth (alpha 1)")
    ax2.set_xlabel("r / d")
    ax2.set_ylabel("local slope d ln C / d ln r")
    ax2.set_title("local slopes", fontsize=9)
    ax2.legend(fontsize=7)
    return _save(fig, out_dir, "height_correlation_%s.png" % surface)


def plot_displacement(results, out_dir):
    """Distribution of each sphere's lateral distance from the line it was fed along."""
    fig, axes = plt.subplots(1, 1, figsize=(5.6, 4.0), squeeze=False)
    ax = axes[0][0]
    for k, rec in enumerate(results["cases"]["ballistic"]["seeds"]):
        dist = np.asarray(rec["displacement_d_sorted"])
        frac = 1.0 - np.arange(len(dist)) / len(dist)
        ax.loglog(np.maximum(dist, 1e-6), frac, "-", lw=1, color="C%d" % k,
                  label="seed %d" % rec["seed"])
    ax.axvline(dl.MOVED_TOL_D, color="k", ls=":", lw=1, label="moved: > %g d" % dl.MOVED_TOL_D)
    ax.set_xlabel("lateral distance from the fed line / d")
    ax.set_ylabel("fraction of spheres farther")
    ax.set_title("where spheres rest against where they first touched", fontsize=9)
    ax.legend(fontsize=6)
    return _save(fig, out_dir, "displacement_after_contact.png")


def _table(results):
    lines = ["| case | quantity | literature | measured mean | 95 % interval | SD | seeds | "
             "per seed |", "|---|---|---|---|---|---|---|---|"]
    for quantity, case, key, label in ROWS:
        s = results["cases"][case]["summary"][quantity]
        lit = _fmt(results["literature"][key]["value"], 2) if key else "-"
        interval = ("%s to %s" % (_fmt(s["lo"]), _fmt(s["hi"])) if s["lo"] is not None
                    else "-")
        lines.append("| %s | %s | %s | %s | %s | %s | %d | %s |" % (
            case, label, lit, _fmt(s["mean"]), interval, _fmt(s["sd"]), s["n"],
            ", ".join(_fmt(v) for v in s["per_seed"])))
    return lines


def _runs_table(results):
    lines = ["| case | seed | particles | fed | removed | stop | steps | YADE CPU s | bulk "
             "window z / d | spheres in window | coordination (all, centres) | coordination "
             "(scene.json) | displacement / d: median, 90 %, max |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for case, block in results["cases"].items():
        d = block["params"]["d_min"]
        for rec in block["seeds"]:
            c = rec["counts"]
            z0, z1 = rec["window_m"]["z"]
            disp = rec["displacement_d"]
            lines.append("| %s | %d | %d | %d | %d | %s | %d | %s | %.1f to %.1f | %d | %.3f "
                         "| %.3f | %.3f, %.3f, %.3f |" % (
                             case, rec["seed"], rec["n"], c["fed"],
                             c["removed_missed"] + c["removed_rebound"], rec["stop_reason"],
                             rec["steps"], _fmt(rec["yade_cpu_s"], 1), z0 / d, z1 / d,
                             rec["n_window"], rec["coordination_all"],
                             rec["coordination_scene"], disp["p50"], disp["p90"],
                             disp["max"]))
    return lines


def _params_lines(results):
    lines = []
    for case, block in results["cases"].items():
        p = block["params"]
        keys = ("n_particles", "section_length", "plate_width", "d_min", "surface_energy",
                "inlet_speed", "friction", "target_friction", "rolling_resistance",
                "twisting_resistance", "restitution", "gravity", "feed_rate",
                "stiffness_scale", "rest_ke_fraction", "freeze", "lean", "feed_after_landing",
                "check_contact_times", "dt_fraction")
        lines.append("- %s: %s" % (case, ", ".join("%s=%s" % (k, p[k]) for k in keys)))
    return lines


def write_report(results, out_dir, header):
    """Write report.md, results.json and the figures into ``out_dir``; return their names."""
    st = results["settings"]
    figures = [plot_solid_profiles(results, out_dir), plot_correlation(results, out_dir, "probe"),
               plot_correlation(results, out_dir, "line"), plot_displacement(results, out_dir)]
    write_json(os.path.join(out_dir, "results.json"), results)
    lit = results["literature"]
    fit_note = ["%s %s seed %d: %s" % (case, name, rec["seed"], s["note"])
                for case, block in results["cases"].items() for rec in block["seeds"]
                for name, s in rec["surface"].items() if s["note"]]
    lines = ["# Deposit limits: the deposit scene against published packings", ""] + [
        h + "  " for h in header] + [
        "", "Equal spheres (d = %.3g m) fed straight down onto the plate; mode `%s`."
        % (results["cases"]["ballistic"]["params"]["d_min"], results["mode"]), "",
        "## Measured against the literature", ""] + _table(results) + [
        "", "Intervals: t-based over the seeds (95 %%). Bulk window: %g d in from the plate's "
        "open edges, from %g d above the plate to %g d below the mean landing surface. Solid "
        "fraction: exact sphere-slab volumes of the spheres centred in the window. "
        "Coordination: contacts (centre distance <= (r_i + r_j)(1 + %g)) of the spheres "
        "centred in the window, with any sphere. C(r) from the top-surface height field "
        "sampled every %g d over the window, fitted from %g d to %g of the window's side; "
        "the profile dimensions are the analysis' estimators on the field's rows over the same "
        "lags." % (st["margin_d"], st["margin_d"], st["margin_d"], st["contact_rel_tol"],
                   st["height_step_d"], st["fit_min_d"], st["fit_max_fraction"]), ""]
    if fit_note:
        lines += ["Surface fits not made:", ""] + ["- " + n for n in fit_note] + [""]
    lines += ["## Runs", ""] + _runs_table(results) + ["", "## Parameters", ""] + \
        _params_lines(results) + ["", "## Sources", ""] + [
        "- %s: %s" % (k, v["source"]) for k, v in lit.items()] + ["", "## Figures", ""] + [
        "![%s](%s)" % (f[:-4], f) for f in figures] + [""]
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(lines))
    return ["report.md", "results.json"] + figures
