"""Robustness campaigns: the closed loop over a family of uncertain helicopters.

The paper's claim (Theorems 1-2, Lemma 1) is for any plant inside Assumption 1,
|b - bN| < bN, not only for the one of SPEC §1. A campaign draws N plants around the
defaults and flies the mission with each, through the same FMUs:

* the eight coefficients of eq. (1) uniformly within +-spread of their defaults, the
  three input gains (a1_e, a1_p, b_t) further kept strictly inside Assumption 1 against
  the controllers' nominal gains (within ASSUMPTION_MARGIN of bN);
* the disturbance amplitudes uniformly in [0, 2 x default], their phases in [0, 2 pi).

The draw of run i depends only on (seed, i) (numpy's SeedSequence of the pair), so a run
can be repeated alone and a campaign split across machines in any order. This module is
what runs on a worker (``Evaluator``) and what summarises the results; cluster.py does the
Dask side.
"""
import csv
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .analysis import DEG, errors, summary
from .build import facade_class
from .master import Master
from .recorders import MemoryRecorder
from .system import read_system

COEFFICIENTS = ("a1_e", "a2_e", "a3_e", "a1_p", "a2_p", "a3_p", "b_t", "a2_t")
# input gain -> (controller, its nominal gain parameter): Assumption 1 is |b - bN| < bN
GAINS = {"a1_e": ("attitude_ctrl", "b_e_nom"), "a1_p": ("attitude_ctrl", "b_p_nom"),
         "b_t": ("position_ctrl", "b_t_nom")}
ASSUMPTION_MARGIN = 0.95          # |b - bN| <= 0.95 bN
DISTURBANCE_AXES = ("e", "p", "t")
# the paper's Fig. 6/7 envelope of the square-mission tracking errors (rig), degrees,
# for reference minus angle (SPEC §6: "within about -2...6° (xi), -4...8° (psi)")
PAPER_ENVELOPE = {"elevation": (-2.0, 6.0), "travel": (-4.0, 8.0)}
TRAJECTORY_EVERY = 10             # travel trajectory kept every 10th point for the envelope


def _defaults(block, name):
    return getattr(facade_class(block).model_class.Parameters, name)


def draw(seed, run, spread):
    """The plant parameters of run ``run`` of the campaign ``seed``."""
    if not 0 <= spread < 1:
        raise ValueError(f"--spread must be in [0, 1), got {spread:g}")
    rng = np.random.default_rng([int(seed), int(run)])
    plant = {}
    for name in COEFFICIENTS:
        default = _defaults("plant", name)
        lo, hi = sorted((default * (1 - spread), default * (1 + spread)))
        if name in GAINS:
            b_nom = _defaults(*GAINS[name])
            lo = max(lo, b_nom * (1 - ASSUMPTION_MARGIN))
            hi = min(hi, b_nom * (1 + ASSUMPTION_MARGIN))
        plant[name] = float(rng.uniform(lo, hi))
    for axis in DISTURBANCE_AXES:
        plant[f"d_{axis}_amp"] = float(rng.uniform(0.0, 2.0 * _defaults("plant", f"d_{axis}_amp")))
        plant[f"d_{axis}_phase"] = float(rng.uniform(0.0, 2.0 * math.pi))
    return plant


@dataclass
class Settings:
    """What every run of a campaign shares."""
    mission: str = "square"
    mission_code: int = 1
    stop_time: float = 200.0
    step_size: float = 0.01
    parameters: dict = field(default_factory=dict)    # component -> {variable: value}
    reuse_instances: bool = True


@dataclass
class Case:
    run: int
    parameters: dict                                  # component -> {variable: value}

    def row(self):
        """The start of its table row: the run and its parameters as component.variable."""
        return {"run": self.run, **{f"{c}.{k}": v for c, values in self.parameters.items()
                                    for k, v in values.items()}}


def make_cases(runs, seed, spread):
    return [Case(i, {"plant": draw(seed, i, spread)}) for i in range(runs)]


# -- one run's figures -----------------------------------------------------------------------

