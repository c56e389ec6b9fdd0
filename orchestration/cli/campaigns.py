"""``heli-cosim montecarlo``, ``sweep`` and ``steps``: their options (and a --spec file's
keys) read into the spec of the run (specs.py) and a Cluster, the campaign functions
called (heli_cosim.campaigns), the results printed."""
import functools
import signal
import sys
from pathlib import Path

from ..analysis.tracking import STEADY_NOTE, shown
from ..campaigns.cluster import ClusterLost
from ..campaigns.flight import Cluster
from ..errors import UsageError
from ..campaigns.isolation import DEFAULT_RUN_TIMEOUT
from ..campaigns.montecarlo import montecarlo
from ..campaigns.steps import steps
from ..campaigns.sweep import CHANNELS, sweep
from .report import add_report_flag
from .specs import campaign_keys, spec_of

# a campaign's own keys a --spec file may hold beside the run's: key -> the option's dest
CLUSTER_KEYS = {"workers": "workers", "scheduler": "scheduler", "run_timeout": "run_timeout"}
OWN = {"montecarlo": {"runs": "runs", "spread": "spread", "seed": "seed"},
       "sweep": {"parameter": "parameter", "values": "values", "couple": "couple"},
       "steps": {"steps": "steps", "resolution": "resolution"}}


def campaign_of(args, kind):
    """(the spec of every run, the Cluster) of a campaign command's options, over its
    --spec file's keys (the run's, the campaign's own and the cluster's)."""
    own = {**OWN[kind], **CLUSTER_KEYS}
    campaign_keys(args, own)
    for key, dest in OWN[kind].items():
        if getattr(args, dest, None) is None:
            raise UsageError(f"--{dest}: needed (or a --spec file's {key})")
    return spec_of(args, own), cluster_of(args)


def cluster_of(args):
    tls = (args.tls_ca_file, args.tls_cert, args.tls_key)
    return Cluster(args.workers, args.scheduler, args.run_timeout,
                   tls if any(tls) else None, reuse_instances=not args.no_reuse)


def _interrupted(report, total, table):
    """The line of a campaign stopped by Ctrl-C or SIGTERM; exit 128 + the signal (130,
    143) as for an interrupted run; --resume goes on from its journal."""
    name = report["interrupted"] if isinstance(report["interrupted"], str) else "SIGINT"
    print(f"heli-cosim: campaign interrupted by {name} after {report['runs_done']} of "
          f"{total} runs; their rows kept in {table} (--resume goes on)", file=sys.stderr)
    return 128 + signal.Signals[name]


def _cluster_kept(command):
    """A campaign whose Dask cluster went away part way failed there, neither bad input
    nor a fault of ours: one line, exit 1 (its rows kept; --resume flies the rest)."""
    @functools.wraps(command)
    def run(args):
        try:
            return command(args)
        except ClusterLost as error:
            print(f"heli-cosim: {' '.join(str(error).split())}", file=sys.stderr)
            return 1
    return run


@_cluster_kept
def cmd_montecarlo(args):
    spec, cluster = campaign_of(args, "montecarlo")
    args.written_to = spec.output_dir                  # (--report: report.py)
    done = montecarlo(spec.output_dir, args.runs, args.spread, args.seed, spec, cluster,
                      args.resume)
    text, report = done.text, done.report
    out = Path(spec.output_dir)
    if report["interrupted"]:
        return _interrupted(report, args.runs, out / "runs.csv")
    print(text)
    print(f"{report['workers']} workers, {report['wall_time_s']:.1f} s, "
          f"{report['runs_per_minute']:.1f} runs/min")
    print(f"table: {out / 'runs.csv'}, figure: {out / 'campaign.png'}, "
          f"summary: {out / 'campaign.json'}")
    return 0


@_cluster_kept
def cmd_sweep(args):
    spec, cluster = campaign_of(args, "sweep")
    args.written_to = spec.output_dir
    done = sweep(spec.output_dir, args.parameter, args.values, args.couple, spec, cluster,
                 args.resume)
    rows, report = done.rows, done.report
    out, channel = Path(spec.output_dir), report["channel"]
    if report["interrupted"]:
        return _interrupted(report, len(report["values"]), out / "sweep.csv")
    coupled = ", ".join(f"{t} = {f:g}·{args.parameter.split('.')[1]}"
                        for t, f in report["couple"])
    print(f"{args.parameter} sweep, {spec.mission} mission{', ' + coupled if coupled else ''}:")
    print(f"  {'value':>8s}  {'ultimate ' + channel + ' error [deg]':>28s}  status")
    for value, row, error in zip(report["values"], rows, report["ultimate_error_deg"]):
        print(f"  {value:8g}  {shown(error, '>28.5f')}  {row['status']} {row.get('error', '')}")
    if None in report["ultimate_error_deg"]:
        print(f"  ({STEADY_NOTE}, or of a run that failed)")
    slope = report["slope"]
    print(f"  log-log slope {shown(slope, '.3f')} (Lemma 1 with f ∝ g: -1)"
          + ("" if slope is not None else ": fewer than two values have an ultimate error"))
    print(f"table: {out / 'sweep.csv'}, figure: {out / 'sweep.png'}")
    return 0 if all(r["status"] == "completed" for r in rows) else 1


