"""The ``heli-cosim`` command line: build the FMUs, run the paper's missions, compare.

Every error a user can cause (a mission, component, variable or value that does not
exist, a missing or corrupt FMU, a bad step or stop time, an FMU failing part way) ends in
one line naming the culprit and a non-zero exit: 2 for bad input, 1 for a run that failed
part way (its results up to the failure are kept).
"""
import argparse
import json
import math
import os
import sys
from pathlib import Path

from . import build
from .analysis import LOOP_COLUMNS, MISSIONS, format_summary, plot_comparison
from .component import ComponentError
from .master import Master
from .painter import Painter
from .recorders import CsvRecorder, LoopRecorder
from .ssp import Experiment, OpenedSSP, export_ssp
from .system import SystemError_, read_system


DEFAULT_STEP = 0.01


class UsageError(ValueError):
    pass


def _parse_assignment(text, what):
    name, sep, value = text.partition("=")
    component, dot, variable = name.partition(".")
    if not (sep and dot and component and variable) and what == "--set":
        raise UsageError(f"--set '{text}': expected COMPONENT.VARIABLE=VALUE")
    if what == "--replace" and not (sep and name and value):
        raise UsageError(f"--replace '{text}': expected COMPONENT=PATH.fmu")
    return (component, variable, value) if what == "--set" else (name, value)


def _typed(system, component, variable, text):
    """The value of --set converted to the variable's FMI type."""
    md = system.description(component)
    var = next((v for v in md.modelVariables if v.name == variable), None)
    if var is None:
        raise UsageError(f"--set {component}.{variable}: {component} has no variable "
                         f"'{variable}'")
    if var.type == "String":
        return text
    try:
        if var.type == "Boolean":
            if text.lower() not in ("true", "false", "1", "0"):
                raise ValueError
            return text.lower() in ("true", "1")
        if var.type in ("Integer", "Enumeration"):
            return int(text)
        value = float(text)
        if not math.isfinite(value):
            raise ValueError
        return value
    except ValueError:
        raise UsageError(f"--set {component}.{variable}={text}: not a valid "
                         f"{var.type} value") from None


def make_system(mission, rcita=True, sets=(), replaces=()):
    """The paper's loop with our FMUs (built on first use), a mission and overrides."""
    if mission not in MISSIONS:
        raise UsageError(f"unknown mission '{mission}'; known: {', '.join(MISSIONS)}")
    system = read_system(fmus={block: path for block, path in build.ensure_built().items()})
    _replace(system, replaces)
    system.set_parameter("reference", "mission", MISSIONS[mission]["code"])
    system.set_parameter("position_ctrl", "rcita", rcita)
    _set(system, sets)
    return system


def _replace(system, replaces):
    for text in replaces:
        component, path = _parse_assignment(text, "--replace")
        system.replace(component, path)


def _set(system, sets):
    for text in sets:
        component, variable, value = _parse_assignment(text, "--set")
        if component not in system.components:
            raise UsageError(f"--set {component}.{variable}: unknown component '{component}'; "
                             f"the system has {', '.join(system.components)}")
        system.set_parameter(component, variable, _typed(system, component, variable, value))


