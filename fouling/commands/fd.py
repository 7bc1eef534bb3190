"""``fouling fd``: fractal dimension of a binary image (set or its contours) or of a profile."""

import csv
import json
import math
import os

from fouling.errors import UserError

KINDS = ("set", "contour", "profile")


def register(sub):
    p = sub.add_parser("fd", help="box-counting dimension of a binary PNG (the set or its "
                       "contours) or of a height profile CSV (x,h)")
    p.add_argument("input", metavar="IMAGE_OR_PROFILE",
                   help="a single-channel binary PNG (nonzero pixels are the set), or for "
                   "--of profile a CSV with header x,h")
    p.add_argument("--of", choices=KINDS, default="set",
                   help="what to measure: the set's pixels, the contours of the set, or the "
                   "graph of a profile (default: set)")
    p.add_argument("--method", choices=("boxcount", "higuchi"), default="boxcount",
                   help="profile estimator (only with --of profile; default: boxcount)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def read_binary_png(path):
    """The set of a single-channel binary PNG as a bool array (h, w); UserError otherwise."""
    import cv2
    import numpy as np

    if not str(path).lower().endswith(".png"):
        raise UserError("%s: expected a PNG image (or use --of profile for a CSV)" % path)
    if not os.path.isfile(path):
        raise UserError("%s: no such file" % path)
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise UserError("%s: cannot read it as a PNG image" % path)
    if image.ndim != 2:
        raise UserError("%s: a %d-channel (colour or alpha) image; fd needs a single-channel "
                        "binary PNG (0 = background, one nonzero value = the set)"
                        % (path, image.shape[2]))
    values = np.unique(image)
    if len(values) > 2 or (len(values) == 2 and values[0] != 0):
        raise UserError("%s: not binary (%d grey levels, from %d to %d); fd needs exactly two "
                        "values, 0 = background and one nonzero value = the set"
                        % (path, len(values), values[0], values[-1]))
    return image != 0


def read_profile_csv(path):
    """Columns x and h of a CSV with header ``x,h`` (float lists); UserError naming the line."""
    try:
        handle = open(path, newline="")
    except OSError as exc:
        raise UserError("%s: cannot open it (%s)" % (path, exc.strerror))
    with handle:
        rows = csv.reader(handle)
        header = next(rows, None)
        if header is None or [c.strip() for c in header] != ["x", "h"]:
            raise UserError("%s line 1: the header must be 'x,h', got %r"
                            % (path, ",".join(header or [])))
        x, h = [], []
        for line, row in enumerate(rows, start=2):
            if not row:
                continue
            if len(row) != 2:
                raise UserError("%s line %d: expected 2 values (x,h), got %d"
                                % (path, line, len(row)))
            for name, text, out in (("x", row[0], x), ("h", row[1], h)):
                try:
                    value = float(text)
                except ValueError:
                    raise UserError("%s line %d: %s = %r is not a number"
                                    % (path, line, name, text)) from None
                if not math.isfinite(value):
                    raise UserError("%s line %d: %s = %r is not a finite number"
                                    % (path, line, name, text.strip()))
                out.append(value)
    return x, h


def _measure(args):
    if args.of == "profile":
        import numpy as np

        from analysis.profile import MIN_SAMPLES, profile_dimension
        x, h = read_profile_csv(args.input)
        if len(x) < MIN_SAMPLES:
            raise UserError("%s: %d data lines; a profile needs at least %d"
                            % (args.input, len(x), MIN_SAMPLES))
        return profile_dimension(np.array(x), np.array(h), method=args.method)
    if args.method != "boxcount":
        raise UserError("--method applies to --of profile only")
    mask = read_binary_png(args.input)
    if args.of == "set":
        from analysis.boxcount import box_count_dimension
        return box_count_dimension(mask)
    from analysis.contours import contour_dimension
    return contour_dimension(mask)


def run(args):
    try:
        fit = _measure(args)
    except ValueError as exc:
        raise UserError("%s: %s" % (args.input, exc)) from None
    if args.json:
        out = dict(fit.to_dict(), input=str(args.input), of=args.of)
        print(json.dumps(out, indent=1))
        return 0
    unit = "x units" if args.of == "profile" else "px"
    lo, hi = fit.to_dict()["fit_range"]
    print("D = %.4f  (95%% interval %.4f to %.4f, R^2 = %.5f)"
          % (fit.dimension, fit.ci95[0], fit.ci95[1], fit.r2))
    print("fitted sizes %g to %g %s (%d of %d counted)"
          % (lo, hi, unit, int(fit.fit_mask.sum()), len(fit.sizes)))
    if args.of != "profile":
        print("a single grid placement would move D by %.4f (sd over placements); pixel "
              "offset of the fitted law %+.2f px" % (fit.offset_sd, fit.pixel_offset))
    print("method: %s" % fit.method)
    return 0
