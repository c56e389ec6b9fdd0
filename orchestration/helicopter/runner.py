"""One run of a system, the way ``heli-cosim run`` and ``heli_cosim.simulate`` both do it.

The command line and the Python API are two faces of this module: the system is made
(our FMUs and a mission, or an SSP archive) with the same overrides, the times checked the
same way, the same recorders attached, so that a script gets the numbers ``results.csv``
holds and the same one-line errors. Only printing (the CLI) and the result object (the
API) differ.
"""
import contextlib
import json
import os
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from ..blocks import python_fmus as build
from ..building.runnable import prepare
from ..cache import writing
from ..fmi import values
from ..analysis.tracking import MISSIONS
from ..analysis.verdict import lost_warning
from ..errors import UsageError
from ..master.clocking import whole_steps
from ..master.master import Master, checked_coupling
from ..realtime.pacing import Pacer, checked_factor, checked_policy
from ..realtime.isolation import background_process, checked as checked_isolation, checked_spin
from ..output.recorders import CsvRecorder, MemoryRecorder
from .loop_recorder import LoopRecorder
from ..master.selection import Selection
from .structure import read_loop

DEFAULT_STEP = 0.01


def _parse_assignment(text, what):
    name, sep, value = text.partition("=")
    component, dot, variable = name.partition(".")
    if not (sep and dot and component and variable) and what == "--set":
        raise UsageError(f"--set '{text}': expected COMPONENT.VARIABLE=VALUE")
    if what == "--replace" and not (sep and name and value):
        raise UsageError(f"--replace '{text}': expected COMPONENT=PATH.fmu")
    return (component, variable, value) if what == "--set" else (name, value)


def _typed(system, component, variable, text):
    """The value of --set converted to the variable's FMI type (values.from_text: every
    FMI 2.0 and 3.0 type; an array's elements separated by spaces); a Clock's value is
    its interval in seconds (fixed and tunable clocks: system.py)."""
    md = system.description(component)
    var = next((v for v in md.modelVariables if v.name == variable), None)
    if var is None:
        raise UsageError(f"--set {component}.{variable}: {component} has no variable "
                         f"'{variable}'")
    if var.type == "Clock":
        try:
            return float(text)
        except ValueError:
            raise UsageError(f"--set {component}.{variable}={text}: a clock's value is its "
                             "interval, in seconds") from None
    problem = values.unsupported(var)
    if problem:
        raise UsageError(f"--set {component}.{variable}: {problem}")
    try:
        return values.from_text(var, text)
    except ValueError as error:
        why = str(error)
        because = f" ({why})" if why and "invalid literal" not in why and \
            "could not convert" not in why and "non-hexadecimal" not in why else ""
        raise UsageError(f"--set {component}.{variable}={text}: not a valid "
                         f"{var.type} value{because}") from None


def our_fmus(native=False, fmi_version=2, platforms=None, clocked=False):
    """block -> path of our FMUs of that FMI version, built on first use: the Python
    ones, or the native C ones (no Python at run time; with binaries for ``platforms``,
    None: this machine's); ``clocked``: the controllers as clocked FMI 3.0 FMUs (native
    only: pythonfmu3 declares no clocks)."""
    if fmi_version not in build.FMI_VERSIONS:
        raise UsageError(f"--fmi-version {fmi_version}: our blocks are built as FMI "
                         f"{' or '.join(map(str, build.FMI_VERSIONS))}")
    if clocked and (not native or fmi_version != 3):
        raise UsageError("--clocked flies the controllers as clocked FMI 3.0 FMUs, which "
                         "are native only (pythonfmu3 declares no clocks): give --native "
                         "--fmi-version 3")
    if native:
        from ..blocks.native import ensure_native
        fmus = ensure_native(fmi_version=fmi_version, platforms=platforms)
        if clocked:
            fmus.update(ensure_native(fmi_version=fmi_version, platforms=platforms,
                                      clocked=True))
        return fmus
    return build.ensure_built(fmi_version=fmi_version)


def make_system(mission, rcita=True, sets=(), replaces=(), native=False, fmi_version=2,
                platforms=None, clocked=False):
    """The paper's loop with our FMUs (built on first use; ``native``: the C ones, with
    binaries for ``platforms``) of that FMI version, a mission and overrides; a
    replacement FMU may be of either version."""
    if mission not in MISSIONS:
        raise UsageError(f"unknown mission '{mission}'; known: {', '.join(MISSIONS)}")
    system = read_loop(fmus=our_fmus(native, fmi_version, platforms, clocked))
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


