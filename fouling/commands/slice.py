"""``fouling slice PACKING --plane AXIS=VALUE``: one planar section of a packing, its solid fraction
and (optionally) a PNG of it."""

import json
import math
import re

from core.errors import UserError
from core.jsonfile import atomic_path

# argparse (before Python 3.13) takes "-1e-6" for an option, not a value: accept any word that
# starts like a negative number as a value, so that --px -1e-6 is refused by parse_px below.
_NEGATIVE_NUMBER = re.compile(r"^-\.?\d")


def add_px_argument(parser, default_help):
    """Add ``--px METRES`` to ``parser`` (a string, checked by ``parse_px``)."""
    parser._negative_number_matcher = _NEGATIVE_NUMBER
    parser.add_argument("--px", default=None, metavar="METRES",
                        help="pixel size of the sections, m (a finite number > 0); default "
                             + default_help)


def parse_px(text):
    """The value of ``--px`` in metres (None when not given); UserError unless finite and > 0."""
    if text is None:
        return None
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and value > 0.0):
        raise UserError("--px %s: the pixel size must be a finite number of metres > 0, "
                        "e.g. 1.5e-6" % text)
    return value


def register(sub):
    p = sub.add_parser(
        "slice", help="cut a packing with a plane: solid fraction, and a PNG of the section",
        description="Cuts the spheres of PACKING (packing.csv id,x,y,z,r in metres, or a LIGGGHTS "
                    "dump) with the plane AXIS=VALUE; each sphere it crosses gives an exact disk. "
                    "The solid fraction is the exact area of the disks' union in the window; the "
                    "image (--out) is the section rasterised at --px (a pixel is solid when its "
                    "centre is in a disk), a single-channel PNG that fouling fd reads.")
    p.add_argument("packing", metavar="PACKING", help="packing.csv or a LIGGGHTS dump")
    p.add_argument("--plane", required=True, metavar="AXIS=VALUE",
                   help="section plane, VALUE in metres, e.g. x=2.5e-4")
    p.add_argument("--window", metavar="A0,A1,B0,B1", default=None,
                   help="window in the two other axes in x,y,z order (y,z for an x-plane; "
                        "x,z for a y-plane; x,y for a z-plane), metres; default the packing's "
                        "extent")
    add_px_argument(p, "r_min/10, coarsened so the image is at most 4096 px a side")
    p.add_argument("--out", metavar="PNG", default=None,
                   help="write the section image here: 8-bit grey, solid 255, pore 0, the "
                        "second in-plane axis upwards")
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


def write_section_png(path, image):
    """Write a section image (bool (n_b, n_a), row 0 at the low b edge) as an 8-bit grey PNG,
    solid 255 and pore 0, row 0 at the top (high b), through a temporary name."""
    import cv2
    import numpy as np

    with atomic_path(path) as tmp:
        if not cv2.imwrite(tmp, np.flipud(image).astype(np.uint8) * np.uint8(255)):
            raise UserError("--out %s: cannot write the PNG there" % path)


def run(args):
    import numpy as np

    from analysis.packing import read_packing
    from analysis.sections import (parse_plane, section_disks, section_image, union_area,
                                   window_half_planes)

    axis, value = parse_plane(args.plane)
    window = None if args.window is None else _parse_window(args.window)
    px = parse_px(args.px)
    if args.out is not None and not args.out.lower().endswith(".png"):
        raise UserError("--out %r: the image is written as PNG; give a name ending in .png"
                        % args.out)
    packing = read_packing(args.packing)
    image, window, px = section_image(packing.centres_m, packing.radii_m, axis, value, window,
                                      px)
    disk_c, disk_r, _ = section_disks(packing.centres_m, packing.radii_m, axis, value)
    a0, a1, b0, b1 = window
    solid_fraction = union_area(disk_c, disk_r, *window_half_planes(window)) / (
        (a1 - a0) * (b1 - b0))
    result = {"packing": args.packing, "plane": {"axis": axis, "value_m": value},
              "window_m": list(window), "px": px, "shape": list(image.shape),
              "solid_fraction": solid_fraction, "pore_fraction": 1.0 - solid_fraction,
              "pixel_solid_fraction": float(np.mean(image))}
    if args.out is not None:
        write_section_png(args.out, image)
        result["out"] = args.out
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        print("plane %s=%g m: solid fraction %.6f, pore fraction %.6f (exact disks); image %dx%d "
              "px of %g m, pixel solid fraction %.6f%s"
              % (axis, value, solid_fraction, 1.0 - solid_fraction, image.shape[1],
                 image.shape[0], px, result["pixel_solid_fraction"],
                 "; written to %s" % args.out if args.out else ""))
    return 0