@_cluster_kept
def cmd_steps(args):
    spec, cluster = campaign_of(args, "steps")
    args.written_to = spec.output_dir
    done = steps(spec.output_dir, args.steps, spec, cluster, args.resolution, args.resume)
    report, out = done.report, Path(spec.output_dir)
    if report["interrupted"]:
        return _interrupted(report, len(report["steps"]), out / "steps.csv")
    print(f"{spec.mission} mission, {'without' if spec.rcita is False else 'with'} RCITA, "
          f"{spec.coupling} coupling:")
    print(f"  {'step [s]':>9s}  {'verdict':9s}  {'travel peak':>11s}  {'travel steady':>13s}"
          f"  {'elevation peak':>14s}")
    missing = False
    for row in done.rows:
        cells = [row[k] for k in ("travel_peak_deg", "travel_steady_max_deg",
                                  "elevation_peak_deg")]
        cells = [c if isinstance(c, float) else None for c in cells]
        missing = missing or None in cells or any(c != c for c in cells)
        print(f"  {row['step_size']:9.4g}  {row['verdict']:9s}  {shown(cells[0], '>11.4g')}  "
              f"{shown(cells[1], '>13.4g')}  {shown(cells[2], '>14.4g')}")
    if missing:
        print(f"  ({STEADY_NOTE}, or of a run that failed)")
    limit = report["largest_stable_step"]
    print(f"  largest ok step: {report['largest_ok_step']}, largest stable step: "
          f"{'none' if limit is None else f'{limit:g} s'} (resolution "
          f"{report['resolution_s']:g} s, {report['bisection_runs']} bisection runs)")
    print(f"table: {out / 'steps.csv'}, figure: {out / 'steps.png'}, "
          f"summary: {out / 'steps.json'}")
    return 0


def add_parsers(sub, add_run_options, add_fmi_version):
    m = sub.add_parser("montecarlo", help="many missions over uncertain helicopters, on Dask")
    m.add_argument("--runs", type=int, default=100, help="number of runs (default: 100)")
    m.add_argument("--spread", type=float, default=0.3,
                   help="relative spread of the plant coefficients (default: 0.3)")
    m.add_argument("--seed", type=int, default=0, help="campaign seed (default: 0)")
    _common(m, add_run_options, add_fmi_version)
    m.set_defaults(run=cmd_montecarlo, mission="square")
    s = sub.add_parser("sweep", help="ultimate error against a compensator gain (Lemma 1)")
    s.add_argument("--parameter", help=", ".join(CHANNELS) + " (needed)")
    s.add_argument("--values", help="comma-separated, e.g. 1,2,5,10,20 (needed)")
    s.add_argument("--couple", action="append", default=[], metavar="NAME=FACTORg",
                   help="set another parameter in proportion, e.g. f=5g; repeatable")
    _common(s, add_run_options, add_fmi_version)
    s.set_defaults(run=cmd_sweep, mission="hover")
    t = sub.add_parser("steps", help="the mission at several communication steps: where the "
                       "loop breaks")
    t.add_argument("--steps", help="step sizes in seconds, e.g. "
                   "0.001,0.005,0.01,0.02,0.05 (needed)")
    t.add_argument("--resolution", type=float, default=0.001,
                   help="bisect the stability limit to this many seconds (default: 0.001)")
    _common(t, add_run_options, add_fmi_version)
    t.set_defaults(run=cmd_steps, mission="square")


def _common(p, add_run_options, add_fmi_version):
    add_run_options(p)
    add_fmi_version(p, "fly in every run")
    p.add_argument("--no-rcita", action="store_true", help="RCITA off in every run")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 or "
                   "tls://host:8786, instead")
    p.add_argument("--tls-ca-file", metavar="PEM", help="with a tls:// --scheduler: the CA "
                   "that signed the cluster's certificates")
    p.add_argument("--tls-cert", metavar="PEM", help="with a tls:// --scheduler: this "
                   "client's certificate")
    p.add_argument("--tls-key", metavar="PEM", help="with a tls:// --scheduler: its key")
    p.add_argument("--native", action="store_true",
                   help="fly the four native C FMUs in every run (about 15x faster)")
    p.add_argument("--clocked", action="store_true",
                   help="with --native --fmi-version 3: the controllers as clocked FMUs "
                   "in every run (their 10 ms clock fixed whatever the step)")
    p.add_argument("--no-reuse", action="store_true",
                   help="load the FMUs again for every run instead of resetting them")
    p.add_argument("--run-timeout", type=float, default=DEFAULT_RUN_TIMEOUT, metavar="S",
                   help="seconds of wall time a run may take; past it the run is a 'timed "
                   f"out' row and its process is replaced (default: {DEFAULT_RUN_TIMEOUT:g})")
    add_report_flag(p)
    p.add_argument("--resume", action="store_true",
                   help="go on with the campaign --out holds (stopped or killed part way): "
                   "fly only its missing runs")
