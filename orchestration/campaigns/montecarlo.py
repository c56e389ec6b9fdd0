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
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..errors import UsageError
from .flight import Cluster, Flight, fly_cases, prepared
from .journal import Journal
from ..analysis.verdict import PAPER_ENVELOPE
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
        raise ValueError(f"--spread must be in [0, 1), got {spread:g}")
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
    return [Case(i, {"plant": draw(seed, i, spread)}) for i in range(runs)]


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
    within = sum(r.get("within_paper_envelope") is True for r in rows)
    lines = [f"{len(rows)} runs: {len(rows) - failed} completed, {failed} failed; "
             f"{within} within the paper's error envelope "
             f"(elevation {PAPER_ENVELOPE['elevation']}°, travel {PAPER_ENVELOPE['travel']}°)",
             f"{'figure':28s} {'p5':>9s} {'p50':>9s} {'p95':>9s} {'max':>9s}"]
    for key, p in table.items():
        lines.append(f"{key:28s} {p['p5']:9.4f} {p['p50']:9.4f} {p['p95']:9.4f} {p['max']:9.4f}")
    return "\n".join(lines)


def plot_campaign(rows, bands, path, title):
    """Error distributions and the envelope of the travel trajectories (``bands``:
    Trajectories.bands(), or None where no run completed)."""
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


@dataclass
class Campaign:
    """A finished (or interrupted) campaign: ``rows`` in run order (runs.csv), ``text`` the
    percentiles as printed, ``report`` campaign.json's dict."""
    rows: list
    text: str
    report: dict


def montecarlo(out, runs=100, spread=0.3, seed=0, flight=None, cluster=None, resume=False):
    """Fly ``runs`` plants drawn within ±``spread`` of the defaults (campaign ``seed``)
    through ``flight`` (default: the square mission) on ``cluster``; writes runs.csv (each
    row as its run finishes), campaign.png and campaign.json into ``out``. ``resume``:
    go on with the campaign that ``out`` holds, flying only its missing runs (journal)."""
    flight, cluster = flight or Flight(), cluster or Cluster()
    if runs < 1:
        raise UsageError(f"--runs must be at least 1, got {runs}")
    cases = make_cases(runs, seed, spread)      # a bad spread fails first
    settings, fmus = prepared(flight, cluster)
    out = Path(out)
    manifest = {"kind": "montecarlo", "runs": runs, "seed": seed, "spread": spread,
                "flight": asdict(flight)}
    journal = Journal(out / "runs.csv", table_columns([cases[0].row()]), manifest, resume)
    kept = Trajectories(out, resume)
    done_before = journal.done()

    def finished(result):
        journal.add(result[0])
        if result[1] is not None:
            kept.add(result[0]["run"], result[1])

    results, timing = fly_cases([c for c in cases if c.run not in done_before], settings,
                                fmus, cluster, on_result=finished)
    journal.finish()
    rows = sorted(journal.typed_rows(), key=lambda r: r["run"])
    stats = percentiles(rows)
    text = format_percentiles(rows, stats)
    plot_campaign(rows, kept.bands(), out / "campaign.png",
                  f"{runs} {flight.mission} missions, spread ±{spread:g}, seed {seed}")
    report = {"runs": runs, "seed": seed, "spread": spread,
              "mission": flight.mission, "rcita": flight.rcita,
              "completed": sum(r["status"] == "completed" for r in rows),
              "within_paper_envelope": sum(r.get("within_paper_envelope") is True for r in rows),
              "percentiles": stats, **timing, "runs_resumed": len(done_before)}
    (out / "campaign.json").write_text(json.dumps(report, indent=2))
    return Campaign(rows, text, report)


PERCENTILE_SAMPLE = 2000       # runs whose trajectories the 5..95 % band is drawn from


class Trajectories:
    """Each completed run's travel trajectory (every TRAJECTORY_EVERY-th point, float32),
    one small file a run in ``out/.trajectories``, so that a resumed campaign's envelope
    figure has every run's, as an uninterrupted one has."""

    def __init__(self, out, resume):
        self.folder = Path(out) / ".trajectories"
        if not resume and self.folder.exists():
            for old in self.folder.glob("run-*.npz"):
                old.unlink()
        self.folder.mkdir(parents=True, exist_ok=True)

    def add(self, run, trajectory):
        partial = self.folder / f".run-{run:09d}.npz"
        with open(partial, "wb") as f:
            np.savez(f, **trajectory)
        partial.replace(self.folder / f"run-{run:09d}.npz")

    def bands(self, sample=PERCENTILE_SAMPLE):
        """The envelope figure's bands, in memory bounded by ``sample`` runs whatever the
        campaign's size: min and max over every run (read one at a time), the 5..95 %
        band over every ``every``-th run (all of them up to ``sample``); None if none."""
        paths = sorted(self.folder.glob("run-*.npz"))
        if not paths:
            return None
        every = max(1, math.ceil(len(paths) / sample))
        low = high = first = None
        kept = []
        for i, path in enumerate(paths):
            with np.load(path) as data:
                travel = data["plant.travel"]
                if first is None:
                    first = {"time": data["time"], "reference": data["reference.travel_ref"]}
                    low, high = travel.copy(), travel.copy()
                else:
                    np.minimum(low, travel, out=low)
                    np.maximum(high, travel, out=high)
                if i % every == 0:
                    kept.append(travel)
        stack = np.vstack(kept)
        p5, p95 = np.percentile(stack, [5, 95], axis=0)
        return {**first, "min": low, "max": high, "p5": p5, "p95": p95,
                "runs": len(paths), "sampled": len(kept), "every": every}