def _mission_of(system, default):
    """The mission an archive's reference block flies, by its mission code."""
    code = system.parameters.get("reference", {}).get("mission")
    names = [name for name, m in MISSIONS.items() if m["code"] == code]
    return names[0] if names else default


@contextlib.contextmanager
def opened_system(mission=None, rcita=None, sets=(), replaces=(), archive=None, native=False,
                  fmi_version=2, ssd_name=None, clocked=False):
    """``with opened_system(...) as (system, mission, rcita, label, experiment):`` our loop
    flying ``mission`` (default square), or an SSP archive's system (its FMUs extracted
    for the run, its mission by default); ``rcita`` None keeps the default (on, or the
    archive's). ``sets`` and ``replaces`` are the CLI's texts (COMPONENT.VARIABLE=VALUE,
    COMPONENT=PATH.fmu); ``native`` flies our native C FMUs (not with an archive, which
    brings its own); ``fmi_version``: the standard of our FMUs (not an archive's);
    ``ssd_name``: an archive's SSD other than SystemStructure.ssd."""
    if archive is None and ssd_name is not None:
        raise UsageError(f"--ssd {ssd_name} names an SSD of an archive: give the archive "
                         "with --system")
    if archive is None:
        mission = mission or "square"
        rcita = True if rcita is None else rcita
        label = (f"{mission} mission" + (", native FMUs" if native else "")
                 + ("" if fmi_version == 2 else f", FMI {fmi_version}")
                 + (", clocked controllers" if clocked else ""))
        yield make_system(mission, rcita, sets, replaces, native, fmi_version,
                          clocked=clocked), mission, rcita, label, None
        return
    if clocked:
        raise UsageError("--clocked flies our own controllers; an archive (--system) brings "
                         "its own")
    if native:
        raise UsageError("--native flies our own FMUs; an archive (--system) brings its "
                         "own: export it with export-ssp --native")
    if fmi_version != 2:
        raise UsageError(f"--fmi-version {fmi_version} chooses our own FMUs; an archive "
                         f"(--system) brings its own: export it with export-ssp "
                         f"--fmi-version {fmi_version}")
    from ..ssp.archive import OpenedSSP               # (only an archive's run needs it: SSP, lxml)
    with OpenedSSP(archive, ssd_name) as (system, experiment):
        _replace(system, replaces)
        if rcita is not None:
            system.set_parameter("position_ctrl", "rcita", rcita)
        _set(system, sets)
        mission = mission or _mission_of(system, "square")
        rcita = system.parameters.get("position_ctrl", {}).get("rcita", True)
        yield system, mission, rcita, f"{Path(archive).name}, {mission} mission", experiment


def isolated(system, isolate, call_timeout=None):
    """The system's components to run in a process of their own (--isolate NAME,NAME or
    all), checked; ``call_timeout``: seconds each call there may take (the proxy reads
    HELI_COSIM_CALL_TIMEOUT when an instance is made)."""
    if call_timeout is not None:
        if not call_timeout > 0:
            raise UsageError(f"--call-timeout must be positive, got {call_timeout:g}")
        os.environ["HELI_COSIM_CALL_TIMEOUT"] = repr(float(call_timeout))
    if not isolate:
        return
    names = [n.strip() for n in isolate.split(",")] if isinstance(isolate, str) else list(isolate)
    for name in names:
        if name != "all" and name not in system.components:
            raise UsageError(f"--isolate {name}: unknown component; the system has "
                             f"{', '.join(system.components)} (or all)")
    system.isolated = set(names)


def multirate(system, component_steps, step):
    """Give the system the components' own steps (--step-size NAME=H), checked against
    its components and the base step."""
    for name, H in dict(component_steps or {}).items():
        if name not in system.components:
            raise UsageError(f"--step-size {name}={H:g}: unknown component; the system has "
                             f"{', '.join(system.components)}")
        if whole_steps(H, step) is None:
            raise UsageError(f"--step-size {name}={H:g}: a component's step must be a "
                             f"positive whole multiple of the base step {step:g} s")
        system.step_sizes[name] = H


