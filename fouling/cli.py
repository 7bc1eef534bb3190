"""The ``fouling`` command: one sub-command per module in ``fouling/commands``.

Every user-facing failure is one line on stderr and a non-zero exit: modules raise
``UserError`` (or ``ValueError`` from the pure functions of analysis/validation, whose messages
are written for people); anything else is reported as an internal error, and
``FOULING_DEBUG=1`` shows its traceback. Output into a pipe closed early (``fouling params |
head -3``) ends the command quietly, as a killed writer would.
"""

import argparse
import importlib
import os
import signal
import sys

import fouling
from core.errors import UserError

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

EXIT_INTERNAL, EXIT_INTERRUPTED = 70, 128 + signal.SIGINT
# A write into a closed pipe: the status a shell reports for a writer killed by SIGPIPE.
EXIT_PIPE_CLOSED = 128 + signal.SIGPIPE
# What every command's exit codes mean; a command's help lists those it can return, with its
# own meaning of a failed run (COMMAND_FAILURE).
EXIT_CODES = {
    0: "success",
    1: "the run failed",
    2: "bad input: nothing was run or written",
    3: "a deposit stopped at a time or feed limit (its files written, marked complete=false)",
    EXIT_INTERNAL: "internal error (FOULING_DEBUG=1 shows the traceback)",
    EXIT_INTERRUPTED: "interrupted",
    EXIT_PIPE_CLOSED: "the output pipe was closed early (e.g. by head)",
}
COMMAND_FAILURE = {
    "deposit": "YADE failed or the run became numerically unstable",
    "study": "a row failed (its status and message are in summary.csv)",
    "contact": "YADE failed",
    "validate": "a check is outside its target, or YADE failed",
}
COMMAND_INCOMPLETE = ("deposit",)


def exit_codes_text(command=None):
    """The 'exit codes: ...' line of ``fouling --help`` (command None) or of a command's help."""
    codes = dict(EXIT_CODES)
    if command is not None:
        if command in COMMAND_FAILURE:
            codes[1] = COMMAND_FAILURE[command]
        else:
            del codes[1]
        if command not in COMMAND_INCOMPLETE:
            del codes[3]
    return "exit codes: " + "; ".join("%d %s" % item for item in codes.items()) + "."


def build_parser():
    parser = argparse.ArgumentParser(
        prog="fouling",
        description="DEM fouling deposits in YADE, their porosity and fractal analysis.",
        epilog=exit_codes_text())
    parser.add_argument("--version", action="version", version="%(prog)s " + fouling.__version__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    for command, command_parser in sub.choices.items():
        command_parser.epilog = exit_codes_text(command)
    return parser


def main(argv=None):
    try:
        try:
            return _main(argv)
        finally:
            sys.stdout.flush()  # here, not at exit, so a closed pipe is caught below
    except BrokenPipeError:
        # Later writes (the interpreter's last flush) go nowhere instead of failing again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_PIPE_CLOSED


def _main(argv):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args) or 0
    except BrokenPipeError:
        raise
    except (UserError, ValueError, OSError) as exc:
        if os.environ.get("FOULING_DEBUG"):
            raise
        code = getattr(exc, "exit_code", 2)
        print("fouling %s: error: %s" % (args.command, str(exc).splitlines()[0] if str(exc) else
                                         type(exc).__name__), file=sys.stderr)
        return code
    except KeyboardInterrupt:
        print("fouling %s: interrupted" % args.command, file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - last line of defence: no traceback as UI
        if os.environ.get("FOULING_DEBUG"):
            raise
        print("fouling %s: internal error: %s: %s (FOULING_DEBUG=1 shows the traceback)"
              % (args.command, type(exc).__name__, exc), file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
