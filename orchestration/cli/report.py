"""``heli-cosim report OUT [OUT ...]`` and the run commands' ``--report``: the report of
an output folder (or of several runs overlaid) written as one HTML page (heli_cosim.report);
``run --live``: the page served while the run flies, its report after (report.live)."""
import contextlib
import sys

from ..errors import UsageError
from ..report.write import report


def cmd_report(args):
    path = report(args.folders, args.out)
    print(f"report: {path}")
    return 0


def after_run(args, code):
    """A run command given --report: its folder's report written after it (a run that
    failed part way has one too, of its rows kept); the command's exit status unchanged."""
    folder = getattr(args, "written_to", None)
    if not getattr(args, "report", False) or folder is None or code not in (0, 1) or \
            getattr(args, "reported", False):                  # (--live wrote it)
        return code
    try:
        print(f"report: {report([folder])}")
    except UsageError as error:
        print(f"heli-cosim: warning: no report: {error}", file=sys.stderr)
    return code


@contextlib.contextmanager
def live_served(spec, args):
    """``with live_served(spec, args) as live:`` a run's live view (--live PORT, report.live)
    served while the body flies it (``live``: its feed; None without --live), its address
    on stderr; after the run the report written (printed as --report prints it) and the
    pages attached handed over to it before the command ends."""
    from ..report.live import serving
    with serving(spec.live_view, tell=_tell) as view:
        yield view and view.feed
        path = view and view.finish(spec.output_dir)
        if path:
            print(f"report: {path}", flush=True)
            args.reported = True
        elif view and view.unwritten:
            print(f"heli-cosim: warning: no report: {view.unwritten}", file=sys.stderr)


def _tell(line):
    print(f"heli-cosim: {line}", file=sys.stderr, flush=True)


def add_report_flag(p):
    p.add_argument("--report", action="store_true", help="also write the results' report, "
                   "one self-contained HTML page (report.html in the output folder; "
                   "heli-cosim report)")


def add_parser(sub):
    r = sub.add_parser("report", help="one self-contained HTML page of an output folder's "
                       "results (run, compare, montecarlo, sweep, steps, tune), or of "
                       "several runs overlaid")
    r.add_argument("folders", metavar="OUT", nargs="+", help="the output folder; several "
                   "run folders: their runs overlaid")
    r.add_argument("--out", metavar="FILE.html", help="the page to write (default: "
                   "report.html in OUT; overlay.html in the first OUT for several)")
    r.set_defaults(run=cmd_report)