def chosen_implementations(system, implementations):
    """Give the system the interfaces asked for (--implementation NAME=KIND)."""
    from ..fmi.standards import IMPLEMENTATIONS
    pairs = implementations.items() if isinstance(implementations, dict) else \
        [text.partition("=")[::2] for text in implementations or ()]
    for name, kind in pairs:
        name, kind = name.strip(), kind.strip()
        if name not in system.components:
            raise UsageError(f"--implementation {name}={kind}: unknown component; the "
                             f"system has {', '.join(system.components)}")
        if kind not in IMPLEMENTATIONS:
            raise UsageError(f"--implementation {name}={kind}: the interfaces are "
                             f"{', '.join(IMPLEMENTATIONS)}")
        system.implementations[name] = kind
        system.interface(name)               # (one the FMU lacks: refused naming both)


def solved_together(system, groups, warn=None):
    """Give the system the groups of model-exchange FMUs to solve together (--solve-together
    NAME,NAME, repeatable: texts, or lists of names), beside those its SSD asks for
    (fmi.together); every group checked: known components, each in one group only, none
    isolated, each with a model-exchange interface (refused naming it, bad input).
    ``warn`` is told of an SSD's solver that a run replaces by CVODE."""
    from ..fmi.together import Together
    asked = [Together(tuple(n.strip() for n in g.split(",") if n.strip()) if isinstance(g, str)
                      else tuple(g)) for g in groups or ()]
    seen = {}
    for together in list(system.together) + asked:
        option = f"--solve-together {','.join(together.names)}" \
            if together.asked_by == "--solve-together" else together.asked_by
        if len(together.names) < 2:
            raise UsageError(f"{option}: name two components or more (one alone is "
                             "integrated on its own already)")
        for name in together.names:
            if name not in system.components:
                raise UsageError(f"{option}: {name}: unknown component; the system has "
                                 f"{', '.join(system.components)}")
            if name in seen:
                raise UsageError(f"{option}: {name} is solved together with "
                                 f"{', '.join(seen[name].names)} already "
                                 f"({seen[name].asked_by})")
            seen[name] = together
            if system.is_isolated(name):
                raise UsageError(f"{option}: {name} runs in a process of its own "
                                 "(--isolate); members of a group run in the master's")
            if system.implementation(name) not in ("any", "ModelExchange"):
                raise UsageError(f"{option}: {name} asks for implementation="
                                 f"\"{system.implementation(name)}\"; solved together it "
                                 "runs its model exchange")
    system.together = list(system.together) + asked
    for name in seen:
        system.interface(name)           # (an FMU without model exchange: refused, named)
    for line in system.replaced if warn else ():
        warn(line)


def given_ticks(system, ticks):
    """Give the system the user's ticks of triggered input clocks (--tick)."""
    if isinstance(ticks, dict):
        pairs = [(name, clock, times) for name, clocks in ticks.items()
                 for clock, times in clocks.items()]
    else:
        pairs = []
        for text in ticks or ():
            where, _, times = text.partition("=")
            name, _, clock = where.rpartition(".")
            try:
                values = [float(t) for t in times.split(",") if t.strip()]
            except ValueError:
                raise UsageError(f"--tick {text}: NAME.CLOCK=T[,T...], times in seconds") \
                    from None
            pairs.append((name, clock, values))
    for name, clock, times in pairs:
        if name not in system.components:
            raise UsageError(f"--tick {name}.{clock}: unknown component; the system has "
                             f"{', '.join(system.components)}")
        system.ticks.setdefault(name, {}).setdefault(clock, []).extend(times)


def run_times(mission, stop_time=None, step_size=None, experiment=None):
    """The checked (stop time, communication step) of a run: the options, else the
    archive's DefaultExperiment, else the mission's stop time and DEFAULT_STEP."""
    if step_size is not None and not step_size > 0:
        raise UsageError(f"--step-size must be positive, got {step_size:g}")
    if stop_time is not None and not stop_time > 0:
        raise UsageError(f"--stop-time must be positive, got {stop_time:g}")
    if mission not in MISSIONS:
        raise UsageError(f"unknown mission '{mission}'; known: {', '.join(MISSIONS)}")
    stop_default = experiment.stop_time if experiment and experiment.stop_time else None
    step_default = experiment.step_size if experiment and experiment.step_size else None
    return (stop_time or stop_default or MISSIONS[mission]["stop_time"],
            step_size or step_default or DEFAULT_STEP)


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


