"""One flight of the paper's loop (our FMUs and a mission, or an SSP archive of it), the
way ``heli-cosim run``, ``heli_cosim.simulate``, ``compare`` and the campaigns all make it:
from a FlightSpec, the system opened, set up once (running.setup.prepared), its times
checked, and flown by the engine's one run (running.run) with the loop's observer, which
adds the paper's tracking summary and figure. Only printing (the CLI) and the result
object (the API) differ.
"""
import contextlib
from dataclasses import dataclass
from pathlib import Path

from ..blocks import python_fmus as build
from ..analysis.tracking import MISSIONS
from ..analysis.verdict import lost_warning
from ..errors import UsageError, did_you_mean
from ..output.recorders import MemoryRecorder
from ..running import setup, texts
from ..running.run import Observer, Times, checked, fly
from .loop_recorder import LoopRecorder
from .spec import DEFAULT_STEP, FlightSpec
from .structure import read_loop

V_LIMITS = (-16.55, 16.55)        # the motors' voltage limits (V) where none is set


def voltage_limits(parameters):
    """The attitude controller's voltage limits (v_min, v_max) of a system's values set."""
    att = parameters.get("attitude_ctrl", {})
    return att.get("v_min", V_LIMITS[0]), att.get("v_max", V_LIMITS[1])


def make_system(mission, rcita=True, sets=(), replaces=(), native=False, fmi_version=2,
                platforms=None, clocked=False):
    """The paper's loop with our FMUs (built on first use; ``native``: the C ones, with
    binaries for ``platforms``) of that FMI version, a mission and overrides (``sets``:
    {"C.V": value} or --set texts; ``replaces``: {C: path} or --replace texts); a
    replacement FMU may be of either version."""
    if mission not in MISSIONS:
        raise UsageError(f"unknown mission '{mission}'; known: {', '.join(MISSIONS)}"
                         f"{did_you_mean(mission, MISSIONS)}")
    system = read_loop(fmus=our_fmus(native, fmi_version, platforms, clocked))
    setup.replaced(system, _held(replaces, texts.replacements))
    system.set_parameter("reference", "mission", MISSIONS[mission]["code"])
    system.set_parameter("position_ctrl", "rcita", rcita)
    setup.values_set(system, _held(sets, texts.parameters))
    return system


def _held(given, read):
    return given if isinstance(given, dict) else read(given)


@contextlib.contextmanager
def opened_system(spec):
    """``with opened_system(spec) as (system, mission, rcita, label, experiment):`` our loop
    flying the spec's mission (default square), or an SSP archive's system (its FMUs
    extracted for the run, its mission by default); rcita None keeps the default (on, or
    the archive's); native, fmi_version and clocked choose our FMUs (not an archive's,
    which brings its own); ssd: an archive's SSD other than SystemStructure.ssd."""
    if spec.system is None and spec.ssd is not None:
        raise UsageError(f"--ssd {spec.ssd} names an SSD of an archive: give the archive "
                         "with --system")
    if spec.system is None:
        mission = spec.mission or "square"
        rcita = True if spec.rcita is None else spec.rcita
        label = (f"{mission} mission" + (", native FMUs" if spec.native else "")
                 + ("" if spec.fmi_version == 2 else f", FMI {spec.fmi_version}")
                 + (", clocked controllers" if spec.clocked else ""))
        system = make_system(mission, rcita, setup.values_given(spec), spec.replace,
                             spec.native, spec.fmi_version, clocked=spec.clocked)
        yield system, mission, rcita, label, None
        return
    if spec.clocked:
        raise UsageError("--clocked flies our own controllers; an archive (--system) brings "
                         "its own")
    if spec.native:
        raise UsageError("--native flies our own FMUs; an archive (--system) brings its "
                         "own: export it with export-ssp --native")
    if spec.fmi_version != 2:
        raise UsageError(f"--fmi-version {spec.fmi_version} chooses our own FMUs; an archive "
                         f"(--system) brings its own: export it with export-ssp "
                         f"--fmi-version {spec.fmi_version}")
    from ..ssp.archive import OpenedSSP               # (only an archive's run needs it: SSP, lxml)
    with OpenedSSP(spec.system, spec.ssd) as (system, experiment):
        setup.replaced(system, spec.replace)
        if spec.rcita is not None:
            system.set_parameter("position_ctrl", "rcita", spec.rcita)
        setup.values_set(system, setup.values_given(spec))
        mission = spec.mission or _mission_of(system, "square")
        rcita = system.parameters.get("position_ctrl", {}).get("rcita", True)
        yield (system, mission, rcita, f"{Path(spec.system).name}, {mission} mission",
               experiment)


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


def _mission_of(system, default):
    """The mission an archive's reference block flies, by its mission code."""
    code = system.parameters.get("reference", {}).get("mission")
    names = [name for name, m in MISSIONS.items() if m["code"] == code]
    return names[0] if names else default


