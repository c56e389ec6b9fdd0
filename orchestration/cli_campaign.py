"""``heli-cosim montecarlo`` and ``heli-cosim sweep``: many runs on Dask (cluster.py)."""
import json
import sys
import time
from pathlib import Path

from .analysis import MISSIONS
from .campaign import (Settings, format_percentiles, make_cases, percentiles, plot_campaign,
                       write_table)
from .errors import UsageError
from .interrupt import catching_sigint
from .runner import make_system, run_times
from .gain_sweep import CHANNELS, fitted_slope, parse_couple, parse_values, plot_sweep, sweep_cases


def _settings(args):
    """The shared part of every run: mission, RCITA, --set, --replace, times, checked
    (the connections too) before a cluster is started."""
    stop, step = run_times(args.mission, args.stop_time, args.step_size)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    system = make_system(args.mission, not args.no_rcita, args.set, args.replace,
                         args.native, args.fmi_version)
    system.check()
    settings = Settings(args.mission, MISSIONS[args.mission]["code"], stop, step,
                        system.parameters, reuse_instances=not args.no_reuse)
    return settings, system.components


def _run(args, cases, settings, fmus):
    """The cases on the cluster. Ctrl-C (from the command line) cancels the runs not yet
    done: the runs done are returned and kept, and the cluster is shut down as always;
    ``interrupted`` in the timing says so."""
    began = time.perf_counter()
    from .cluster import dask_client, run_cases      # (Dask only where it is used)
    with catching_sigint() as interrupted:
        with dask_client(args.workers, args.scheduler) as client:
            workers = len(client.scheduler_info()["workers"])
            results = run_cases(client, cases, fmus, settings, interrupted=interrupted)
        stopped = interrupted()
    wall = time.perf_counter() - began
    return results, {"workers": workers, "wall_time_s": wall,
                     "runs_per_minute": 60 * len(results) / wall if wall else None,
                     "run_cpu_s_mean": _mean([r[2] for r in results]),
                     "interrupted": stopped, "runs_done": len(results)}


def _interrupted(report, total, table):
    """The line of a campaign stopped by Ctrl-C; exit 130 as for an interrupted run."""
    print(f"heli-cosim: campaign interrupted after {report['runs_done']} of {total} runs; "
          f"their rows kept in {table}", file=sys.stderr)
    return 130


def _mean(values):
    values = [v for v in values if v == v]
    return sum(values) / len(values) if values else None


def montecarlo_campaign(args):
    """Run the campaign of ``args`` (the montecarlo command's options) and write runs.csv,
    campaign.png and campaign.json into args.out; returns (rows in run order, the
    percentiles' text, campaign.json's dict). The command and heli_cosim.montecarlo both
    call this, so that they run and report the same."""
    if args.runs < 1:
        raise UsageError(f"--runs must be at least 1, got {args.runs}")
    cases = make_cases(args.runs, args.seed, args.spread)      # a bad spread fails first
    settings, fmus = _settings(args)
    results, timing = _run(args, cases, settings, fmus)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [r[0] for r in results]
    write_table(rows, out / "runs.csv")
    stats = percentiles(rows)
    text = format_percentiles(rows, stats)
    plot_campaign(rows, [r[1] for r in results if r[1] is not None], out / "campaign.png",
                  f"{args.runs} {args.mission} missions, spread ±{args.spread:g}, "
                  f"seed {args.seed}")
    report = {"runs": args.runs, "seed": args.seed, "spread": args.spread,
              "mission": args.mission, "rcita": not args.no_rcita,
              "completed": sum(r["status"] == "completed" for r in rows),
              "within_paper_envelope": sum(bool(r.get("within_paper_envelope")) for r in rows),
              "percentiles": stats, **timing}
    (out / "campaign.json").write_text(json.dumps(report, indent=2))
    return rows, text, report


def cmd_montecarlo(args):
    _, text, report = montecarlo_campaign(args)
    out = Path(args.out)
    if report["interrupted"]:
        return _interrupted(report, args.runs, out / "runs.csv")
    print(text)
    print(f"{report['workers']} workers, {report['wall_time_s']:.1f} s, "
          f"{report['runs_per_minute']:.1f} runs/min")
    print(f"table: {out / 'runs.csv'}, figure: {out / 'campaign.png'}, "
          f"summary: {out / 'campaign.json'}")
    return 0