def plant_stops(system):
    """The plant's mechanical stops (rad) for the verdict: its set or start values of
    elevation_min/max and pitch_min/max; {} where the plant (a replacement) has none."""
    if "plant" not in system.components:
        return {}
    variables = {v.name: v for v in system.description("plant").modelVariables}
    values = system.parameters.get("plant", {})
    stops = {}
    for axis in ("elevation", "pitch"):
        bounds = []
        for name in (f"{axis}_min", f"{axis}_max"):
            if name in values:
                bounds.append(float(values[name]))
            elif name in variables and variables[name].start is not None:
                bounds.append(float(variables[name].start))
        if len(bounds) == 2:
            stops[axis] = tuple(bounds)
    return stops


def simulate_system(system, mission, stop_time, step_size, out_dir, label, record_every=1,
                    loop_tolerance=1e-10, loop_iterations=50, rows=None, interrupted=None,
                    real_time=None, warn=None, coupling="ordered",
                    allow_ignored_values=False, pacing=None, record=None):
    """Run the system; with an out_dir, write results.csv, the figure and summary.json
    into it; with ``rows`` (a MemoryRecorder), keep every row there too. Returns the run's
    result, the figures' decimated series of the loop (LoopRecorder; {} for a system
    without the loop's columns) and the summary. Without ``rows`` nothing kept grows with
    the run's length: results.csv is streamed, the summary and the series are bounded.
    ``interrupted``: Master.run's stop request (Ctrl-C, interrupt.catching_sigint).
    ``real_time``: a factor (1 = wall clock) paces the run (pacing.py); the summary's
    ``real_time`` has the figures, and ``warn(text)`` is told if it did not keep up.
    ``allow_ignored_values``: a value set that an FMU does not hold after initialisation
    is a warning and in the summary's ``values_set``, not an IgnoredValueError.
    ``pacing``: the real-time mode's options (priority, cpu, deadline_miss, spin: realtime.py,
    pacing.Pacer); a paced run with an out_dir draws pacing.png after its last period.
    ``record``: --record's patterns (selection.py; None: the outputs), checked against
    the system's FMUs before any is loaded; the summary's ``recorded`` has them and the
    columns they gave."""
    selection = Selection(record)
    selection.variables({n: system.description(n).modelVariables for n in system.components})
    pacing = dict(pacing or {})
    pacer = Pacer(real_time, step_size, deadline_miss=pacing.pop("deadline_miss", "warn"),
                  spin=pacing.pop("spin", 0.0) or 0.0,
                  isolation=dict(pacing, warn=warn)) if real_time is not None else None
    master = Master(system, step_size, loop_tolerance, loop_iterations, coupling=coupling,
                    allow_ignored_values=allow_ignored_values, record=selection)
    att = system.parameters.get("attitude_ctrl", {})
    n = int(round(stop_time / step_size))
    expected = n // record_every + 1 + (n % record_every > 0) if record_every >= 1 else None
    loop = LoopRecorder(mission, (att.get("v_min", -16.55), att.get("v_max", 16.55)),
                        stops=plant_stops(system), rows=expected)   # (master.run checks)
    recorders = [loop] + ([rows] if rows is not None else [])
    csv = None
    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        csv = CsvRecorder(out_dir / "results.csv")
        recorders.insert(0, csv)
    reserve = _Reserved(out_dir)             # room for summary.json, should the disk fill
    progress, done = _progress_bar(n, label)
    with contextlib.ExitStack() as stack:
        stack.callback(reserve.release)
        painter = None
        if out_dir is not None:
            from .painter import Painter
            painter = stack.enter_context(Painter())     # its imports go on beside the run
            if pacer is not None:                         # (and below a paced loop)
                background_process(getattr(painter, "_process", None), pacer)
        try:
            result = master.run(stop_time, recorders, record_every=record_every,
                                progress=progress, interrupted=_stop_request(interrupted, csv),
                                pacer=pacer)
        finally:
            done()
        result = _as_written(result, csv, interrupted)
        report = loop.report()
        data = loop.series.arrays() if report else {}
        report.update(completed=result.completed, error=result.error, steps=result.steps,
                      coupling=coupling, wall_time_s=master.timing["total"])
        if not result.completed:               # where it stopped, and why
            report.update(last_row_s=result.last_time,
                          interrupted=getattr(interrupted, "name", None) or True
                          if result.interrupted else False)
        report["interfaces"] = {n: system.interface(n) for n in system.components}
        report["how_run"] = {n: system.route(n)[1] for n in system.components
                                    if system.route(n)[1]}
        report["values_set"] = master.values_set
        report["recorded"] = {"patterns": selection.shown(),
                              "columns": list(getattr(master, "columns", []))}
        if result.ended is not None:           # an FMU ended the run (not a failure)
            report["ended_by_fmu"] = dict(result.ended.as_dict(),
                                          last_point_s=result.last_time)
        if system.step_sizes:                  # multi-rate: each component's own step
            report["component_steps"] = {n: system.step_sizes.get(n, step_size)
                                         for n in system.components}
        if master.clock_ticks:                 # FMI 3.0 clocks: ticks of each clock
            report["clock_ticks"] = master.clock_ticks
        for ignored in master.values_set.get("ignored", []) if warn else ():
            warn(f"{ignored['component']}.{ignored['variable']}: set {ignored['set']!r}, "
                 f"the FMU holds {ignored['read']!r} after initialisation (allowed by "
                 "--allow-ignored-values)")
        if master.integration:                 # model-exchange FMUs: how they were integrated
            report["model_exchange"] = master.integration
        if pacer is not None:
            report["real_time"] = pacer.figures()
            for line in pacer.warnings() if warn and pacer.missed is None else ():
                warn(line)
            if out_dir is not None:
                from ..realtime.pacing_figure import plot_pacing
                _written_or_told(lambda: plot_pacing(pacer, out_dir / "pacing.png", label),
                                 warn)
        if out_dir is not None:
            reserve.release()
            try:
                with writing(out_dir / "summary.json") as path:
                    path.write_text(json.dumps(report, indent=2))
            except OSError as error:         # (a full disk: the command's line says so)
                report["summary_not_written"] = error.strerror or str(error)
            if data and len(data["time"]) > 1 and csv.failure is None and \
                    "summary_not_written" not in report:
                painter.draw(data, out_dir / "responses.png", label,
                             report.get("tracking", {}).get("lost_at_s"))
        lost = lost_warning(report.get("tracking"))
        if lost and warn:
            warn(lost)
    return result, data, report