def figures(data, settings, v_limits):
    """The summary figures of one run (analysis.summary, flattened), the signed error
    ranges against the paper's envelope and the time at the stops; degrees, seconds."""
    report = summary(data, settings.mission, v_limits)
    out = {}
    e = errors(data)
    for axis, values in report["errors_deg"].items():
        for key in ("peak", "steady_max", "steady_rms"):
            v = values[key]
            out[f"{axis}_{key}_deg"] = math.nan if v is None else v
        out[f"{axis}_min_deg"] = float(np.min(-e[axis]))         # reference minus angle
        out[f"{axis}_max_deg"] = float(np.max(-e[axis]))
    out["within_paper_envelope"] = all(
        lo <= out[f"{a}_min_deg"] and out[f"{a}_max_deg"] <= hi
        for a, (lo, hi) in PAPER_ENVELOPE.items())
    out["saturation_time_s"] = report["saturation_time_s"]
    t = data["time"]
    h = float(t[1] - t[0]) if len(t) > 1 else settings.step_size
    plant = settings.parameters.get("plant", {})
    for axis in ("elevation", "pitch"):
        column = data.get(f"plant.{axis}_true")
        if column is None:                       # a replacing plant without true angles
            out[f"{axis}_stop_time_s"] = math.nan
            continue
        low = plant.get(f"{axis}_min", _defaults("plant", f"{axis}_min"))
        high = plant.get(f"{axis}_max", _defaults("plant", f"{axis}_max"))
        out[f"{axis}_stop_time_s"] = float(np.sum((column <= low) | (column >= high)) * h)
    return out


# -- the worker side -----------------------------------------------------------------------

class Evaluator:
    """Runs cases of one campaign in one process: the FMUs written once, the instances
    kept and reset between runs (Master(keep_instances=True))."""

    def __init__(self, fmu_blobs, settings):
        self.folder = Path(tempfile.mkdtemp(prefix="heli_cosim_worker_"))
        paths = {}
        for block, (name, blob) in fmu_blobs.items():
            path = self.folder / block / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(blob)
            paths[block] = path
        self.system = read_system(fmus=paths)
        self.settings = settings
        self.master = Master(self.system, settings.step_size,
                             keep_instances=settings.reuse_instances)
        self.fatal = False      # an FMU went fatal here: this process must not run it again

    def close(self):
        self.master.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def __call__(self, case):
        s = self.settings
        params = {c: dict(v) for c, v in s.parameters.items()}
        params.setdefault("reference", {})["mission"] = s.mission_code
        for component, values in case.parameters.items():
            params.setdefault(component, {}).update(values)
        self.system.parameters = params
        memory = MemoryRecorder()
        row = case.row()
        try:
            result = self.master.run(s.stop_time, [memory])
        except Exception as error:                         # a bad case, not a bad campaign
            result = None
            message = f"{type(error).__name__}: {error}"
        else:
            message = result.error
            self.fatal = self.fatal or result.fatal
        data = memory.arrays()
        completed = result is not None and result.completed
        row["status"] = "completed" if completed else "failed"
        row["error"] = "" if completed else " ".join(str(message).split())
        att = params.get("attitude_ctrl", {})
        if completed:
            row.update(figures(data, s, (att.get("v_min", -16.55), att.get("v_max", 16.55))))
        trajectory = None
        if completed:
            trajectory = {name: (data[name][::TRAJECTORY_EVERY] * DEG).astype(np.float32)
                          for name in ("plant.travel", "reference.travel_ref")}
            trajectory["time"] = data["time"][::TRAJECTORY_EVERY]
        return row, trajectory, self.master.timing["total"]


_FMUS = {}            # on a worker: campaign key -> FMU blobs (from the worker plugin)
_EVALUATORS = {}      # (campaign key, settings) -> Evaluator


def receive_fmus(key, blobs):
    _FMUS[key] = blobs


_RETIRED = []         # on a worker: an FMU went fatal in this process
RETIRE_WAIT_S = 60.0  # how long a case that reaches a retiring process waits for its end


def evaluate(case, settings, key):
    """Entry point on a worker: one Evaluator per campaign and process, kept between runs.
    Returns (row, trajectory, seconds, retire).

    A run in which an FMU went fatal is a failed row like any other, but FMI 2.0 allows no
    further call to that FMU, and a Python FMU's fatal error may have corrupted the
    process's interpreter. So ``retire`` is then this worker's address: the client, once it
    holds the row, ends the process (cluster.run_cases) and its nanny starts a new one. A
    case that reaches this process meanwhile waits, and runs elsewhere when it is gone."""
    if _RETIRED:
        time.sleep(RETIRE_WAIT_S)
    evaluator = _EVALUATORS.get((key, repr(settings)))
    if evaluator is None:
        if key not in _FMUS:
            raise RuntimeError(f"this worker has not received the FMUs of campaign {key}")
        for old in list(_EVALUATORS):
            _EVALUATORS.pop(old).close()
        evaluator = Evaluator(_FMUS[key], settings)
        _EVALUATORS[(key, repr(settings))] = evaluator
    row, trajectory, seconds = evaluator(case)
    if not evaluator.fatal:
        return row, trajectory, seconds, None
    _RETIRED.append(case.run)
    from distributed import get_worker
    return row, trajectory, seconds, get_worker().address