def sweep_campaign(args):
    """Run the sweep of ``args`` (the sweep command's options) and write sweep.csv,
    sweep.png and sweep.json into args.out; returns (rows in value order, sweep.json's
    dict). The command and heli_cosim.sweep both call this."""
    if args.parameter not in CHANNELS:
        raise UsageError(f"--parameter {args.parameter}: the sweep knows "
                         f"{', '.join(CHANNELS)}")
    values = parse_values(args.values)
    couples = [parse_couple(text, args.parameter) for text in args.couple]
    settings, fmus = _settings(args)
    channel = CHANNELS[args.parameter]
    cases = sweep_cases(args.parameter, values, couples)
    results, timing = _run(args, cases, settings, fmus)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [r[0] for r in results]
    write_table(rows, out / "sweep.csv")
    done = {r["run"]: r for r in rows}             # (all of them unless interrupted)
    errors = [done[i].get(f"{channel}_steady_max_deg") if i in done else None
              for i in range(len(values))]
    slope = fitted_slope(values, errors)
    plot_sweep(values, errors, args.parameter, channel, slope, out / "sweep.png")
    report = {"parameter": args.parameter, "values": values, "couple": couples,
              "channel": channel, "ultimate_error_deg": errors, "slope": slope, **timing}
    (out / "sweep.json").write_text(json.dumps(report, indent=2))
    return rows, report


def cmd_sweep(args):
    rows, report = sweep_campaign(args)
    out, channel = Path(args.out), report["channel"]
    if report["interrupted"]:
        return _interrupted(report, len(report["values"]), out / "sweep.csv")
    coupled = ", ".join(f"{t} = {f:g}·{args.parameter.split('.')[1]}"
                        for t, f in report["couple"])
    print(f"{args.parameter} sweep, {args.mission} mission{', ' + coupled if coupled else ''}:")
    print(f"  {'value':>8s}  {'ultimate ' + channel + ' error [deg]':>28s}  status")
    for value, row, error in zip(report["values"], rows, report["ultimate_error_deg"]):
        shown = f"{error:.5f}" if error is not None else "-"
        print(f"  {value:8g}  {shown:>28s}  {row['status']} {row.get('error', '')}")
    print(f"  log-log slope {report['slope']:.3f} (Lemma 1 with f ∝ g: -1)")
    print(f"table: {out / 'sweep.csv'}, figure: {out / 'sweep.png'}")
    return 0 if all(r["status"] == "completed" for r in rows) else 1


def add_parsers(sub, add_run_options, add_fmi_version):
    m = sub.add_parser("montecarlo", help="many missions over uncertain helicopters, on Dask")
    m.add_argument("--runs", type=int, default=100, help="number of runs (default: 100)")
    m.add_argument("--spread", type=float, default=0.3,
                   help="relative spread of the plant coefficients (default: 0.3)")
    m.add_argument("--seed", type=int, default=0, help="campaign seed (default: 0)")
    _common(m, add_run_options, add_fmi_version)
    m.set_defaults(run=cmd_montecarlo, mission="square")
    s = sub.add_parser("sweep", help="ultimate error against a compensator gain (Lemma 1)")
    s.add_argument("--parameter", required=True, help=", ".join(CHANNELS))
    s.add_argument("--values", required=True, help="comma-separated, e.g. 1,2,5,10,20")
    s.add_argument("--couple", action="append", default=[], metavar="NAME=FACTORg",
                   help="set another parameter in proportion, e.g. f=5g; repeatable")
    _common(s, add_run_options, add_fmi_version)
    s.set_defaults(run=cmd_sweep, mission="hover")


def _common(p, add_run_options, add_fmi_version):
    add_run_options(p)
    add_fmi_version(p, "fly in every run")
    p.add_argument("--no-rcita", action="store_true", help="RCITA off in every run")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786, instead")
    p.add_argument("--native", action="store_true",
                   help="fly the four native C FMUs in every run (about 15x faster)")
    p.add_argument("--no-reuse", action="store_true",
                   help="load the FMUs again for every run instead of resetting them")
