"""``heli-cosim compare`` and ``heli_cosim.compare``: the mission with and without RCITA,
the paper's Fig. 8, in one place for the command and the API."""
import json
from dataclasses import dataclass, field
from pathlib import Path

from ..analysis.figures import plot_comparison
from ..analysis.tracking import LOOP_COLUMNS, STEADY_NOTE, shown
from ..errors import UsageError
from ..master.selection import Selection
from ..helicopter.runner import (chosen_implementations, given_ticks, isolated, make_system,
                                 multirate, run_times, simulate_system)
from .flight import Flight

RUNS = (("with RCITA", True), ("without RCITA", False))
QUANTITIES = [(axis, key) for axis in ("elevation", "travel")
              for key in ("peak", "steady_max", "steady_rms")]


@dataclass
class Comparison:
    """Both runs' summaries (summary.json's dicts, by label), the table's rows
    (quantity, with RCITA, without RCITA; degrees) and its text; ``failed`` is the
    (result, folder, label) of a run that did not complete, the rest then empty."""
    reports: dict
    rows: list = field(default_factory=list)
    text: str = ""
    failed: tuple = None


def compare(out, flight=None, record=None, interrupted=None):
    """Fly ``flight``'s mission (a campaigns.flight.Flight; its ``rcita`` is overridden)
    with and without RCITA, write each run's files into out/rcita and out/no_rcita (each
    results.csv holding what ``record``'s patterns select, as run --record; None: the
    outputs), and tracking_errors.png, comparison.txt and comparison.json into out.
    ``interrupted()`` (interrupt.catching_sigint) stops the run under way as it stops
    ``run``: its rows and summary kept, the comparison not made."""
    flight = flight or Flight()
    mission = flight.mission
    stop, step = run_times(mission, flight.stop_time, flight.step_size)
    runs, reports = {}, {}
    for label, rcita in RUNS:
        system = make_system(mission, rcita, list(flight.parameters), list(flight.replace),
                             flight.native, flight.fmi_version, clocked=flight.clocked)
        isolated(system, flight.isolate, flight.call_timeout)
        multirate(system, flight.component_steps, step)
        chosen_implementations(system, flight.implementations)
        given_ticks(system, flight.ticks)
        if record and label == RUNS[0][0]:
            _records_the_loop(system, record)
        folder = Path(out) / ("rcita" if rcita else "no_rcita")
        result, data, report = simulate_system(system, mission, stop, step, folder,
                                               f"{mission}, {label}",
                                               coupling=flight.coupling,
                                               allow_ignored_values=flight.allow_ignored_values,
                                               record=record, interrupted=interrupted)
        if not result.completed:
            reports[label] = report
            return Comparison(reports, failed=(result, folder, label))
        runs[label], reports[label] = data, report
    plot_comparison(runs, Path(out) / "tracking_errors.png")
    rows = [(f"{axis} {key}", *(reports[label]["errors_deg"][axis][key] for label in runs))
            for axis, key in QUANTITIES]
    text = "\n".join(["quantity [deg]                  with RCITA   without RCITA",
                      *(f"{q:30s} {shown(a, '10.4f')}   {shown(b, '10.4f')}"
                        for q, a, b in rows)]
                     + ([STEADY_NOTE] if any(None in row for row in rows) else []))
    (Path(out) / "comparison.txt").write_text(text + "\n")
    (Path(out) / "comparison.json").write_text(json.dumps(reports, indent=2))
    return Comparison(reports, rows, text)


def _records_the_loop(system, record):
    """A UsageError, before any run, where --record leaves out a column of the loop
    that the comparison is made of."""
    selection = Selection(record)
    chosen = selection.variables({n: system.description(n).modelVariables
                                  for n in system.components})
    names = {f"{n}.{v}" for n, variables in chosen.items() for v in variables}
    lacking = [c for c in LOOP_COLUMNS if c not in names]
    if lacking:
        raise UsageError(f"--record {' '.join(selection.patterns)}: compare is made of the loop's "
                         f"columns, and these leave out {', '.join(lacking)} (add "
                         "--record output to keep the outputs)")
