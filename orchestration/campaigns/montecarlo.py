"""Robustness campaigns: the closed loop over a family of uncertain helicopters.

The paper's claim (Theorems 1-2, Lemma 1) is for any plant inside Assumption 1,
|b - bN| < bN, not only for the one of docs/model.md §1. A campaign draws N plants around the
defaults and flies the mission with each, through the same FMUs:

* the eight coefficients of eq. (1) uniformly within +-spread of their defaults, the
  three input gains (a1_e, a1_p, b_t) further kept strictly inside Assumption 1 against
  the controllers' nominal gains (within ASSUMPTION_MARGIN of bN);
* the disturbance amplitudes uniformly in [0, 2 x default], their phases in [0, 2 pi).

The draw of run i depends only on (seed, i) (numpy's SeedSequence of the pair), so a run
can be repeated alone and a campaign split across machines in any order. This module draws
the cases, runs them (``montecarlo``) and summarises the results; a run on a worker is
``worker``, the Dask side ``cluster``.
"""
import json
import math
import os
from array import array
from pathlib import Path

import numpy as np

from ..errors import UsageError
from ..helicopter.spec import FlightSpec
from .flight import Cluster, fly_cases, manifest_of, prepared
from .journal import Journal
from ..analysis.tracking import (KEPT_ANGLES, KEPT_RESPONSES, STEADY_NOTE,
                                 kept_angles_record, shown)
from ..analysis.verdict import PAPER_ENVELOPE, worse_first_key
from .worker import Case, default_of

COEFFICIENTS = ("a1_e", "a2_e", "a3_e", "a1_p", "a2_p", "a3_p", "b_t", "a2_t")
# input gain -> (controller, its nominal gain parameter): Assumption 1 is |b - bN| < bN
GAINS = {"a1_e": ("attitude_ctrl", "b_e_nom"), "a1_p": ("attitude_ctrl", "b_p_nom"),
         "b_t": ("position_ctrl", "b_t_nom")}
ASSUMPTION_MARGIN = 0.95          # |b - bN| <= 0.95 bN
DISTURBANCE_AXES = ("e", "p", "t")


def draw(seed, run, spread):
    """The plant parameters of run ``run`` of the campaign ``seed``."""
    if not 0 <= spread < 1:
        raise UsageError(f"--spread must be in [0, 1), got {spread:g}")
    rng = np.random.default_rng([int(seed), int(run)])
    plant = {}
    for name in COEFFICIENTS:
        default = default_of("plant", name)
        lo, hi = sorted((default * (1 - spread), default * (1 + spread)))
        if name in GAINS:
            b_nom = default_of(*GAINS[name])
            lo = max(lo, b_nom * (1 - ASSUMPTION_MARGIN))
            hi = min(hi, b_nom * (1 + ASSUMPTION_MARGIN))
        plant[name] = float(rng.uniform(lo, hi))
    for axis in DISTURBANCE_AXES:
        plant[f"d_{axis}_amp"] = float(rng.uniform(0.0, 2.0 * default_of("plant", f"d_{axis}_amp")))
        plant[f"d_{axis}_phase"] = float(rng.uniform(0.0, 2.0 * math.pi))
    return plant


def make_cases(runs, seed, spread):
    return list(cases_of(range(runs), seed, spread))


def cases_of(runs, seed, spread):
    """The cases of the runs ``runs`` (an iterable of run numbers), drawn as they are
    read: a million runs' cases are never all in memory."""
    for i in runs:
        yield Case(i, {"plant": draw(seed, i, spread)})


# -- the table -------------------------------------------------------------------------------