def _progress_bar(total, label):
    """A progress bar on a terminal (tqdm), nothing otherwise."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm
    bar = tqdm(total=total, desc=label, unit="step", unit_scale=True, leave=False)

    def update(k, n):
        if k % 100 == 0 or k == n:
            bar.update(k - bar.n)
    return update, bar.close


def simulate(system, mission, stop_time, step_size, out_dir, label, record_every=1,
             loop_tolerance=1e-10, loop_iterations=50):
    """Run the system; write results.csv, the figure and summary.json into out_dir. Returns
    the run's result, the figures' decimated series of the loop (LoopRecorder; {} for a
    system without the loop's columns) and the summary. Nothing kept grows with the run's
    length: results.csv is streamed, the summary and the series are bounded."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    master = Master(system, step_size, loop_tolerance, loop_iterations)
    att = system.parameters.get("attitude_ctrl", {})
    loop = LoopRecorder(mission, (att.get("v_min", -16.55), att.get("v_max", 16.55)))
    n = int(round(stop_time / step_size))
    progress, done = _progress_bar(n, label)
    with Painter() as painter:          # its imports go on beside the run
        try:
            result = master.run(stop_time, [CsvRecorder(out_dir / "results.csv"), loop],
                                record_every=record_every, progress=progress)
        finally:
            done()
        report = loop.report()
        data = loop.series.arrays() if report else {}
        report.update(completed=result.completed, error=result.error, steps=result.steps,
                      wall_time_s=master.timing["total"])
        (out_dir / "summary.json").write_text(json.dumps(report, indent=2))
        if data and len(data["time"]) > 1:
            painter.draw(data, out_dir / "responses.png", label)
    return result, data, report


def _cmd_build(args):
    if args.native:
        from .native import build_native_plant
        print(f"plant (native): {build_native_plant(args.out)}")
        return 0
    for block, path in build.build_all(args.out).items():
        print(f"{block}: {path}")
    return 0


def _stop_time(args, experiment=None):
    """Check the mission and the times of a run command; the stop time to use (the
    option, else the archive's DefaultExperiment, else the mission's)."""
    if args.step_size is not None and not args.step_size > 0:
        raise UsageError(f"--step-size must be positive, got {args.step_size:g}")
    if args.stop_time is not None and not args.stop_time > 0:
        raise UsageError(f"--stop-time must be positive, got {args.stop_time:g}")
    if args.mission not in MISSIONS:
        raise UsageError(f"unknown mission '{args.mission}'; known: {', '.join(MISSIONS)}")
    default = experiment.stop_time if experiment and experiment.stop_time else None
    return args.stop_time or default or MISSIONS[args.mission]["stop_time"]


def _step_size(args, experiment=None):
    default = experiment.step_size if experiment and experiment.step_size else None
    return args.step_size or default or DEFAULT_STEP


def run_times(args, experiment=None):
    """The checked (stop time, communication step) of a run command."""
    return _stop_time(args, experiment), _step_size(args, experiment)


def _report_failure(result, folder, label):
    if result.last_time is None:
        print(f"heli-cosim: {label} failed before its first step: {result.error}",
              file=sys.stderr)
    else:
        print(f"heli-cosim: {label} stopped: {result.error}; results up to "
              f"t = {result.last_time:g} s kept in {Path(folder) / 'results.csv'}",
              file=sys.stderr)
    return 1


def _mission_of(system, default):
    """The mission an archive's reference block flies, by its mission code."""
    code = system.parameters.get("reference", {}).get("mission")
    names = [name for name, m in MISSIONS.items() if m["code"] == code]
    return names[0] if names else default


def _cmd_run(args):
    if args.system:
        with OpenedSSP(args.system) as (system, experiment):
            _replace(system, args.replace)
            if args.no_rcita:
                system.set_parameter("position_ctrl", "rcita", False)
            _set(system, args.set)
            args.mission = args.mission or _mission_of(system, "square")
            rcita = system.parameters.get("position_ctrl", {}).get("rcita", True)
            label = f"{Path(args.system).name}, {args.mission} mission"
            return _run(args, system, label, rcita, experiment)
    args.mission = args.mission or "square"
    system = make_system(args.mission, not args.no_rcita, args.set, args.replace)
    return _run(args, system, f"{args.mission} mission", not args.no_rcita)


def _run(args, system, label, rcita, experiment=None):
    stop, step = run_times(args, experiment)
    system.check()
    unconnected = system.unconnected_inputs()
    if unconnected:
        print(f"heli-cosim: warning: {len(unconnected)} input(s) not connected, kept at "
              f"their start or set values: {', '.join(unconnected)}", file=sys.stderr)
    label = f"{label}, {'with' if rcita else 'without'} RCITA"
    result, _, report = simulate(system, args.mission, stop, step, args.out, label,
                                 args.record_every, args.loop_tolerance, args.loop_iterations)
    out = Path(args.out)
    if not result.completed:
        return _report_failure(result, out, "run")
    if "errors_deg" not in report:
        print(f"completed {report['steps']} steps; the system lacks the paper's loop "
              f"columns ({', '.join(LOOP_COLUMNS)}), so no tracking summary or figure")
        print(f"results: {out / 'results.csv'}")
        return 0
    print(format_summary(report))
    print(f"results: {out / 'results.csv'}, figure: {out / 'responses.png'}, "
          f"summary: {out / 'summary.json'}")
    return 0


def _cmd_export_ssp(args):
    args.mission = args.mission or "square"
    stop, step = run_times(args)
    system = make_system(args.mission, not args.no_rcita, args.set, args.replace)
    path = export_ssp(system, args.archive, Experiment(0.0, stop, step))
    print(f"SSP archive: {path} ({args.mission} mission, {stop:g} s at {step:g} s steps, "
          f"{len(system.components)} FMUs)")
    return 0


def _cmd_validate(args):
    from .validate import validate
    if not Path(args.fmu).is_file():
        raise UsageError(f"FMU not found: {args.fmu}")
    report = validate(args.fmu, args.block)
    print(report.text())
    return 1 if report.failures else 0


def _cmd_compare(args):
    args.mission = args.mission or "square"
    stop = _stop_time(args)
    runs, reports = {}, {}
    for label, rcita in (("with RCITA", True), ("without RCITA", False)):
        system = make_system(args.mission, rcita, args.set, args.replace)
        folder = Path(args.out) / ("rcita" if rcita else "no_rcita")
        result, data, report = simulate(system, args.mission, stop, _step_size(args), folder,
                                        f"{args.mission}, {label}")
        if not result.completed:
            return _report_failure(result, folder, f"run '{label}'")
        runs[label], reports[label] = data, report
    plot_comparison(runs, Path(args.out) / "tracking_errors.png")
    table = ["quantity [deg]                  with RCITA   without RCITA"]
    for axis in ("elevation", "travel"):
        for key in ("peak", "steady_max", "steady_rms"):
            a, b = (reports[label]["errors_deg"][axis][key] for label in runs)
            table.append(f"{axis + ' ' + key:30s} {a:10.4f}   {b:10.4f}")
    text = "\n".join(table)
    (Path(args.out) / "comparison.txt").write_text(text + "\n")
    (Path(args.out) / "comparison.json").write_text(json.dumps(reports, indent=2))
    print(text)
    print(f"figure: {Path(args.out) / 'tracking_errors.png'}")
    return 0


def _add_run_options(p, out=True):
    p.add_argument("--mission", help="hover or square (default: square, or the archive's)")
    p.add_argument("--stop-time", type=float, help="seconds (default: hover 50, square 200)")
    p.add_argument("--step-size", type=float,
                   help=f"communication step in seconds (default: {DEFAULT_STEP})")
    p.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                   help="a parameter or start value; repeatable")
    p.add_argument("--replace", action="append", default=[], metavar="COMPONENT=PATH.fmu",
                   help="use another FMI 2.0 co-simulation FMU for a block; repeatable")
    if out:
        p.add_argument("--out", required=True, help="output folder")


