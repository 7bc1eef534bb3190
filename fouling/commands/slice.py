"""``fouling slice PACKING --plane AXIS=VALUE``: one planar section of a packing, its solid fraction
and (optionally) a PNG of it."""

import json
import os

from fouling.errors import UserError


def register(sub):
    p = sub.add_parser(
        "slice", help="cut a packing with a plane: solid fraction, and a PNG of the section",
        description="Cuts the spheres of PACKING (packing.csv id,x,y,z,r in metres, or a LIGGGHTS "
                    "dump) with the plane AXIS=VALUE; each sphere it crosses gives an exact disk, "
                    "rasterised at --px (a pixel is solid when its centre is in a disk).")
    p.add_argument("packing", metavar="PACKING", help="packing.csv or a LIGGGHTS dump")
    p.add_argument("--plane", required=True, metavar="AXIS=VALUE",
                   help="section plane, VALUE in metres, e.g. x=2.5e-4")
    p.add_argument("--window", metavar="A0,A1,B0,B1", default=None,
                   help="image window in the two other axes in x,y,z order (y,z for an x-plane; "
                        "x,z for a y-plane; x,y for a z-plane), metres; default the packing's "
                        "extent")
    p.add_argument("--px", type=float, default=None, metavar="METRES",
                   help="pixel size; default r_min/10, coarsened so the image is at most 4096 px "
                        "a side")
    p.add_argument("--out", metavar="PNG", default=None, help="write the section image here")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def _parse_window(text):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 4:
        raise UserError("--window %r: expected four numbers A0,A1,B0,B1 in metres" % text)
    return tuple(values)


def run(args):
    from analysis import plots
    from analysis.packing import read_packing
    from analysis.sections import AXES, in_plane_axes, parse_plane, section_image

    axis, value = parse_plane(args.plane)
    window = None if args.window is None else _parse_window(args.window)
    if args.out is not None and not args.out.lower().endswith(".png"):
        raise UserError("--out %r: the image is written as PNG; give a name ending in .png"
                        % args.out)
    packing = read_packing(args.packing)
    image, window, px = section_image(packing.centres_m, packing.radii_m, axis, value, window,
                                      args.px)
    solid_fraction = float(image.mean())
    result = {"packing": args.packing, "plane": {"axis": axis, "value_m": value},
              "window_m": list(window), "px": px, "shape": list(image.shape),
              "solid_fraction": solid_fraction, "pore_fraction": 1.0 - solid_fraction}
    if args.out is not None:
        tmp = "%s.tmp%d.png" % (args.out, os.getpid())
        try:
            plots.plot_section(image, image, [], window, px, tmp,
                               "Section %s = %.4g mm of %s, solid fraction %.4f"
                               % (axis, value * 1e3, os.path.basename(args.packing),
                                  solid_fraction),
                               axis_names=tuple(AXES[i] for i in in_plane_axes(axis)),
                               key="grey: solid, white: pore")
            os.replace(tmp, args.out)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        result["out"] = args.out
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        print("plane %s=%g m: %dx%d px of %g m, solid fraction %.6f, pore fraction %.6f%s"
              % (axis, value, image.shape[1], image.shape[0], px, solid_fraction,
                 1.0 - solid_fraction, "; image: %s" % args.out if args.out else ""))
    return 0
