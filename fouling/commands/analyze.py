"""``fouling analyze RUN_DIR``: porosity, stereology and fractal dimensions of one deposit."""

import json
import sys

from fouling.commands.slice import add_px_argument, parse_px


def register(sub):
    p = sub.add_parser(
        "analyze", help="analyse a deposit: porosity, stereology, fractal dimensions, figures",
        description="Analyses RUN_DIR/packing.csv with the target described in "
                    "RUN_DIR/scene.json (any DEM code's packing works): sections across the "
                    "tube or the plate, porosity (per section, against wall distance, bulk), "
                    "stereology, box-counting dimensions of the pore contours and of the outer "
                    "profile, coordination number. Writes RUN_DIR/analysis.json and PNG figures.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="directory with packing.csv and scene.json")
    add_px_argument(p, "r_min/10, at most 4096 px a side")
    p.add_argument("--json", action="store_true", help="print analysis.json's content")
    p.set_defaults(func=run)


def _dimension(fit):
    """The pooled D with its interval and the planes' spread, or "none" with the reason."""
    if fit["dimension"] is None:
        return "none (%s: %s)" % (fit["status"], fit["note"])
    text = "%.3f [%.3f, %.3f]" % (fit["dimension"], fit["ci95"][0], fit["ci95"][1])
    if fit["dimension_sd"] is not None:
        text += " (planes %.3f sd %.3f)" % (fit["dimension_mean"], fit["dimension_sd"])
    return text


def run(args):
    from analysis.analyze import analyze_run

    result = analyze_run(args.run_dir, px_m=parse_px(args.px))
    for warning in result["warnings"]:
        print("fouling analyze: warning: %s" % warning, file=sys.stderr)
    if args.json:
        print(json.dumps(result, indent=1))
        return 0
    print("%s: %d particles on a %s%s, %d planes x = %s mm, px %.3g um"
          % (args.run_dir, result["particles"], result["target"],
             " (%d not connected to it left out)" % result["particles_not_connected"]
             if result["particles_not_connected"] else "",
             len(result["analysed"]["planes_x_m"]),
             ", ".join("%.4g" % (x * 1e3) for x in result["analysed"]["planes_x_m"]),
             result["analysed"]["px_m"] * 1e6))
    sd = result["porosity_sd"]
    print("porosity %.4f (%s), bulk %.4f%s" % (
        result["porosity"], "one plane" if sd is None else "sd %.4f over planes" % sd,
        result["bulk_porosity"], "" if result["porosity_note"] is None else
        " (%s: %s)" % (result["porosity_status"], result["porosity_note"])))
    for skip in result["analysed"]["planes_skipped"]:
        print("plane x = %.4g mm skipped: %s" % (skip["x_m"] * 1e3, skip["reason"]))
    print("D pore contours %s; D outer profile box %s, Higuchi %s" % (
        _dimension(result["fd_pore_contour"]), _dimension(result["fd_surface_profile"]),
        _dimension(result["fd_surface_profile_higuchi"])))
    print("S_V %.4g 1/m (perimeter), %.4g 1/m (intercepts); coordination number %.3f"
          % (result["specific_surface_per_m"], result["specific_surface_intercept_per_m"],
             result["coordination_number"]))
    print("wrote %s/analysis.json and %s" % (args.run_dir, ", ".join(result["figures"])))
    return 0
