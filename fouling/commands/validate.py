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
    d = what.add_parser("deposit", help="run the deposit limits (ballistic sticking, rolling "
                        "to a stable site, the KPZ surface) and write report.md, results.json "
                        "and figures")
    size = d.add_mutually_exclusive_group()
    size.add_argument("--quick", dest="mode", action="store_const", const="quick",
                      help="a few tens of grains, seconds of CPU: checks the machinery, not "
                      "the literature values")
    size.add_argument("--full", dest="mode", action="store_const", const="full",
                      help="the report's deposits (the default; about an hour on 2 cores)")
    d.add_argument("--out", default=os.path.join("runs", "deposit-validation"),
                   help="output directory (default %(default)s)")
    d.add_argument("--deposits", metavar="DIR", help="keep the deposits in DIR (those already "
                   "there with the same parameters are measured again, not rerun); default a "
                   "temporary directory, removed")
    d.add_argument("--jobs", type=int, default=1, help="deposits run at a time (default 1)")
    d.add_argument("--quiet", action="store_true", help="no progress lines")
    d.set_defaults(func=run_deposit_limits, mode="full")


def _report_dir(out):
    """Create the report directory ``out`` (refused: empty, not a directory, not writable)
    before the suite's minutes of YADE, not after them."""
    if not out:
        raise UserError('--out "": give a directory for the report')
    if os.path.exists(out) and not os.path.isdir(out):
        raise UserError("--out %s exists and is not a directory" % out)
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        raise UserError("cannot create output directory %s: %s" % (out, exc.strerror))
    if not os.access(out, os.W_OK | os.X_OK):
        raise UserError("cannot write into output directory %s: permission denied" % out)


def _write_into(out, prefix, write):
    """Run ``write(tmp)`` (it returns the names it wrote) in a temporary directory inside
    ``out`` and move the files in at the end, so a failure leaves nothing half written."""
    tmp = tempfile.mkdtemp(prefix=prefix, dir=out)
    try:
        for name in write(tmp):
            os.replace(os.path.join(tmp, name), os.path.join(out, name))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _machine_line(version):
    return "Machine: %s, %d cores, %s; YADE %s; date %s UTC" % (
        platform.platform(), os.cpu_count(), platform.python_version(), version,
        datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M"))


def run_contact(args):
    from validation import contact_suite, report
    tests = [t.strip() for t in args.tests.split(",")] if args.tests else None
    compare = contact_suite.read_compare(args.compare) if args.compare else None
    _report_dir(args.out)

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
              _machine_line(version)]
    _write_into(args.out, ".contact-validation-",
                lambda tmp: report.write_report(results, tmp, header, compare))
    n_checks, n_failed = report.summary_counts(results)
    print("%s: %d checks with a target, %d outside it" % (
        os.path.join(args.out, "report.md"), n_checks, n_failed))
    if n_failed:
        raise UserError("%d of %d checks outside their target (see %s)" % (
            n_failed, n_checks, os.path.join(args.out, "report.md")), exit_code=1)
    return 0


def run_deposit_limits(args):
    import time
    from validation import deposit_report, deposit_suite
    if args.jobs < 1:
        raise UserError("--jobs=%d: allowed an integer >= 1" % args.jobs)
    _report_dir(args.out)
    if args.deposits:
        _report_dir(args.deposits)

    def progress(note):
        if not args.quiet:
            print("running %s" % note, file=sys.stderr, flush=True)

    start = time.time()
    results = deposit_suite.run_suite(args.mode, args.deposits, args.jobs, progress)
    wall_s = time.time() - start
    first = results["cases"]["ballistic"]["seeds"][0]
    options = ["--" + args.mode, "--out", args.out, "--jobs", str(args.jobs)] + (
        ["--deposits", args.deposits] if args.deposits else [])
    cpu_s = sum(rec["yade_cpu_s"] or 0.0 for case in results["cases"].values()
                for rec in case["seeds"])
    header = ["Command: `fouling validate deposit %s`" % " ".join(options),
              _machine_line(first.get("yade_version", "(see scene.json)")),
              "Commit: %s; wall %.0f s for this command (deposits reused from --deposits are "
              "not rerun), YADE CPU %.0f s over the deposits" % (
                  _commit(), wall_s, cpu_s)]
    _write_into(args.out, ".deposit-validation-",
                lambda tmp: deposit_report.write_report(results, tmp, header))
    print(os.path.join(args.out, "report.md"))
    return 0


def _commit():
    """The repository's commit (and '+ changes' when its tracked files differ), or 'unknown'."""
    import subprocess
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    try:
        head = subprocess.run(["git", "-C", repo, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", repo, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + (" + changes" if dirty else "")
