"""The ``heli-cosim`` command line: build the FMUs, run the paper's missions, compare.

Every error a user can cause (a mission, component, variable or value that does not
exist, a missing or corrupt FMU, a bad step or stop time, an FMU failing part way) ends in
one line naming the culprit and a non-zero exit: 2 for bad input (a HeliCosimError, or an
argparse error: parsing.py), 1 for a run that failed part way (its results up to the
failure are kept) or a full disk, 130 for a run stopped by Ctrl-C (interrupt.py). Any
other exception is a bug of ours: exit 70, "internal error", its traceback in a file
(internal.py). The exit statuses of each command are listed in docs/usage.md (usage.py).
The runs themselves are runner.py's, shared with the Python API (api.py).
"""
import os
import sys
from pathlib import Path

from ..blocks import python_fmus as build
from ..building.platforms import DEFAULT_PLATFORMS, PLATFORMS
from ..analysis.tracking import LOOP_COLUMNS, format_summary
from ..errors import HeliCosimError, UsageError, error_line, is_machine_fault
from ..master.interrupt import catching_sigint
from ..helicopter.spec import FlightSpec
from ..helicopter.runner import make_system, run, run_times as _run_times
from ..running.setup import archived, values_given
from . import options
from .specs import spec_of
from ..version import __version__
from .internal import EXIT_INTERNAL, internal_error_line
from .parsing import Parser
from .report import add_report_flag, after_run, live_served


def _cmd_build(args):
    if args.platforms != DEFAULT_PLATFORMS_TEXT and not args.native:
        raise UsageError("--platforms chooses the binaries of the native FMUs: give --native "
                         "(the Python FMUs run on x86_64 Linux only)")
    if args.clocked and not args.native:
        raise UsageError("--clocked: pythonfmu3 cannot declare a Clock variable, clocked "
                         "variables, event mode or scheduled execution, so the Python FMUs "
                         "have no clocked build: give --native")
    if args.clocked and args.fmi_version != 3:
        raise UsageError("--clocked: clocks are FMI 3.0: give --fmi-version 3")
    if args.native:
        from ..blocks.native import build_all_native
        built = build_all_native(args.out, fmi_version=args.fmi_version,
                                 platforms=args.platforms, clocked=args.clocked)
    else:
        built = build.build_all(args.out, fmi_version=args.fmi_version)
    for block, path in built.items():
        print(f"{block}: {path}")
    return 0


def run_times(args, experiment=None):
    """The checked (stop time, communication step) of a run command."""
    return _run_times(args.mission, args.stop_time, args.step_size, experiment)


def _report_failure(result, folder, label, stop=None, report=None):
    """The one line of a run that did not complete; exit 1, or 128 + the signal (130 for
    the user's Ctrl-C, 143 for a scheduler's SIGTERM: interrupt.py)."""
    unwritten = (report or {}).get("summary_not_written")
    summary = (f"; summary.json not written: {unwritten}" if unwritten else
               f"; summary: {Path(folder) / 'summary.json'}" if report else "")
    if result.interrupted:
        kept = ("no results kept" if result.last_time is None else
                f"results up to t = {result.last_time:g} s kept in "
                f"{Path(folder) / 'results.csv'}")
        print(f"heli-cosim: {label} {result.error}; {kept}{summary}", file=sys.stderr)
        return stop.exit_code() if stop is not None else 130
    if result.last_time is None:
        print(f"heli-cosim: {label} failed before its first step: {result.error}{summary}",
              file=sys.stderr)
    else:
        print(f"heli-cosim: {label} stopped: {result.error}; results up to "
              f"t = {result.last_time:g} s kept in {Path(folder) / 'results.csv'}{summary}",
              file=sys.stderr)
    return 1


def ended_line(result):
    """What the terminal says of a run that an FMU ended (completed, exit 0)."""
    end = result.ended
    return (f"{end.component} ended the simulation in its {end.call} at t = {end.at:g} s "
            f"({end.how}), before the stop time {result.stop_time:g} s: the run ends there, "
            f"its last point t = {result.last_time:g} s")


def _warn(text):
    print(f"heli-cosim: warning: {text}", file=sys.stderr)


def _cmd_run(args):
    spec = spec_of(args)
    args.written_to = spec.output_dir                  # (--report: report.py)
    with catching_sigint(then_ignore=_running_as_command[0]) as interrupted:
        return _run_and_report(spec, interrupted, args)


def _run_and_report(spec, interrupted, args):
    """Run (runner.run) a spec (of the options and --spec's file, or a run's own) and
    print the outcome, its live view served meanwhile (--live: report.py); the exit
    status."""
    with live_served(spec, args) as live:
        return _flown_and_told(spec, interrupted, live)


