"""The communication-step study (``heli-cosim steps``, ``heli_cosim.steps``): which steps
keep the loop's performance, and where it breaks.

The paper runs its controllers at 10 ms; a user who puts them on a slower target asks
first how far that can go. The study flies the mission once per step of a list (in
parallel on the cluster), each run judged by its verdict (analysis.verdict), then bisects
between the largest step whose loop is not lost (``ok``, or ``degraded``: stable, if
worse) below the smallest ``lost`` one and that one, to ``resolution``, for the stability
limit: the largest step whose loop is not lost.

The plant's own integration follows the step: its RK4 substeps are set so that its
internal step never exceeds PLANT_STEP (10 ms, the paper's and our default), so a large
communication step measures the sampled controller, not a coarser plant. A replacing plant
without a ``substeps`` parameter integrates as it does itself (``steps.json`` says so).
"""
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import UsageError
from ..helicopter.spec import FlightSpec
from .flight import Cluster, fly_cases, manifest_of, prepared
from .journal import Journal
from .worker import Case

PLANT_STEP = 0.01
COLUMNS = ["step_size", "verdict", "status", "error", "plant_substeps",
           "elevation_peak_deg", "elevation_steady_max_deg", "travel_peak_deg",
           "travel_steady_max_deg", "pitch_peak_deg", "pitch_steady_max_deg",
           "saturation_time_s", "lost_at_s"]


@dataclass
class StepStudy:
    """``rows`` by step (steps.csv, bisection runs included), ``report`` steps.json's dict."""
    rows: list
    report: dict


def parse_steps(text):
    """"0.001,0.005,0.01" (or numbers) -> sorted distinct positive steps."""
    if isinstance(text, str):
        try:
            values = [float(v) for v in text.split(",") if v.strip()]
        except ValueError:
            raise UsageError(f"--steps '{text}': expected step sizes in seconds, separated "
                             "by commas") from None
    else:
        values = [float(v) for v in text]
    if not values or any(not (math.isfinite(v) and v > 0) for v in values):
        raise UsageError(f"--steps {text}: every step must be a positive number of seconds")
    return sorted(set(values))


def substeps_for(step):
    return max(1, math.ceil(step / PLANT_STEP - 1e-9))


def _case(run, step, plant_has_substeps):
    parameters = {"plant": {"substeps": substeps_for(step)}} if plant_has_substeps else {}
    return Case(run, parameters, step_size=step)


def _row(result, step, plant_has_substeps):
    row, _, _ = result
    out = {"step_size": step, "plant_substeps": substeps_for(step) if plant_has_substeps
           else ""}
    out.update({k: row.get(k, "") for k in COLUMNS if k not in out})
    if row.get("status") != "completed":
        out["verdict"] = "failed"
    return out


def steps(out, step_sizes, spec=None, cluster=None, resolution=0.001, resume=False):
    """Fly ``spec`` (a FlightSpec) (default: the square mission) at each of ``step_sizes`` on
    ``cluster``, bisect the stability limit to ``resolution`` seconds, and write steps.csv
    (row by row; ``resume``: go on with the study ``out`` holds), steps.json and
    steps.png into ``out``."""
    spec, cluster = spec or FlightSpec(), cluster or Cluster()
    grid = parse_steps(step_sizes)
    if not resolution > 0:
        raise UsageError(f"--resolution must be positive, got {resolution:g}")
    runs_of, fmus = prepared(spec, cluster)
    plant_has_substeps = _declares(fmus.get("plant"), "substeps")
    out = Path(out)
    manifest = {"kind": "steps", "steps": grid, "resolution": resolution,
                **manifest_of(spec, cluster)}
    journal = Journal(out / "steps.csv", COLUMNS, manifest, resume, key="step_size",
                      text_columns=("verdict", "status", "error"))
    rows, timings = journal.typed_rows(), []

    def finished(result):                    # each row made once: on disk, and here
        row = _row(result, result[0]["step_size"], plant_has_substeps)
        journal.add(row)
        rows.append(row)

    def fly(values):
        known = {r["step_size"] for r in rows}
        todo = [v for v in values if v not in known]
        cases = [_case(len(rows) + i, step, plant_has_substeps) for i, step in enumerate(todo)]
        timing = fly_cases(cases, runs_of, fmus, cluster, on_result=finished)
        timings.append(timing)
        by_step = {r["step_size"]: r for r in rows}
        return [by_step[v] for v in values if v in by_step], timing["interrupted"]

    _, stopped = fly(grid)
    bracket = _bracket(rows)
    while bracket and not stopped and bracket[1] - bracket[0] > resolution:
        middle = _midpoint(*bracket, resolution)
        (row,), stopped = fly([middle])
        bracket = (middle, bracket[1]) if row["verdict"] in ("ok", "degraded") \
            else (bracket[0], middle)
    journal.finish()
    rows = sorted(journal.typed_rows(), key=lambda r: r["step_size"])
    journal.close()
    report = {
        "mission": runs_of.spec.mission, "rcita": runs_of.spec.rcita is not False, "coupling": runs_of.spec.coupling,
        "steps": grid, "resolution_s": resolution,
        "largest_ok_step": _largest(rows, ("ok",)),
        "largest_stable_step": bracket[0] if bracket else _largest(rows, ("ok", "degraded")),
        "smallest_lost_step": bracket[1] if bracket else _smallest_lost(rows),
        "bisection_runs": sum(1 for r in rows if r["step_size"] not in grid),
        "plant_integration": (f"RK4 substeps follow the step: internal step <= {PLANT_STEP:g} s"
                              if plant_has_substeps else "the replacing plant's own"),
        "interrupted": stopped, "runs": len(rows),
        "wall_time_s": sum(t["wall_time_s"] for t in timings),
    }
    (out / "steps.json").write_text(json.dumps(report, indent=2))
    plot_steps(rows, report, out / "steps.png")
    return StepStudy(rows, report)