FIGURE_COLUMNS = ["status", "error", "verdict", "lost_at_s", "within_paper_envelope",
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


PERCENTILE_KEYS = ("travel_steady_max_deg", "travel_peak_deg", "elevation_steady_max_deg",
                   "elevation_peak_deg", "saturation_time_s")


class Figures:
    """What the campaign's summary and figure need of its rows, whatever their number: the
    counts, and the percentile figures of the completed runs as float arrays (8 bytes a
    run and figure), read from the table one row at a time."""

    def __init__(self, rows):
        self.runs = self.failed = self.within = 0
        values = {key: array("d") for key in PERCENTILE_KEYS}
        for row in rows:
            self.runs += 1
            self.within += row.get("within_paper_envelope") is True
            if row["status"] != "completed":
                self.failed += 1
                continue
            for key in PERCENTILE_KEYS:
                value = row.get(key, math.nan)
                if not math.isnan(value):
                    values[key].append(value)
        self.values = {key: np.frombuffer(v, dtype=float) if len(v) else np.zeros(0)
                       for key, v in values.items()}

    @classmethod
    def of_table(cls, journal):
        return cls(journal.rows(("status", "within_paper_envelope") + PERCENTILE_KEYS))


def percentiles(figures):
    """{figure: {p5, p50, p95, max}} over the completed runs (a Figures, or rows)."""
    if not isinstance(figures, Figures):
        figures = Figures(figures)
    out = {}
    for key, values in figures.values.items():
        if len(values):
            out[key] = {f"p{q}": float(np.percentile(values, q)) for q in (5, 50, 95)}
            out[key]["max"] = float(values.max())
    return out


def format_percentiles(figures, table):
    if not isinstance(figures, Figures):
        figures = Figures(figures)
    lines = [f"{figures.runs} runs: {figures.runs - figures.failed} completed, "
             f"{figures.failed} failed; {figures.within} within the paper's error envelope "
             f"(elevation {PAPER_ENVELOPE['elevation']}°, travel {PAPER_ENVELOPE['travel']}°)",
             f"{'figure':28s} {'p5':>9s} {'p50':>9s} {'p95':>9s} {'max':>9s}"]
    for key in PERCENTILE_KEYS:
        p = table.get(key, {})
        lines.append(f"{key:28s} " + " ".join(shown(p.get(q), "9.4f")
                                              for q in ("p5", "p50", "p95", "max")))
    if any(key not in table for key in PERCENTILE_KEYS):
        lines.append(f"{STEADY_NOTE}, or of no completed run")
    return "\n".join(lines)


def plot_campaign(figures, bands, path, title):
    """Error distributions (``figures``: a Figures) and the envelope of the travel
    trajectories (``bands``: Trajectories.bands(), or None where no run completed)."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, key, label in ((axes[0], "travel_steady_max_deg", "steady travel error, max [°]"),
                           (axes[1], "elevation_peak_deg", "peak elevation error [°]")):
        values = figures.values[key]
        if len(values):
            ax.hist(values, bins=30, color="tab:blue", alpha=0.8)
        else:
            ax.text(0.5, 0.5, "no data (no steady state reached)", ha="center",
                    transform=ax.transAxes)
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
    ax = axes[2]
    if bands:
        ax.fill_between(bands["time"], bands["min"], bands["max"], color="tab:blue",
                        alpha=0.25, label=f"all {bands['runs']} runs (min..max)")
        sampled = "" if bands["sampled"] == bands["runs"] else \
            f" of {bands['sampled']} runs, every {bands['every']}th"
        ax.fill_between(bands["time"], bands["p5"], bands["p95"], color="tab:blue",
                        alpha=0.5, label=f"5..95 %{sampled}")
        ax.plot(bands["time"], bands["reference"], "k--", lw=1, label="reference")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("travel [°]")
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


class Campaign:
    """A finished (or interrupted) campaign: ``text`` the percentiles as printed,
    ``report`` campaign.json's dict, ``rows`` runs.csv's rows in run order (read from the
    file when asked: a campaign of any size keeps none of them in memory)."""

    def __init__(self, journal, text, report):
        self._journal, self.text, self.report = journal, text, report

    @property
    def rows(self):
        return self._journal.typed_rows()


def montecarlo(out, runs=100, spread=0.3, seed=0, spec=None, cluster=None, resume=False):
    """Fly ``runs`` plants drawn within ±``spread`` of the defaults (campaign ``seed``)
    through ``spec`` (a FlightSpec) (default: the square mission) on ``cluster``; writes runs.csv (each
    row as its run finishes), campaign.png and campaign.json into ``out``. ``resume``:
    go on with the campaign that ``out`` holds, flying only its missing runs (journal).
    Nothing kept in memory grows with the runs but the percentile figures (8 bytes a run
    and figure) and the table's index (where each row starts)."""
    spec, cluster = spec or FlightSpec(), cluster or Cluster()
    if runs < 1:
        raise UsageError(f"--runs must be at least 1, got {runs}")
    first = next(cases_of([0], seed, spread))          # a bad spread fails first
    runs_of, fmus = prepared(spec, cluster)
    out = Path(out)
    manifest = {"kind": "montecarlo", "runs": runs, "seed": seed, "spread": spread,
                **manifest_of(spec, cluster)}
    journal = Journal(out / "runs.csv", table_columns([first.row()]), manifest, resume)
    kept = Trajectories(out, resume, runs)
    done_before = journal.done()

    def finished(result):
        if result[1] is not None:                 # (before its row: a row means it is kept)
            kept.add(result[0]["run"], result[1], result[0])
        journal.add(result[0])

    todo = [i for i in range(runs) if i not in done_before]
    timing = fly_cases(cases_of(todo, seed, spread), runs_of, fmus, cluster,
                       on_result=finished, total=len(todo))
    del todo
    journal.finish()
    kept.close()
    figures = Figures.of_table(journal)
    stats = percentiles(figures)
    text = format_percentiles(figures, stats)
    bands = kept.bands()
    if bands is not None:
        bands["runs"] = figures.runs - figures.failed
    plot_campaign(figures, bands, out / "campaign.png",
                  f"{runs} {runs_of.spec.mission} missions, spread ±{spread:g}, seed {seed}")
    report = {"runs": runs, "seed": seed, "spread": spread,
              "mission": runs_of.spec.mission, "rcita": runs_of.spec.rcita is not False,
              "completed": figures.runs - figures.failed,
              "within_paper_envelope": figures.within,
              "percentiles": stats, **timing, "runs_resumed": len(done_before)}
    (out / "campaign.json").write_text(json.dumps(report, indent=2))
    journal.close()
    return Campaign(journal, text, report)


PERCENTILE_SAMPLE = 500        # runs whose trajectories the 5..95 % band is drawn from


class Trajectories:
    """Each completed run's travel trajectory (every TRAJECTORY_EVERY-th point, float32),
    appended as one record (the run, then the points) to a single file in
    ``out/.trajectories``, so that a resumed campaign's envelope figure has every run's,
    as an uninterrupted one has, and a million runs make one file, not a million. The
    time and the references, the same in every run, are written once beside it. The
    other angles (KEPT_ANGLES) of the worst KEPT_RESPONSES runs so far (their rows'
    worse_first_key), for the report's view of a run: a file rewritten whole (one rename)
    when that set changes, so that a campaign's disk grows by the travel alone."""

    def __init__(self, out, resume, runs):
        self.folder = Path(out) / ".trajectories"
        self.folder.mkdir(parents=True, exist_ok=True)
        self.path, self.common = self.folder / "travel.f32", self.folder / "common.npz"
        self.angles_path = self.folder / "angles.f32"
        self.every = max(1, math.ceil(runs / PERCENTILE_SAMPLE))
        if not resume:
            for old in (self.path, self.common, self.angles_path):
                if old.exists():
                    old.unlink()
        self.points = None
        self._worst = {}                      # run -> (key, its angles' record)
        if self.common.exists():
            with np.load(self.common) as data:
                self.points = len(data["time"])
            record = 8 + 4 * self.points
            size = self.path.stat().st_size if self.path.exists() else 0
            with open(self.path, "ab") as f:
                f.truncate(size - size % record)         # a record torn by the kill: gone
            if self.angles_path.exists():
                stored = np.fromfile(self.angles_path, dtype=kept_angles_record(self.points))
                self._worst = {int(r["run"]): (tuple(r["key"].tolist()), r.tobytes())
                               for r in stored}
        self._file = open(self.path, "ab")

    def add(self, run, trajectory, row=None):
        if self.points is None:
            partial = self.folder / ".common.npz"
            elevation_ref = trajectory.get("reference.elevation_ref")
            with open(partial, "wb") as f:
                np.savez(f, time=trajectory["time"],
                         reference=trajectory["reference.travel_ref"],
                         **({} if elevation_ref is None else
                            {"elevation_reference": elevation_ref}))
            partial.replace(self.common)
            self.points = len(trajectory["time"])
        travel = np.asarray(trajectory["plant.travel"], dtype="<f4")
        if len(travel) != self.points:
            raise ValueError(f"run {run}: {len(travel)} trajectory points, the campaign's "
                             f"runs have {self.points}")
        self._file.write(np.int64(run).astype("<i8").tobytes() + travel.tobytes())
        self._file.flush()
        if row is not None and all(name in trajectory for name in KEPT_ANGLES):
            self._keep_if_worst(run, trajectory, row)

    def _keep_if_worst(self, run, trajectory, row):
        key = tuple(float(k) for k in worse_first_key(row))
        if len(self._worst) >= KEPT_RESPONSES and run not in self._worst:
            least = max(self._worst, key=lambda r: self._worst[r][0])
            if key >= self._worst[least][0]:
                return
            del self._worst[least]
        record = np.zeros((), dtype=kept_angles_record(self.points))
        record["run"], record["key"] = run, key
        record["angles"] = [np.asarray(trajectory[n], dtype="<f4") for n in KEPT_ANGLES]
        self._worst[run] = (key, record.tobytes())
        partial = self.folder / ".angles.f32"
        partial.write_bytes(b"".join(self._worst[r][1] for r in sorted(self._worst)))
        partial.replace(self.angles_path)

    def close(self):
        self._file.close()

    def bands(self, chunk=512):
        """The envelope figure's bands, in memory bounded by PERCENTILE_SAMPLE runs
        whatever the campaign's size: min and max over every run (the file read
        ``chunk`` records at a time), the 5..95 % band over the runs whose number is a
        multiple of ``every`` (all of them up to PERCENTILE_SAMPLE runs); None if none."""
        if self.points is None or not self.path.exists():
            return None
        record = np.dtype([("run", "<i8"), ("travel", "<f4", (self.points,))])
        low = high = None
        sampled = {}
        with open(self.path, "rb") as f:
            while True:
                block = np.fromfile(f, dtype=record, count=chunk)
                if not len(block):
                    break
                travel = block["travel"]
                low = travel.min(axis=0) if low is None else np.minimum(low, travel.min(axis=0))
                high = travel.max(axis=0) if high is None else np.maximum(high, travel.max(axis=0))
                for run, line in zip(block["run"].tolist(), travel):
                    if run % self.every == 0:
                        sampled[run] = line.copy()      # (a run flown twice: once)
        if low is None:
            return None
        with np.load(self.common) as data:
            common = {"time": data["time"], "reference": data["reference"]}
        stack = np.vstack([sampled[r] for r in sorted(sampled)]) if sampled else \
            np.vstack([low, high])
        count = len(sampled)
        del sampled
        p5, p95 = np.empty(self.points), np.empty(self.points)
        for i in range(0, self.points, 256):         # (no copy of the whole stack at once)
            p5[i:i + 256], p95[i:i + 256] = np.percentile(stack[:, i:i + 256], [5, 95], axis=0)
        return {**common, "min": low, "max": high, "p5": p5, "p95": p95,
                "sampled": count, "every": self.every}