def _flown_and_told(spec, interrupted, live):
    done = run(spec, warn=_warn, interrupted=interrupted, live=live)
    result, report, out = done.result, done.report, Path(done.spec.output_dir)
    for name, how in report.get("how_run", {}).items():
        print(f"{name}: {how}")
    if not result.completed:
        return _report_failure(result, out, "run", interrupted, report)
    if result.ended is not None:
        print(ended_line(result))
    for name, how in report.get("model_exchange", {}).items():
        events = ", ".join(f"{n} {what}" for what, n in how["events"].items() if n)
        together = how.get("solved_together")
        if together and name != together[0]:
            continue                          # (a group: said once)
        print(f"{', '.join(together) + ': solved together' if together else name + ': model exchange'}"
              f", integrated by {how['integrator']}, relative "
              f"tolerance {how['relative_tolerance']:g}; events: {events or 'none'}")
    if "errors_deg" not in report:
        lacking = "the recorded columns lack" if done.spec.record else "the system lacks"
        print(f"completed {report['steps']} steps; {lacking} the paper's loop "
              f"columns ({', '.join(LOOP_COLUMNS)}), so no tracking summary or figure")
        print(f"results: {out / 'results.csv'}")
        return 0
    print(format_summary(report))
    print(f"results: {out / 'results.csv'}, figure: {out / 'responses.png'}, "
          f"summary: {out / 'summary.json'}")
    return 0


def _cmd_rerun(args):
    """Fly a finished run again from its folder: the spec its summary.json recorded, its
    output folder the one given (--out), else its own."""
    from ..running.spec import read_spec_file
    where, keys = read_spec_file(Path(args.folder) / "summary.json")
    keys["output_dir"] = args.out or args.folder
    spec = FlightSpec.of(keys, where=where)
    args.written_to = spec.output_dir
    with catching_sigint(then_ignore=_running_as_command[0]) as interrupted:
        return _run_and_report(spec, interrupted, args)


def _cmd_export_ssp(args):
    from ..ssp.archive import Experiment, export_ssp
    args.mission = args.mission or "square"
    stop, step = run_times(args)
    if args.platforms != DEFAULT_PLATFORMS_TEXT and not args.native:
        raise UsageError("--platforms chooses the binaries of the native FMUs: give --native")
    spec = spec_of(args)
    system = make_system(args.mission, not args.no_rcita, values_given(spec), spec.replace,
                         args.native, args.fmi_version, args.platforms if args.native else None,
                         clocked=args.clocked)
    if args.tick:
        raise UsageError(f"--tick {args.tick[0]}: an SSP archive has no place for the "
                         "ticks of a clock; give them to the run of the archive")
    archived(system, spec, step)
    path = export_ssp(system, args.archive, Experiment(0.0, stop, step))
    kind = "native " if args.native else ""
    print(f"SSP archive: {path} ({args.mission} mission, {stop:g} s at {step:g} s steps, "
          f"{len(system.components)} {kind}FMUs)")
    return 0


def _cmd_add_platforms(args):
    from ..building.sources import add_platforms
    fmu = Path(args.fmu)
    if not fmu.is_file():
        raise UsageError(f"FMU file not found: {fmu}")
    from ..building.platforms import checked_platforms
    platforms = checked_platforms(args.platforms)
    out = add_platforms(fmu, platforms, args.out)
    print(f"{out}: binaries for {', '.join(platforms)}, compiled from the sources of "
          f"{fmu.name}")
    return 0


def _cmd_validate(args):
    if (args.fmu is None) == (args.system is None):
        raise UsageError("validate takes an FMU (PATH.fmu --block B) or an archive "
                         "(--system FILE.ssp), one of them")
    if args.system is not None:
        if args.block:
            raise UsageError("--block is for an FMU; an archive's components are its own")
        from ..validation.system_check import validate_system
        report = validate_system(args.system, args.ssd)
    else:
        if not args.block:
            raise UsageError("validate PATH.fmu needs --block, the block it is to replace")
        if args.ssd:
            raise UsageError("--ssd names an SSD of an archive given with --system")
        from ..validation.validate import validate
        report = validate(args.fmu, args.block)
    print(report.text())
    return 0 if report.passed else 1


def _cmd_compare(args):
    from ..campaigns.compare import compare
    spec = spec_of(args)
    args.written_to = spec.output_dir
    with catching_sigint() as interrupted:
        done = compare(spec, interrupted=interrupted, warn=_warn)
    if done.failed:
        result, folder, label = done.failed
        return _report_failure(result, folder, f"run '{label}'", interrupted,
                               done.reports.get(label))
    print(done.text)
    print(f"figure: {Path(args.out) / 'tracking_errors.png'}")
    return 0


