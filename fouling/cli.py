"""The ``fouling`` command: one sub-command per module in ``fouling/commands``.

Every user-facing failure is one line on stderr and a non-zero exit: modules raise
``UserError`` (or ``ValueError`` from the pure functions of analysis/validation, whose messages
are written for people); anything else is reported as an internal error, and
``FOULING_DEBUG=1`` shows its traceback.
"""

import argparse
import importlib
import os
import sys

from fouling.errors import UserError

# Each module defines register(subparsers), adding a parser whose default `func(args)` runs it
# and returns the exit code.
COMMAND_MODULES = [
    "fouling.commands.params",
    "fouling.commands.deposit",
    "fouling.commands.study",
    "fouling.commands.slice",
    "fouling.commands.analyze",
    "fouling.commands.fd",
    "fouling.commands.contact",
    "fouling.commands.validate",
]


def build_parser():
    parser = argparse.ArgumentParser(
        prog="fouling",
        description="DEM fouling deposits in YADE, their porosity and fractal analysis.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args) or 0
    except (UserError, ValueError, OSError) as exc:
        if os.environ.get("FOULING_DEBUG"):
            raise
        code = getattr(exc, "exit_code", 2)
        print("fouling %s: error: %s" % (args.command, str(exc).splitlines()[0] if str(exc) else
                                         type(exc).__name__), file=sys.stderr)
        return code
    except KeyboardInterrupt:
        print("fouling %s: interrupted" % args.command, file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - last line of defence: no traceback as UI
        if os.environ.get("FOULING_DEBUG"):
            raise
        print("fouling %s: internal error: %s: %s (FOULING_DEBUG=1 shows the traceback)"
              % (args.command, type(exc).__name__, exc), file=sys.stderr)
        return 70


if __name__ == "__main__":
    sys.exit(main())