# -- the table -------------------------------------------------------------------------------

FIGURE_COLUMNS = ["status", "error", "within_paper_envelope",
                  "elevation_peak_deg", "elevation_steady_max_deg", "elevation_steady_rms_deg",
                  "elevation_min_deg", "elevation_max_deg",
                  "travel_peak_deg", "travel_steady_max_deg", "travel_steady_rms_deg",
                  "travel_min_deg", "travel_max_deg",
                  "pitch_peak_deg", "pitch_steady_max_deg", "pitch_steady_rms_deg",
                  "saturation_time_s", "elevation_stop_time_s", "pitch_stop_time_s"]


def table_columns(rows):
    """The table's columns: the run, the drawn parameters, then the figures."""
    drawn = sorted({k for r in rows for k in r if "." in k})
    return ["run", *drawn, *FIGURE_COLUMNS]


def write_table(rows, path):
    """One row per run, ordered by run."""
    rows = sorted(rows, key=lambda r: r["run"])
    columns = table_columns(rows)
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, columns, extrasaction="ignore")
        writer.writeheader()
        for r in rows:
            writer.writerow({k: _cell(r.get(k, "")) for k in columns})
    return path


def _cell(value):
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return value


def percentiles(rows, keys=("travel_steady_max_deg", "travel_peak_deg",
                            "elevation_steady_max_deg", "elevation_peak_deg",
                            "saturation_time_s")):
    """{figure: {p5, p50, p95, max}} over the completed runs."""
    done = [r for r in rows if r["status"] == "completed"]
    out = {}
    for key in keys:
        values = np.array([r[key] for r in done if not math.isnan(r[key])])
        if len(values):
            out[key] = {f"p{q}": float(np.percentile(values, q)) for q in (5, 50, 95)}
            out[key]["max"] = float(values.max())
    return out


def format_percentiles(rows, table):
    failed = sum(r["status"] != "completed" for r in rows)
    within = sum(bool(r.get("within_paper_envelope")) for r in rows)
    lines = [f"{len(rows)} runs: {len(rows) - failed} completed, {failed} failed; "
             f"{within} within the paper's error envelope "
             f"(elevation {PAPER_ENVELOPE['elevation']}°, travel {PAPER_ENVELOPE['travel']}°)",
             f"{'figure':28s} {'p5':>9s} {'p50':>9s} {'p95':>9s} {'max':>9s}"]
    for key, p in table.items():
        lines.append(f"{key:28s} {p['p5']:9.4f} {p['p50']:9.4f} {p['p95']:9.4f} {p['max']:9.4f}")
    return "\n".join(lines)


def plot_campaign(rows, trajectories, path, title):
    """Error distributions and the envelope of all travel trajectories (dicts of
    time, plant.travel and reference.travel_ref in degrees, one per completed run)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt
    done = [r for r in rows if r["status"] == "completed"]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, key, label in ((axes[0], "travel_steady_max_deg", "steady travel error, max [°]"),
                           (axes[1], "elevation_peak_deg", "peak elevation error [°]")):
        values = [r[key] for r in done if not math.isnan(r[key])]
        if values:
            ax.hist(values, bins=30, color="tab:blue", alpha=0.8)
        else:
            ax.text(0.5, 0.5, "no data (no steady state reached)", ha="center",
                    transform=ax.transAxes)
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
    ax = axes[2]
    if trajectories:
        time, reference = trajectories[0]["time"], trajectories[0]["reference.travel_ref"]
        stack = np.vstack([tr["plant.travel"] for tr in trajectories])
        ax.fill_between(time, stack.min(axis=0), stack.max(axis=0), color="tab:blue",
                        alpha=0.25, label=f"all {len(stack)} runs (min..max)")
        ax.fill_between(time, *np.percentile(stack, [5, 95], axis=0), color="tab:blue",
                        alpha=0.5, label="5..95 %")
        ax.plot(time, reference, "k--", lw=1, label="reference")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("travel [°]")
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
