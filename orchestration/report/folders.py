"""What a report shows, read from the folders heli-cosim wrote: a run's (summary.json,
results.csv, a real-time run's lateness.npz), a comparison's two runs (compare's rcita/
and no_rcita/), and a campaign's table with its own figures (montecarlo's runs.csv,
campaign.json and kept travel trajectories; sweep.csv, steps.csv; tune's tuning.json and
verification.csv). A folder that is none of these is refused, naming it."""
import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis.tracking import kept_angles_record
from ..analysis.verdict import worse_first_key
from ..errors import UsageError

CAMPAIGN_FILES = {"montecarlo": ("campaign.json", "runs.csv"),
                  "sweep": ("sweep.json", "sweep.csv"),
                  "steps": ("steps.json", "steps.csv"),
                  "tune": ("tuning.json", "verification.csv")}
MOST_TRAJECTORIES = 500   # a campaign's kept travel trajectories in its page: the worst first


@dataclass
class Run:
    """One run: its label, summary.json's dict, its columns (time first) as arrays, and a
    real-time run's lateness of each paced point (ms) with the period."""
    label: str
    summary: dict
    arrays: dict
    lateness_ms: np.ndarray = None
    lateness_step_s: float = None


@dataclass
class Campaign:
    """A campaign: its kind, its summary's dict, its table (column names, rows of text
    read back as numbers where they are), and montecarlo's kept travel trajectories."""
    kind: str
    summary: dict
    columns: list
    rows: list
    trajectories: dict = field(default_factory=dict)   # run -> travel (deg), float32
    trajectory_time: np.ndarray = None
    trajectory_reference: np.ndarray = None
    # run -> {"elevation", "pitch", "pitch_ref"} (deg), the worst KEPT_RESPONSES runs'
    responses: dict = field(default_factory=dict)
    elevation_reference: np.ndarray = None


def read(folders):
    """(runs, campaign) of the folders given: runs to overlay, or one campaign."""
    folders = [Path(f) for f in folders]
    if not folders:
        raise UsageError("report: give an output folder (of run, compare, montecarlo, "
                         "sweep, steps or tune)")
    runs, campaigns = [], []
    labels = _labels(folders)
    for folder, label in zip(folders, labels):
        if not folder.is_dir():
            raise UsageError(f"{folder}: no such folder")
        kind = kind_of(folder)
        if kind == "run":
            runs.append(read_run(folder, label))
        elif kind == "compare":
            runs += [read_run(folder / sub, f"{label}: {name}" if len(folders) > 1 else name)
                     for sub, name in (("rcita", "with RCITA"), ("no_rcita", "without RCITA"))]
        else:
            campaigns.append(read_campaign(folder, kind))
    if campaigns and len(folders) > 1:
        raise UsageError(f"{folders[[kind_of(f) for f in folders].index(campaigns[0].kind)]}"
                         f": a {campaigns[0].kind} campaign's report is its own; overlay "
                         "run folders only")
    return runs, (campaigns[0] if campaigns else None)


def kind_of(folder):
    folder = Path(folder)
    if (folder / "comparison.json").is_file():
        return "compare"
    for kind, (summary, _) in CAMPAIGN_FILES.items():
        if (folder / summary).is_file():
            return kind
    if (folder / "summary.json").is_file():
        return "run"
    raise UsageError(f"{folder}: not an output folder of heli-cosim (no summary.json, "
                     f"comparison.json, {', '.join(s for s, _ in CAMPAIGN_FILES.values())})")


def _labels(folders):
    """Each folder's label: its name, or as much of its path as tells it apart."""
    names = [f.resolve().name or str(f) for f in folders]
    if len(set(names)) == len(names):
        return names
    return [str(f) for f in folders]


def read_run(folder, label):
    folder = Path(folder)
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError) as error:
        raise UsageError(f"{folder / 'summary.json'}: unreadable ({error})") from None
    results = folder / "results.csv"
    if not results.is_file():
        raise UsageError(f"{results}: missing (the run's rows)")
    run = Run(label, summary, read_results(results))
    late = folder / "lateness.npz"
    if late.is_file():
        with np.load(late) as data:
            run.lateness_ms = np.asarray(data["lateness_ms"], dtype="<f4")
            run.lateness_step_s = float(data["step_s"])
    return run