def _cmd_latency(args):
    from ..realtime import isolation as realtime
    if not args.seconds > 0:
        raise UsageError(f"--seconds must be positive, got {args.seconds:g}")
    realtime.checked(args.priority, args.cpu, 1.0)
    found = realtime.probe(args.seconds, args.priority, args.cpu,
                           warn=lambda line: print(f"heli-cosim: warning: {line}",
                                                   file=sys.stderr))
    if found is None:
        raise UsageError("latency needs the compiled stepper: no C compiler (set CC, or "
                         "install gcc)")
    print(realtime.probe_text(found))
    if args.json:
        import json
        Path(args.json).write_text(json.dumps(found, indent=2))
    return 0


def _add_run_options(p, out=True):
    """The options of the run commands: the mission, then the spec's own (options.py:
    the system's set-up, and with ``out`` every run's: an SSP archive has no place for
    the master's options, so export-ssp has none), then --spec."""
    p.add_argument("--mission", help="hover or square (default: square, or the archive's)")
    options.add(p, FlightSpec, ("setup", "run") if out else ("setup",))
    if out:
        p.add_argument("--spec", metavar="FILE", help="the run's spec file (TOML or JSON, "
                       "docs/usage.md's keys) or a run's summary.json (or its folder): its "
                       "keys, the options given beside it overriding them")


DEFAULT_PLATFORMS_TEXT = ",".join(DEFAULT_PLATFORMS)


def _add_platforms(p):
    p.add_argument("--platforms", default=DEFAULT_PLATFORMS_TEXT, metavar="LIST",
                   help=f"with --native: the platforms whose binaries the FMUs carry, of "
                   f"{', '.join(pl.name for pl in PLATFORMS)} or all "
                   f"(default: {DEFAULT_PLATFORMS_TEXT})")


def _add_fmi_version(p, verb):
    p.add_argument("--fmi-version", type=int, choices=build.FMI_VERSIONS, default=2,
                   help=f"the FMI version of our blocks to {verb} (default: 2)")


