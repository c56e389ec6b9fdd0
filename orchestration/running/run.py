"""One run of any prepared system as its spec says: the master made, the recorders
attached (results.csv streamed, rows in memory, an observer's), the run paced where asked,
and summary.json written with the spec that ran, so that the run can be flown again.

What a layer above knows of its own system (the paper's loop: its tracking summary and
figure) comes in as an ``Observer``; the engine names no block.
"""
import contextlib
import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path

from ..cache import writing
from ..errors import UsageError
from ..master.master import Master, checked_coupling
from ..master.selection import Selection
from ..output.recorders import CsvRecorder
from ..realtime.isolation import background_process, checked as checked_isolation, checked_spin
from ..realtime.pacing import Pacer, checked_factor, checked_policy


def checked(spec, paced_only=None):
    """The spec's master and pacing options checked before any FMU is built or loaded;
    ``paced_only``: an option given that only a paced run takes (its name), refused
    without real_time."""
    checked_coupling(spec.coupling)
    if spec.real_time is not None:
        checked_factor(spec.real_time)
    elif paced_only is not None:
        raise UsageError(f"{paced_only} needs --real-time (it shows a paced run as it "
                         "flies: a run as fast as it goes is over before a page draws it)")
    checked_isolation(spec.rt_priority, spec.cpu, spec.real_time)
    checked_policy(spec.deadline_miss)
    checked_spin(spec.spin, spec.real_time)
    return spec


def master_of(system, spec, step, **more):
    """The Master of a prepared system as ``spec`` says (``more``: Master's own, e.g. a
    campaign's keep_instances or watch)."""
    return Master(system, step, spec.coupling, loop_tolerance=spec.loop_tolerance,
                  loop_iterations=spec.loop_iterations,
                  allow_ignored_values=spec.allow_ignored_values, **more)


class Observer:
    """What a layer above adds to a run: its recorders, the summary's first keys, the
    figures' series, and what it does once the summary is written (a figure, a
    warning). This one adds nothing."""
    recorders = ()
    data = {}

    def begin(self, stack, out_dir, pacer):
        """Before the run (``stack``: an ExitStack closed after it)."""

    def summary(self):
        return {}

    def finish(self, report, out_dir, warn):
        """After summary.json is written (``out_dir`` None: nothing written)."""


@dataclass(frozen=True)
class Times:
    """A run's stop time and base communication step (s), and its label."""
    stop: float
    step: float
    label: str = "run"


def fly(system, spec, times, observer=None, rows=None, interrupted=None, warn=None):
    """Run the prepared system as ``spec`` says; with its output_dir, write results.csv,
    summary.json (with the spec) and the observer's figures there; with ``rows`` (a
    MemoryRecorder), keep every row there too. Returns (the master's RunResult, the
    summary). Without ``rows`` nothing kept grows with the run's length.
    ``interrupted``: Master.run's stop request (Ctrl-C); ``warn(text)`` is told of a paced
    run that did not keep up and of values an FMU does not hold (where allowed)."""
    observer = observer or Observer()
    selection = Selection(spec.record or None)
    selection.variables({n: system.description(n).modelVariables for n in system.components})
    pacer = None if spec.real_time is None else Pacer(
        spec.real_time, times.step, deadline_miss=spec.deadline_miss,
        spin=checked_spin(spec.spin, spec.real_time),
        isolation=dict(priority=spec.rt_priority, cpu=spec.cpu, warn=warn))
    master = master_of(system, spec, times.step, record=selection)
    out_dir = None if spec.output_dir is None else Path(spec.output_dir)
    recorders = list(observer.recorders) + ([rows] if rows is not None else [])
    csv = None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        csv = CsvRecorder(out_dir / "results.csv")
        recorders.insert(0, csv)
    reserve = _Reserved(out_dir)             # room for summary.json, should the disk fill
    progress, done = _progress_bar(int(round(times.stop / times.step)), times.label)
    with contextlib.ExitStack() as stack:
        stack.callback(reserve.release)
        observer.begin(stack, out_dir, pacer)
        try:
            result = master.run(times.stop, recorders, record_every=spec.record_every,
                                progress=progress, interrupted=_stop_request(interrupted, csv),
                                pacer=pacer)
        finally:
            done()
        result = _as_written(result, csv, interrupted)
        report = observer.summary()
        report.update(completed=result.completed, error=result.error, steps=result.steps,
                      coupling=spec.coupling, wall_time_s=master.timing["total"])
        _describe(report, result, interrupted, system, master, selection, times.step)
        _told_ignored(master, warn)
        if pacer is not None:
            report["real_time"] = pacer.figures()
            for line in pacer.warnings() if warn and pacer.missed is None else ():
                warn(line)
            if out_dir is not None:
                from ..realtime.pacing_figure import plot_pacing, write_lateness
                _written_or_told(lambda: plot_pacing(pacer, out_dir / "pacing.png",
                                                     times.label), warn)
                _written_or_told(lambda: write_lateness(pacer, out_dir / "lateness.npz"), warn)
        report["spec"] = spec.recorded()
        if out_dir is not None:
            reserve.release()
            try:
                with writing(out_dir / "summary.json") as path:
                    path.write_text(json.dumps(report, indent=2))
            except OSError as error:         # (a full disk: the command's line says so)
                report["summary_not_written"] = error.strerror or str(error)
        written = out_dir is not None and csv.failure is None and \
            "summary_not_written" not in report
        observer.finish(report, out_dir if written else None, warn)
    return result, report


def _describe(report, result, interrupted, system, master, selection, step):
    """The summary's account of the run: where it stopped and why, how each component
    ran, what was set and recorded, multi-rate steps, clocks, integration."""
    if not result.completed:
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
        report["ended_by_fmu"] = dict(result.ended.as_dict(), last_point_s=result.last_time)
    if system.step_sizes:                  # multi-rate: each component's own step
        report["component_steps"] = {n: system.step_sizes.get(n, step)
                                     for n in system.components}
    if master.clock_ticks:                 # FMI 3.0 clocks: ticks of each clock
        report["clock_ticks"] = master.clock_ticks
    if master.integration:                 # model-exchange FMUs: how they were integrated
        report["model_exchange"] = master.integration


def _told_ignored(master, warn):
    for ignored in master.values_set.get("ignored", []) if warn else ():
        warn(f"{ignored['component']}.{ignored['variable']}: set {ignored['set']!r}, "
             f"the FMU holds {ignored['read']!r} after initialisation (allowed by "
             "--allow-ignored-values)")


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
