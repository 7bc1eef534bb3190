"""``fouling deposit``: one DEM deposit on a tube or a plate, run in YADE."""

import sys

from core import schema, stability
from core.rundeposit import run_deposit


def register(sub):
    p = sub.add_parser("deposit", help="simulate one deposit in YADE",
                       description="Simulate one fly-ash deposit in YADE and write packing.csv, "
                                   "scene.json and VTK files into DIR.")
    p.add_argument("--scene", choices=schema.PARAMS["scene"].choices,
                   help="target (default %s)" % schema.PARAMS["scene"].default)
    p.add_argument("--params", metavar="FILE.toml",
                   help="read parameters from a TOML file of flat name = value pairs (fouling "
                        "params lists the names; e.g. studies/example.toml); --set and --scene "
                        "override it, and scene.json records it under params_file")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="set a parameter (fouling params lists them); repeatable")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    p.add_argument("--threads", type=int, default=1,
                   help="OpenMP threads of YADE (default 1: byte-reproducible packings)")
    p.add_argument("--force", action="store_true",
                   help="replace DIR if it is a deposit folder this project wrote (a finished, "
                        "stopped or failed run's, analysed or not); anything else is refused "
                        "before YADE starts, and so are the working directory, its parents and "
                        "the home directory")
    p.set_defaults(func=run)


def run(args):
    from_file = schema.load_params_file(args.params) if args.params is not None else {}
    given = schema.parse_assignments(args.set)
    if args.scene:
        if given.get("scene", args.scene) != args.scene:
            raise schema.ParamError("--scene %s contradicts --set scene=%s"
                                    % (args.scene, given["scene"]))
        given["scene"] = args.scene
    # fails here, before anything starts, on a bad value
    params = schema.resolve(dict(from_file, **given))
    stability.check_stability(params)
    record = ({"params_file": {"path": args.params, "params": from_file}}
              if args.params is not None else None)
    scene = run_deposit(params, args.out, threads=args.threads, force=args.force,
                        progress=lambda line: print(line, file=sys.stderr, flush=True),
                        record=record)
    counts = scene["counts"]
    print("deposit complete: %d particles at rest on the %s; %d fed, capture efficiency %.3f; "
          "%s" % (counts["deposited"], params["scene"], counts["fed"],
                  scene["capture_efficiency"], args.out))
    return 0
