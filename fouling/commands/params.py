"""``fouling params``: every deposit parameter with unit, default, range and help."""

import json

from core import schema


def register(sub):
    p = sub.add_parser("params", help="list every parameter (unit, default, range, help)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args):
    if args.json:
        rows = [{"name": q.name, "type": q.kind.__name__, "unit": q.unit, "default": q.default,
                 "allowed": q.allowed(), "group": q.group, "help": q.help}
                for q in schema.PARAMS.values()]
        print(json.dumps(rows, indent=1))
    else:
        print(schema.describe())
    return 0
