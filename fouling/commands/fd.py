"""``fouling fd``: fractal dimension of a binary image (set or its contours) or of a profile."""

import contextlib
import csv
import json
import math
import os
import sys

from core.errors import UserError

KINDS = ("set", "contour", "profile")


# A colour pixel is in the set when it is dark and opaque: luminance (ITU-R BT.601, as OpenCV
# converts colour to grey) and alpha below and from half of full scale.
COLOUR_RULE = ("colour (RGB) and RGBA PNGs: the set is the pixels whose luminance "
               "0.299 R + 0.587 G + 0.114 B is below half of full scale (dark) and whose alpha "
               "is at least half (opaque)")


def register(sub):
    p = sub.add_parser("fd", help="box-counting dimension of a binary PNG (the set or its "
                       "contours) or of a height profile CSV (x,h)")
    p.add_argument("input", metavar="IMAGE_OR_PROFILE",
                   help="a PNG: grey with two values (0 = background, the nonzero value = the "
                   "set), or %s; or for --of profile a CSV with header x,h" % COLOUR_RULE)
    p.add_argument("--of", choices=KINDS, default="set",
                   help="what to measure: the set's pixels, the contours of the set, or the "
                   "graph of a profile (default: set)")
    p.add_argument("--method", choices=("boxcount", "higuchi"), default="boxcount",
                   help="profile estimator (only with --of profile; default: boxcount)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


@contextlib.contextmanager
def _quiet_stderr():
    """File descriptor 2 sent to /dev/null: libpng and OpenCV print their own decoding errors
    there, past Python's sys.stderr; ours say it in one line."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def image_to_set(image):
    """The set of a decoded PNG (OpenCV's channel order): bool (h, w), or a str saying why the
    image is refused. Grey: binary, nonzero = the set; colour and RGBA: ``COLOUR_RULE``."""
    import numpy as np

    if image.ndim == 2:
        values = np.unique(image)
        if len(values) > 2 or (len(values) == 2 and values[0] != 0):
            return ("not binary (%d grey levels, from %d to %d); a grey PNG needs exactly two "
                    "values, 0 = background and one nonzero value = the set, or use a colour "
                    "PNG (%s)" % (len(values), values[0], values[-1], COLOUR_RULE))
        return image != 0
    if image.shape[2] not in (3, 4):
        return ("a %d-channel image; fd reads grey, colour (RGB) and RGBA PNGs"
                % image.shape[2])
    half = (np.iinfo(image.dtype).max + 1) / 2.0
    b, g, r = (image[:, :, i].astype(float) for i in range(3))
    dark = 0.299 * r + 0.587 * g + 0.114 * b < half
    return dark & (image[:, :, 3] >= half) if image.shape[2] == 4 else dark


def read_set_png(path):
    """The set of a grey, colour or RGBA PNG (see ``image_to_set``) as a bool array (h, w);
    UserError otherwise."""
    import cv2

    if not str(path).lower().endswith(".png"):
        raise UserError("%s: expected a PNG image (or use --of profile for a CSV)" % path)
    if not os.path.isfile(path):
        raise UserError("%s: no such file" % path)
    cv2.setLogLevel(0)  # silent: a file OpenCV cannot decode is reported below
    with _quiet_stderr():
        image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise UserError("%s: cannot decode it as a PNG image (truncated or not a PNG)" % path)
    found = image_to_set(image)
    if isinstance(found, str):
        raise UserError("%s: %s" % (path, found))
    return found


def read_profile_csv(path):
    """Columns x and h of a CSV with header ``x,h`` (float lists); UserError naming the line."""
    try:
        handle = open(path, newline="", encoding="utf-8")
    except OSError as exc:
        raise UserError("%s: cannot open it (%s)" % (path, exc.strerror))
    try:
        with handle:
            return _profile_columns(path, csv.reader(handle))
    except UnicodeDecodeError as exc:
        raise UserError("%s: not a text file (byte %d is not UTF-8); --of profile reads a CSV "
                        "with header x,h" % (path, exc.start)) from None


def _profile_columns(path, rows):
    """x and h of the rows of a profile CSV (``read_profile_csv``)."""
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

        if str(args.input).lower().endswith(".png"):
            raise UserError("%s: --of profile reads a CSV with header x,h, not an image; for a "
                            "PNG use --of set or --of contour" % args.input)
        from analysis.profile import MIN_SAMPLES, profile_dimension
        x, h = read_profile_csv(args.input)
        if len(x) < MIN_SAMPLES:
            raise UserError("%s: %d data lines; a profile needs at least %d"
                            % (args.input, len(x), MIN_SAMPLES))
        return profile_dimension(np.array(x), np.array(h), method=args.method)
    if args.method != "boxcount":
        raise UserError("--method applies to --of profile only")
    mask = read_set_png(args.input)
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
    print("fitted sizes %g to %g %s (%d of %d counted), %s"
          % (lo, hi, unit, int(fit.fit_mask.sum()), len(fit.sizes),
             fit.range_rule or "as given"))
    if args.of != "profile":
        print("a single grid placement would move D by %.4f (sd over placements); pixel "
              "offset of the fitted law %+.2f px" % (fit.offset_sd, fit.pixel_offset))
    print("method: %s" % fit.method)
    return 0