def parser():
    p = Parser(prog="heli-cosim", description=__doc__.split("\n")[0])
    p.add_argument("--version", action="version", version=f"heli-cosim {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    b = sub.add_parser("build", help="build the four FMUs and print their paths")
    b.add_argument("--out", default="build/fmus", help="output folder (default: build/fmus)")
    b.add_argument("--native", action="store_true",
                   help="build the four native C FMUs (fmus/*/native) instead")
    b.add_argument("--clocked", action="store_true",
                   help="with --native --fmi-version 3: the two controllers as clocked FMUs "
                   "(one input clock 'sample', 10 ms; co-simulation with event mode, model "
                   "exchange, scheduled execution)")
    _add_platforms(b)
    _add_fmi_version(b, "build")
    b.set_defaults(run=_cmd_build)
    r = sub.add_parser("run", help="run a mission through the FMUs")
    _add_run_options(r)
    options.add(r, FlightSpec, ("one", "rows"))
    r.add_argument("--no-rcita", action="store_true", help="switch the travel channel's "
                   "robust compensating input off")
    r.add_argument("--native", action="store_true", help="fly the four native C FMUs "
                   "(no Python at run time) instead of the Python ones")
    r.add_argument("--clocked", action="store_true", help="with --native --fmi-version 3: "
                   "the controllers as clocked FMUs (a 10 ms periodic input clock; "
                   "docs/clocks.md)")
    _add_fmi_version(r, "use")
    _add_unpacked_size(r)
    add_report_flag(r)
    r.set_defaults(run=_cmd_run)
    rr = sub.add_parser("rerun", help="fly a finished run again from its folder (the spec "
                        "its summary.json recorded): the same results.csv")
    rr.add_argument("folder", metavar="OUT", help="the run's output folder")
    rr.add_argument("--out", help="write the new run here (default: OUT itself)")
    add_report_flag(rr)
    rr.set_defaults(run=_cmd_rerun)
    e = sub.add_parser("export-ssp", help="write the system as a self-contained SSP archive")
    e.add_argument("archive", metavar="OUT.ssp")
    _add_run_options(e, out=False)
    e.add_argument("--no-rcita", action="store_true", help="switch RCITA off in the archive")
    e.add_argument("--native", action="store_true", help="put the four native C FMUs in the "
                   "archive instead of the Python ones")
    e.add_argument("--clocked", action="store_true", help="with --native --fmi-version 3: "
                   "the controllers as clocked FMUs")
    _add_fmi_version(e, "put in the archive")
    _add_platforms(e)
    e.set_defaults(run=_cmd_export_ssp)
    a = sub.add_parser("add-platforms", help="write a copy of an FMU that carries its C "
                       "sources with binaries compiled for the platforms named")
    a.add_argument("fmu", metavar="FMU")
    a.add_argument("--platforms", default=DEFAULT_PLATFORMS_TEXT, metavar="LIST",
                   help=f"of {', '.join(pl.name for pl in PLATFORMS)} or all "
                   f"(default: {DEFAULT_PLATFORMS_TEXT})")
    a.add_argument("--out", required=True, metavar="OUT.fmu", help="the FMU to write")
    a.set_defaults(run=_cmd_add_platforms)
    v = sub.add_parser("validate", help="check an FMU against a block's contract and "
                       "behaviour before using it with --replace, or list what we do with "
                       "every element of an SSP archive (--system)")
    v.add_argument("fmu", metavar="PATH.fmu", nargs="?")
    v.add_argument("--block", choices=list(build.BLOCKS),
                   help="the block the FMU is to replace")
    v.add_argument("--system", metavar="FILE.ssp", help="an SSP archive (or its unpacked "
                   "folder) to check instead")
    v.add_argument("--ssd", metavar="NAME", help="with --system: the SSD to check, "
                   "NAME.ssd or NAME, if not SystemStructure.ssd")
    _add_unpacked_size(v)
    v.set_defaults(run=_cmd_validate)
    from .campaigns import add_parsers
    add_parsers(sub, _add_run_options, _add_fmi_version)
    from .tune import add_parser as add_tune_parser
    add_tune_parser(sub, _add_run_options, _add_fmi_version)
    from .cache import add_parser as add_cache_parser
    add_cache_parser(sub)
    from .report import add_parser as add_report_parser
    add_report_parser(sub)
    q = sub.add_parser("latency", help="what this machine gives a real-time loop: wake-up "
                       "lateness and the CPU taken away (as cyclictest would tell)")
    q.add_argument("--seconds", type=float, default=60.0, help="how long to measure "
                   "(default: 60)")
    q.add_argument("--rt-priority", type=int, metavar="N", dest="priority", help="at SCHED_FIFO priority N, "
                   "as run --real-time --rt-priority N would")
    q.add_argument("--cpu", type=int, metavar="N", help="pinned to CPU N, as run --cpu N")
    q.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    q.set_defaults(run=_cmd_latency)
    c = sub.add_parser("compare", help="run with and without RCITA; the paper's Fig. 8")
    _add_run_options(c)
    c.add_argument("--native", action="store_true", help="fly the four native C FMUs")
    c.add_argument("--clocked", action="store_true", help="with --native --fmi-version 3: "
                   "the controllers as clocked FMUs")
    _add_fmi_version(c, "fly")
    options.add(c, FlightSpec, ("rows",))
    add_report_flag(c)
    c.set_defaults(run=_cmd_compare)
    return p


def _add_unpacked_size(p):
    p.add_argument("--max-unpacked-size", metavar="SIZE", help="the most an archive's "
                   "member, or all it unpacks, may inflate to (default 2G; K, M, G, T): "
                   "a larger one is refused as a likely zip bomb")


def _apply_unpacked_size(args):
    """--max-unpacked-size, checked, as the environment variable that every process of
    the run (a worker, an isolated FMU) reads."""
    size = getattr(args, "max_unpacked_size", None)
    if size is not None:
        from ..fmi import bounded
        os.environ[bounded.ENVIRONMENT] = str(bounded.parse_size(size))


def main(argv=None):
    args = parser().parse_args(argv)
    args.given_by = (parser, sys.argv[1:] if argv is None else list(argv))   # (specs.py)
    if args.run in (_cmd_run, _cmd_rerun):
        # the figure's process first, so that its imports go on beside ours and the run;
        # as the command, the answer does not wait for the figure (painter.py)
        from ..helicopter import painter
        painter.prestart(background=_running_as_command[0])
    try:
        _apply_unpacked_size(args)
        return _exit_after_fatal(after_run(args, args.run(args)))
    except (HeliCosimError, OSError) as error:     # bad input, or the machine's fault
        print(f"heli-cosim: error: {error_line(error)}", file=sys.stderr)
        return 1 if is_machine_fault(error) else 2
    except KeyboardInterrupt:           # Ctrl-C outside a run's own handling
        print("heli-cosim: interrupted", file=sys.stderr)
        return 130
    except Exception as error:          # no check of ours raised it: a bug of ours
        print(f"heli-cosim: {internal_error_line(error, getattr(args, 'out', None), argv)}",
              file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        if args.run in (_cmd_run, _cmd_rerun):
            from ..helicopter import painter
            painter.discard()           # (one that no run took: the run failed early)


def _exit_after_fatal(code):
    """After an FMU's fmi2Fatal the process holds that FMU's state, which FMI 2.0 declares
    corrupt (pythonfmu's binary, for one, has released objects its other instances share):
    the command ends at once with its exit status, without the interpreter's finalisation
    walking over them. Its output is flushed first."""
    from ..fmi.component import fatal_fmus
    if fatal_fmus() and _running_as_command[0]:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


_running_as_command = [False]


def command():
    """The ``heli-cosim`` entry point."""
    _running_as_command[0] = True
    sys.exit(main())


if __name__ == "__main__":
    command()
