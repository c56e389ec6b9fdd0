"""``heli-cosim compare`` and ``heli_cosim.compare``: the mission with and without RCITA,
the paper's Fig. 8, in one place for the command and the API."""
import json
from dataclasses import dataclass, field
from pathlib import Path

from ..analysis.figures import plot_comparison
from ..analysis.tracking import LOOP_COLUMNS, STEADY_NOTE, shown
from ..errors import UsageError
from ..master.selection import Selection
from ..helicopter.runner import opened_system, run
from ..helicopter.spec import FlightSpec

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


def compare(spec=None, interrupted=None, warn=None):
    """Fly ``spec``'s mission (a FlightSpec; its ``rcita`` is overridden) with and without
    RCITA, each run as ``heli-cosim run`` flies it (helicopter.runner.run), its files in
    output_dir/rcita and output_dir/no_rcita (each results.csv holding what the spec's
    ``record`` selects; none: the outputs), and tracking_errors.png, comparison.txt and
    comparison.json in output_dir. ``interrupted()`` (interrupt.catching_sigint) stops the
    run under way as it stops ``run``: its rows and summary kept, the comparison not
    made; ``warn`` is told what a run tells."""
    spec = spec or FlightSpec(mission="square")
    out = Path(spec.output_dir)
    if spec.record:
        with opened_system(spec.but(rcita=True)) as (system, *_):
            _records_the_loop(system, spec.record)
    runs, reports = {}, {}
    mission = spec.mission or "square"
    for label, rcita in RUNS:
        folder = out / ("rcita" if rcita else "no_rcita")
        done = run(spec.but(mission=mission, rcita=rcita, output_dir=str(folder)), warn,
                   interrupted, label=f"{mission}, {label}")
        if not done.result.completed:
            reports[label] = done.report
            return Comparison(reports, failed=(done.result, folder, label))
        runs[label], reports[label] = done.data, done.report
    plot_comparison(runs, out / "tracking_errors.png")
    rows = [(f"{axis} {key}", *(reports[label]["errors_deg"][axis][key] for label in runs))
            for axis, key in QUANTITIES]
    text = "\n".join(["quantity [deg]                  with RCITA   without RCITA",
                      *(f"{q:30s} {shown(a, '10.4f')}   {shown(b, '10.4f')}"
                        for q, a, b in rows)]
                     + ([STEADY_NOTE] if any(None in row for row in rows) else []))
    (out / "comparison.txt").write_text(text + "\n")
    (out / "comparison.json").write_text(json.dumps(reports, indent=2))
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