def read_results(path):
    """results.csv's numeric columns as float64 arrays, by name (a fast text parse: numpy's
    own number reader over the whole file; a torn last line, of a killed run, is left out).
    An empty cell is NaN; a column of text (a String or Binary variable recorded) is left
    out of the page."""
    text = Path(path).read_text()
    header, _, body = text.partition("\n")
    names = header.strip().split(",")
    lines = body.split("\n")
    if lines and lines[-1].count(",") != len(names) - 1:
        lines = lines[:-1]
    if not lines:
        return {name: np.zeros(0) for name in names}
    joined = ",".join(lines)
    try:
        values = np.array(joined.split(","), dtype=float) if ",," in joined or \
            joined.startswith(",") or joined.endswith(",") else np.fromstring(joined, sep=",")
    except ValueError:
        return _by_column(lines, names, path)
    if values.size != len(lines) * len(names):
        return _by_column(lines, names, path)
    table = values.reshape(len(lines), len(names))
    return {name: np.ascontiguousarray(table[:, i]) for i, name in enumerate(names)}


def _by_column(lines, names, path):
    """The slow way, column by column: the numeric ones (an empty cell NaN), the others
    left out."""
    rows = list(csv.reader(lines))
    if any(len(row) != len(names) for row in rows):
        raise UsageError(f"{path}: rows of other than its header's {len(names)} columns: "
                         "not a results.csv of heli-cosim")
    out = {}
    for i, name in enumerate(names):
        try:
            out[name] = np.array([row[i] or "nan" for row in rows], dtype=float)
        except ValueError:
            continue
    if "time" not in out:
        raise UsageError(f"{path}: no numeric time column: not a results.csv of heli-cosim")
    return out


def _number(text):
    if text in ("True", "False"):
        return 1.0 if text == "True" else 0.0
    try:
        return float(text)
    except ValueError:
        return text


def read_table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return [], []
    return rows[0], [[_number(c) if c != "" else None for c in row] for row in rows[1:]]


def read_campaign(folder, kind):
    summary_name, table_name = CAMPAIGN_FILES[kind]
    try:
        summary = json.loads((folder / summary_name).read_text())
    except (OSError, ValueError) as error:
        raise UsageError(f"{folder / summary_name}: unreadable ({error})") from None
    table = folder / table_name
    columns, rows = read_table(table) if table.is_file() else ([], [])
    campaign = Campaign(kind, summary, columns, rows)
    if kind == "montecarlo":
        _kept_trajectories(folder / ".trajectories", campaign)
    return campaign


def worst_first(campaign):
    """The rows' indices, the worst first (analysis.verdict.worse_first_key)."""
    rows = [dict(zip(campaign.columns, row)) for row in campaign.rows]
    return sorted(range(len(rows)), key=lambda i: worse_first_key(rows[i]))


def _kept_trajectories(folder, campaign):
    """montecarlo's travel trajectories (every 10th point of each completed run), the
    worst MOST_TRAJECTORIES runs' of them, and the other angles of the worst
    KEPT_RESPONSES, as the campaign kept them (a campaign of an older release, or of a system that does not record
    them, kept none: its runs show their travel only)."""
    common, path = folder / "common.npz", folder / "travel.f32"
    if not common.is_file() or not path.is_file():
        return
    with np.load(common) as data:
        campaign.trajectory_time = np.asarray(data["time"], dtype=float)
        campaign.trajectory_reference = np.asarray(data["reference"], dtype="<f4")
        if "elevation_reference" in data:
            campaign.elevation_reference = np.asarray(data["elevation_reference"],
                                                      dtype="<f4")
    points = len(campaign.trajectory_time)
    record = np.dtype([("run", "<i8"), ("travel", "<f4", (points,))])
    kept = np.fromfile(path, dtype=record)
    col = campaign.columns.index("run") if "run" in campaign.columns else None
    wanted = [campaign.rows[i][col] for i in worst_first(campaign)][:MOST_TRAJECTORIES] \
        if col is not None else []
    by_run = {int(r): i for i, r in enumerate(kept["run"])}
    for run in wanted:
        if run is not None and int(run) in by_run:
            campaign.trajectories[int(run)] = kept["travel"][by_run[int(run)]]
    angles = folder / "angles.f32"
    if campaign.elevation_reference is None or not angles.is_file():
        return
    for record in np.fromfile(angles, dtype=kept_angles_record(points)):
        if int(record["run"]) in campaign.trajectories:
            campaign.responses[int(record["run"])] = dict(zip(
                ("elevation", "pitch", "pitch_ref"), record["angles"]))