def parser():
    p = argparse.ArgumentParser(prog="heli-cosim", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the four FMUs and print their paths")
    b.add_argument("--out", default="build/fmus", help="output folder (default: build/fmus)")
    b.add_argument("--native", action="store_true",
                   help="build the native C plant (fmus/plant/native) instead")
    b.set_defaults(run=_cmd_build)
    r = sub.add_parser("run", help="run a mission through the FMUs")
    _add_run_options(r)
    r.add_argument("--no-rcita", action="store_true", help="switch the travel channel's "
                   "robust compensating input off")
    r.add_argument("--record-every", type=int, default=1, metavar="N",
                   help="record every N-th communication point (default: 1)")
    r.add_argument("--loop-tolerance", type=float, default=1e-10,
                   help="convergence tolerance of algebraic loops (default: 1e-10)")
    r.add_argument("--loop-iterations", type=int, default=50,
                   help="iteration cap of algebraic loops (default: 50)")
    r.add_argument("--system", metavar="FILE.ssp", help="run an SSP 1.0 archive (ours, from "
                   "export-ssp, or any with FMI 2.0 co-simulation FMUs)")
    r.set_defaults(run=_cmd_run)
    e = sub.add_parser("export-ssp", help="write the system as a self-contained SSP archive")
    e.add_argument("archive", metavar="OUT.ssp")
    _add_run_options(e, out=False)
    e.add_argument("--no-rcita", action="store_true", help="switch RCITA off in the archive")
    e.set_defaults(run=_cmd_export_ssp)
    v = sub.add_parser("validate", help="check an FMU against a block's contract and "
                       "behaviour before using it with --replace")
    v.add_argument("fmu", metavar="PATH.fmu")
    v.add_argument("--block", required=True, choices=list(build.BLOCKS),
                   help="the block it is to replace")
    v.set_defaults(run=_cmd_validate)
    from .cli_campaign import add_parsers
    add_parsers(sub, _add_run_options)
    c = sub.add_parser("compare", help="run with and without RCITA; the paper's Fig. 8")
    _add_run_options(c)
    c.set_defaults(run=_cmd_compare)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        return _exit_after_fatal(args.run(args))
    except (UsageError, SystemError_, ComponentError, build.BuildError, ValueError,
            RuntimeError) as error:
        print(f"heli-cosim: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:
        print(f"heli-cosim: error: {error.filename or ''}: {error.strerror or error}",
              file=sys.stderr)
        return 2


def _exit_after_fatal(code):
    """After an FMU's fmi2Fatal the process holds that FMU's state, which FMI 2.0 declares
    corrupt (pythonfmu's binary, for one, has released objects its other instances share):
    the command ends at once with its exit status, without the interpreter's finalisation
    walking over them. Its output is flushed first."""
    from .component import fatal_fmus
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