def _bracket(rows):
    """(the largest step below the smallest lost one whose loop is not lost: ok, or
    degraded, which is stable too; smallest lost step), or None."""
    lost = [r["step_size"] for r in rows if r["verdict"] == "lost"]
    if not lost:
        return None
    below = [r["step_size"] for r in rows if r["verdict"] in ("ok", "degraded")
             and r["step_size"] < min(lost)]
    return (max(below), min(lost)) if below else None


def _midpoint(low, high, resolution):
    """The middle, on the resolution's grid where that stays strictly inside."""
    middle = round((low + high) / 2 / resolution) * resolution
    return middle if low < middle < high else (low + high) / 2


def _largest(rows, verdicts):
    found = [r["step_size"] for r in rows if r["verdict"] in verdicts]
    return max(found) if found else None


def _smallest_lost(rows):
    lost = [r["step_size"] for r in rows if r["verdict"] == "lost"]
    return min(lost) if lost else None


def _declares(fmu, name):
    if fmu is None:
        return False
    from fmpy import read_model_description
    return any(v.name == name for v in read_model_description(str(fmu)).modelVariables)


def plot_steps(rows, report, path):
    """Peak and steady errors against the step, log-log, each point coloured by its
    verdict; the paper's 10 ms and the stability limit marked."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    from matplotlib.figure import Figure
    colours = {"ok": "tab:green", "degraded": "tab:orange", "lost": "tab:red",
               "failed": "k"}
    fig = Figure(figsize=(7, 5))
    ax = fig.subplots()
    done = [r for r in rows if r["status"] == "completed"]
    for key, style in (("travel_peak_deg", "-"), ("travel_steady_max_deg", "--"),
                       ("elevation_peak_deg", ":")):
        points = [(r["step_size"], r[key]) for r in done
                  if isinstance(r[key], float) and r[key] > 0 and math.isfinite(r[key])]
        if points:
            ax.plot(*zip(*points), style, color="0.4", lw=1, label=key.replace("_", " "))
        for step, value in points:
            verdict = next(r["verdict"] for r in done if r["step_size"] == step)
            ax.plot(step, value, "o", color=colours[verdict], ms=5)
    ax.axvline(0.01, color="tab:blue", lw=1, label="the paper's 10 ms")
    if report["largest_stable_step"]:
        ax.axvline(report["largest_stable_step"], color="tab:red", ls="--", lw=1,
                   label=f"stability limit {report['largest_stable_step']:g} s")
    for verdict, colour in colours.items():
        ax.plot([], [], "o", color=colour, label=verdict)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("communication step (s)")
    ax.set_ylabel("tracking error (deg)")
    ax.set_title(f"{report['mission']} mission, {'with' if report['rcita'] else 'without'} "
                 f"RCITA, {report['coupling']} coupling")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
