"""``fouling validate contact``: the contact-physics validation suite and its report."""

import datetime
import os
import platform
import shutil
import sys
import tempfile

from core.errors import UserError


def register(sub):
    p = sub.add_parser("validate", help="validation suites (contact: YADE impacts against Hertz "
                       "theory and the model's integrator, modelled on Chung & Ooi 2011)")
    what = p.add_subparsers(dest="suite", metavar="SUITE", required=True)
    c = what.add_parser("contact", help="run the contact suite, write report.md, results.json "
                        "and figures")
    c.add_argument("--out", default=os.path.join("runs", "contact-validation"),
                   help="output directory (default %(default)s)")
    c.add_argument("--compare", metavar="FILE", help="another code's results (CSV, see "
                   "docs/contact-validation.md) to put in the same tables and plots")
    c.add_argument("--tests", metavar="IDS", help="comma-separated test ids (default all: "
                   "T1..T11)")
    c.add_argument("--quiet", action="store_true", help="no progress lines")
    c.set_defaults(func=run_contact)


def run_contact(args):
    from validation import contact_suite, report
    tests = [t.strip() for t in args.tests.split(",")] if args.tests else None
    compare = contact_suite.read_compare(args.compare) if args.compare else None
    if not args.out:
        raise UserError('--out "": give a directory for the report')
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise UserError("--out %s exists and is not a directory" % args.out)
    try:  # before the suite's minutes of YADE, not after them
        os.makedirs(args.out, exist_ok=True)
    except OSError as exc:
        raise UserError("cannot create output directory %s: %s" % (args.out, exc.strerror))
    if not os.access(args.out, os.W_OK | os.X_OK):
        raise UserError("cannot write into output directory %s: permission denied" % args.out)

    def progress(note):
        if not args.quiet:
            print("running %s" % note, file=sys.stderr, flush=True)

    results = contact_suite.run_suite(tests, progress=progress)
    # the resistance scene does not record YADE's version; the impacts do
    version = next((r["yade_version"] for t in results for r in t["variants"]
                    if "yade_version" in r), "(not recorded by the resistance scene)")
    options = ["--out", args.out] + (["--compare", args.compare] if args.compare else []) \
        + (["--tests", args.tests] if args.tests else [])
    header = ["Command: `fouling validate contact %s`" % " ".join(options),
              "Machine: %s, %d cores, %s; YADE %s; date %s UTC" % (
                  platform.platform(), os.cpu_count(), platform.python_version(), version,
                  datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M"))]
    # everything is written to a temporary directory beside the output and moved in at the end
    tmp = tempfile.mkdtemp(prefix=".contact-validation-", dir=args.out)
    try:
        names = report.write_report(results, tmp, header, compare)
        for name in names:
            os.replace(os.path.join(tmp, name), os.path.join(args.out, name))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n_checks, n_failed = report.summary_counts(results)
    print("%s: %d checks with a target, %d outside it" % (
        os.path.join(args.out, "report.md"), n_checks, n_failed))
    if n_failed:
        raise UserError("%d of %d checks outside their target (see %s)" % (
            n_failed, n_checks, os.path.join(args.out, "report.md")), exit_code=1)
    return 0