class _Reserved:
    """Room kept in the output folder for summary.json (a hidden file of RESERVE bytes,
    written before the run, removed just before the summary is): a disk that results.csv
    fills still takes the summary, which says where the run stopped. Nothing is kept
    where there is no room even for that."""
    RESERVE = 256 * 1024            # a summary is 2 to 20 kB

    def __init__(self, folder):
        self.path = None if folder is None else Path(folder) / ".summary.json.reserved"
        if self.path is not None:
            try:
                with open(self.path, "wb") as f:
                    f.write(bytes(self.RESERVE))
            except OSError:
                self.release()

    def release(self):
        if self.path is not None:
            self.path.unlink(missing_ok=True)
            self.path = None


def _stop_request(interrupted, csv):
    """The master's stop request: the caller's (a signal), or results.csv's writing
    failed (a full disk: nothing more can be kept, so the run ends at the next step)."""
    if csv is None:
        return interrupted
    return lambda: csv.failure is not None or bool(interrupted and interrupted())


def _as_written(result, csv, interrupted):
    """The run's result as the files have it: a run whose rows could not all be written
    failed (exit 1), at the last whole row kept, naming the file and the cause; a
    signal other than Ctrl-C named in the interruption's message."""
    if csv is not None and csv.failure is not None:
        cause = csv.failure.strerror or str(csv.failure)
        return replace(result, completed=False, interrupted=False, last_time=csv.last_time,
                       error=f"{csv.path}: writing the rows failed: {cause}")
    name = getattr(interrupted, "name", None)
    if result.interrupted and name not in (None, "SIGINT"):
        return replace(result, error=f"{result.error} by {name}")
    return result


def _written_or_told(write, warn):
    """A figure written, or where it cannot be (a full disk), the user warned."""
    try:
        write()
    except OSError as error:
        if warn is None:
            raise
        warn(f"{error.filename or 'a figure'}: not written: {error.strerror or error}")


