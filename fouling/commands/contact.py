"""``fouling contact``: one two-body impact in YADE, compared with Hertz theory / the model."""

import json
import math

from core import schema
from core.errors import UserError

# Names of the oblique quantities in this command's output.
OUTPUT_NAMES = {"vt1": "rebound_tangential_velocity", "spin1": "rebound_spin"}


def register(sub):
    p = sub.add_parser(
        "contact", help="run one impact (sphere-sphere, sphere-wall, sphere-facet, sphere-tube) in "
        "YADE and compare contact time, max overlap, max force, restitution and the oblique "
        "rebound with Hertz theory or the model's integrator")
    p.add_argument("--case", required=True, choices=schema.CONTACT_CASES)
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="contact parameter (repeatable): %s" % ", ".join(
                       n for n in schema.CONTACT_PARAMS if n != "case"))
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def parse_sets(assignments, case):
    """Contact parameter values from NAME=VALUE strings, checked (ParamError names the fault)."""
    values = schema.parse_assignments(assignments, schema.CONTACT_PARAMS)
    if "case" in values:
        raise UserError("give the case with --case, not --set case=...")
    return schema.resolve_contact(dict(values, case=case))


def run(args):
    contact = parse_sets(args.set, args.case)
    # imported here: numpy/scipy are only needed once the input is known to be good
    from validation import contact_suite
    record = contact_suite.evaluate(contact, contact_suite.run_yade(contact))
    reference = "hertz" if record["hertz"] else "model"
    table = {OUTPUT_NAMES.get(q, q): {k: _finite(row[k]) for k in ("yade", "reference",
                                                                    "rel_error")}
             for q, row in record["table"].items()}
    if args.json:
        print(json.dumps({"case": contact["case"], "parameters": contact,
                          "reference_source": reference, "dt": record["dt"],
                          "captured": {"yade": record["yade"]["captured"],
                                       "reference": record["model"]["captured"]},
                          "steps_in_contact": record["steps_in_contact"], **table}, indent=1))
        return 0
    print("%s: %s; reference: %s; dt %.4g s, %d steps in contact" % (
        contact["case"], ", ".join("%s=%s" % (k, v) for k, v in contact.items() if k != "case"),
        "Hertz theory" if reference == "hertz" else "the model's integrator", record["dt"],
        record["steps_in_contact"]))
    print("%-29s %14s %14s %11s" % ("quantity", "YADE", "reference", "rel. error"))
    for name, row in table.items():
        print("%-29s %14s %14s %11s" % (name, _text(row["yade"]), _text(row["reference"]),
                                        _text(row["rel_error"], percent=True)))
    return 0


def _finite(x):
    """x, or None for inf (a captured sphere has no contact time); JSON has no inf."""
    return x if math.isfinite(x) else None


def _text(x, percent=False):
    if x is None:
        return "captured" if not percent else "-"
    return "%+.4f%%" % (100 * x) if percent else "%.7g" % x