def run_times(mission, stop_time=None, step_size=None, experiment=None):
    """The checked (stop time, communication step) of a run: the options, else the
    archive's DefaultExperiment, else the mission's stop time and DEFAULT_STEP."""
    if step_size is not None and not step_size > 0:
        raise UsageError(f"--step-size must be positive, got {step_size:g}")
    if stop_time is not None and not stop_time > 0:
        raise UsageError(f"--stop-time must be positive, got {stop_time:g}")
    if mission not in MISSIONS:
        raise UsageError(f"unknown mission '{mission}'; known: {', '.join(MISSIONS)}"
                         f"{did_you_mean(mission, MISSIONS)}")
    stop_default = experiment.stop_time if experiment and experiment.stop_time else None
    step_default = experiment.step_size if experiment and experiment.step_size else None
    return (stop_time or stop_default or MISSIONS[mission]["stop_time"],
            step_size or step_default or DEFAULT_STEP)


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


class LoopObserver(Observer):
    """The paper's loop observed in a run (running.run's Observer): the LoopRecorder's
    tracking summary first in summary.json, its series drawn as responses.png by the
    painter (started before the run, beside it), and the warning of a lost loop; ``live``:
    a live view's feed (report.live) as one more recorder, told of the pacer and times."""

    def __init__(self, system, mission, times, every, live=None):
        n = int(round(times.stop / times.step))      # (every: a row every N-th point)
        expected = n // every + 1 + (n % every > 0) if every >= 1 \
            else None                                         # (master.run checks)
        self.loop = LoopRecorder(mission, voltage_limits(system.parameters),
                                 stops=plant_stops(system), rows=expected)
        self.recorders, self.label, self.painter, self.data = [self.loop], times.label, None, {}
        self.live, self.times = live, times
        if live is not None:
            self.recorders.append(live)

    def begin(self, stack, out_dir, pacer):
        if self.live is not None:
            self.live.watching(pacer, self.times)
        if out_dir is not None:
            from ..realtime.isolation import background_process
            from .painter import Painter
            self.painter = stack.enter_context(Painter())     # its imports go on beside the run
            if pacer is not None:                              # (and below a paced loop)
                background_process(getattr(self.painter, "_process", None), pacer)

    def summary(self):
        report = self.loop.report()
        self.data = self.loop.series.arrays() if report else {}
        return report

    def finish(self, report, out_dir, warn):
        if out_dir is not None and self.data and len(self.data["time"]) > 1:
            self.painter.draw(self.data, out_dir / "responses.png", self.label,
                              report.get("tracking", {}).get("lost_at_s"))
        lost = lost_warning(report.get("tracking"))
        if lost and warn:
            warn(lost)


def flown(system, spec, mission, times, rows=None, interrupted=None, warn=None, live=None):
    """Fly a prepared system of the loop (running.run.fly with the LoopObserver; ``live``:
    a live view's feed): (the master's RunResult, the figures' series, the summary)."""
    observer = LoopObserver(system, mission, times, spec.record_every, live)
    result, report = fly(system, spec, times, observer, rows, interrupted, warn)
    return result, observer.data, report


@dataclass
class Run:
    """What one run gave: the master's RunResult, the summary (summary.json's dict), the
    figure's series, the rows in memory (a MemoryRecorder, or None), its description and
    the spec flown."""
    result: object
    report: dict
    data: dict
    rows: object
    mission: str
    label: str
    out_dir: object
    spec: object = None


def run(spec=None, warn=None, interrupted=None, keep_rows=False, label=None, live=None):
    """Fly ``spec`` (a FlightSpec; None: the square mission, nothing written): the system
    opened, set up and checked, its times checked, then run; returns a Run. Bad input
    raises a HeliCosimError (a lower layer's ValueError for a bad recording or loop
    setting); a run that fails part way is a Run whose result is not completed.
    ``warn(text)`` is told of inputs that no connection feeds and of a paced run that did
    not keep up; ``interrupted()`` is asked during the run whether to stop (Ctrl-C);
    ``keep_rows``: every row kept in memory too (the Run's rows); ``label``: the run's
    name on its figure and progress bar (default: the mission and its FMUs); ``live``: a
    live view's feed (report.live.LiveFeed), one more recorder of the run."""
    spec = checked(spec or FlightSpec(),      # before any FMU is built or loaded
                   paced_only=None if live is None else "--live")
    with opened_system(spec) as opened:
        system, mission, rcita, label_of, experiment = opened
        stop, step = run_times(mission, spec.stop_time, spec.step_size, experiment)
        setup.prepared(system, spec, step, warn)
        label = label or f"{label_of}, {'with' if rcita else 'without'} RCITA"
        rows = MemoryRecorder() if keep_rows else None
        result, data, report = flown(system, spec, mission, Times(stop, step, label), rows,
                                     interrupted, warn, live)
    return Run(result, report, data, rows, mission, label, spec.output_dir, spec)