@dataclass
class Run:
    """What one run gave: the master's RunResult, the summary (summary.json's dict), the
    figure's series, the rows in memory (a MemoryRecorder, or None) and its description."""
    result: object
    report: dict
    data: dict
    rows: object
    mission: str
    label: str
    out_dir: object


def run(mission=None, rcita=None, sets=(), replaces=(), archive=None, stop_time=None,
        step_size=None, out_dir=None, record_every=1, loop_tolerance=1e-10,
        loop_iterations=50, keep_rows=False, warn=None, interrupted=None, real_time=None,
        native=False, fmi_version=2, coupling="ordered", ssd_name=None,
        allow_ignored_values=False, isolate=None, call_timeout=None, rt_priority=None,
        cpu=None, deadline_miss="warn", spin=None, component_steps=None,
        implementations=(), ticks=(), clocked=False, solve_together=(), record=None):
    """Make the system (``opened_system``), check it and its times, run it; returns a Run.
    Bad input raises a HeliCosimError (a lower layer's ValueError for a bad record_every
    or loop setting); a run that fails part way is a Run whose result is not completed.
    ``warn(text)`` is told of inputs that no connection feeds and of a paced run that did
    not keep up; ``interrupted()`` is asked during the run whether to stop (Ctrl-C);
    ``real_time`` paces the run (a factor > 0, 1 = wall clock; None: as fast as it goes);
    ``native`` flies the native C FMUs; ``fmi_version`` chooses the standard of our
    blocks (2 or 3); ``coupling``: "ordered", "jacobi" or "jacobi-ns" (master.py);
    ``allow_ignored_values``: run on where an FMU does not hold a value set (a warning);
    ``isolate``: components (a list, or "NAME,NAME" or "all") whose FMUs run in a process
    of their own, each call within ``call_timeout`` seconds (isolated); ``rt_priority``,
    ``cpu``, ``deadline_miss`` and ``spin`` (s): the real-time mode's (realtime.py,
    pacing.py); ``component_steps`` ({component: seconds}): multi-rate, each a whole multiple
    of the step (master.py); ``implementations`` ("NAME=KIND" texts or {NAME: KIND}): the
    interface each named component runs (an SSP component's implementation); ``ticks``
    ("NAME.CLOCK=T,T" texts or {NAME: {CLOCK: [T]}}): ticks of triggered input clocks;
    ``clocked``: our controllers as clocked FMI 3.0 FMUs (with native, fmi_version 3);
    ``solve_together`` ("NAME,NAME" texts or lists of names): model-exchange FMUs solved
    as one ODE (fmi.together), beside the groups the SSD asks for; ``record``: what
    results.csv holds, --record's patterns (selection.py; None: the outputs)."""
    checked_coupling(coupling)
    if real_time is not None:
        checked_factor(real_time)            # before any FMU is built or loaded
    checked_isolation(rt_priority, cpu, real_time)
    checked_policy(deadline_miss)
    with opened_system(mission, rcita, sets, replaces, archive, native,
                       fmi_version, ssd_name, clocked) as opened:
        system, mission, rcita, label, experiment = opened
        stop, step = run_times(mission, stop_time, step_size, experiment)
        isolated(system, isolate, call_timeout)
        multirate(system, component_steps, step)
        chosen_implementations(system, implementations)
        solved_together(system, solve_together, warn)
        given_ticks(system, ticks)
        system.check()
        prepare(system)          # each FMU made runnable here, or refused, before the run
        unconnected = system.unconnected_inputs()
        if unconnected and warn:
            warn(f"{len(unconnected)} input(s) not connected, kept at their start or set "
                 f"values: {', '.join(unconnected)}")
        label = f"{label}, {'with' if rcita else 'without'} RCITA"
        rows = MemoryRecorder() if keep_rows else None
        result, data, report = simulate_system(system, mission, stop, step, out_dir, label,
                                               record_every, loop_tolerance,
                                               loop_iterations, rows, interrupted,
                                               real_time, warn, coupling,
                                               allow_ignored_values,
                                               dict(priority=rt_priority, cpu=cpu,
                                                    deadline_miss=deadline_miss,
                                                    spin=checked_spin(spin, real_time)),
                                               record)
    return Run(result, report, data, rows, mission, label, out_dir)
