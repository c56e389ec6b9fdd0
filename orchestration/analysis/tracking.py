"""What a run's numbers say: tracking errors in degrees, their peaks and steady-state
figures, motor saturation (the summary), accumulated row by row or from whole arrays."""
import math

import numpy as np

from .verdict import VerdictAccumulator, format_verdict

DEG = 180.0 / math.pi
MISSIONS = {"hover": {"code": 0, "stop_time": 50.0}, "square": {"code": 1, "stop_time": 200.0}}


# what the summary and the figure read: the paper's loop under our component names
LOOP_COLUMNS = ("plant.elevation", "plant.pitch", "plant.travel", "reference.elevation_ref",
                "reference.travel_ref", "position_ctrl.pitch_ref")
# a campaign's kept record of a run's angles besides the travel, in this order, for the
# KEPT_RESPONSES worst runs (montecarlo writes .trajectories/angles.f32, the report reads it)
KEPT_ANGLES = ("plant.elevation", "plant.pitch", "position_ctrl.pitch_ref")
KEPT_RESPONSES = 50


def kept_angles_record(points):
    """One run's record in angles.f32: the run, its row's worse_first_key, the angles."""
    return np.dtype([("run", "<i8"), ("key", "<f8", (3,)),
                     ("angles", "<f4", (len(KEPT_ANGLES), points))])


STEADY_START_S = 30.0              # the steady window's start (in each half-period)


def steady_mask(t, mission):
    """Where the tracking is in steady state: hover t >= 30 s (docs/model.md §6); square: the last
    20 s of each 50 s half-period, when the filtered reference has settled."""
    if mission == "hover":
        return t >= STEADY_START_S
    return np.mod(t, 50.0) >= STEADY_START_S


# A figure a run cannot have (a steady-state figure of a run that ends before the steady
# window starts) is None in a summary (JSON null) and NOT_AVAILABLE in every terminal
# table, its reason said once below the table (STEADY_NOTE).
NOT_AVAILABLE = "n/a"
STEADY_NOTE = (f"{NOT_AVAILABLE}: a steady-state figure of a run that ends before "
               f"{STEADY_START_S:g} s, where the steady window starts")


def shown(value, spec=".4f"):
    """A figure as a table shows it: formatted by ``spec``, or NOT_AVAILABLE for None or
    NaN (a table read back from CSV has NaN where the summary has None)."""
    missing = value is None or (isinstance(value, float) and math.isnan(value))
    return format(NOT_AVAILABLE, _width(spec)) if missing else format(value, spec)


def _width(spec):
    """The text format of ``spec``'s alignment and width (">10" of "10.4f")."""
    head = spec.split(".")[0]
    digits = "".join(c for c in head if c.isdigit())
    return f">{digits}" if digits else ""


def errors(data):
    """Tracking errors in degrees, on the encoder readings (as the paper measured them)."""
    return {
        "elevation": (data["plant.elevation"] - data["reference.elevation_ref"]) * DEG,
        "travel": (data["plant.travel"] - data["reference.travel_ref"]) * DEG,
        "pitch": (data["plant.pitch"] - data["position_ctrl.pitch_ref"]) * DEG,
    }


AXES = ("elevation", "travel", "pitch")
REFERENCES = {"elevation": "reference.elevation_ref", "travel": "reference.travel_ref",
              "pitch": "position_ctrl.pitch_ref"}
# the plant's true angles, beside its encoder readings (a replacing plant may lack them)
TRUE_ANGLES = {"elevation": "plant.elevation_true", "travel": "plant.travel_true",
               "pitch": "plant.pitch_true"}


def true_errors(data):
    """Tracking errors of the true angles in degrees, for the axes whose true angle the
    data has: the encoder reading toggles between two counts, which hides the error's
    course in a figure (the paper's Fig. 8 reads as the true error)."""
    return {axis: (data[column] - data[REFERENCES[axis]]) * DEG
            for axis, column in TRUE_ANGLES.items() if column in data}
MOTOR_COLUMNS = ("attitude_ctrl.Vf", "attitude_ctrl.Vb")


def _max(a, b):
    """np.maximum that starts from nothing (None); NaN propagates, as in np.max."""
    return b if a is None else np.maximum(a, b)


def _min(a, b):
    return b if a is None else np.minimum(a, b)


def _float(x):
    return None if x is None else float(x)


class SummaryAccumulator:
    """The figures of ``summary``, updated chunk by chunk (dicts of equal-length arrays, in
    time order), so that a run of any length is summarised without keeping its rows, and
    summary() of whole arrays is one update of the same code. Maxima, minima and counts
    are exact whatever the chunking; the rms adds the squares chunk by chunk, which differs
    from one sum over the whole run by rounding only (relative 1e-15)."""

    def __init__(self, mission, v_limits=None, stops=None):
        self.mission, self.v_limits = mission, v_limits
        self.verdict = VerdictAccumulator(stops)
        self.count = 0
        self.first_times = []            # the first two: the recording interval
        self.last_time = None
        self.peak, self.steady_max = dict.fromkeys(AXES), dict.fromkeys(AXES)
        self.steady_squares = dict.fromkeys(AXES, 0.0)
        self.steady_count = 0
        self.pitch_min = self.pitch_max = None
        self.clipped = 0                 # rows with a motor voltage at a limit

    @property
    def columns(self):
        """The columns update() reads."""
        return ("time",) + LOOP_COLUMNS + (MOTOR_COLUMNS if self.v_limits else ())

    def update(self, chunk):
        t = chunk["time"]
        if not len(t):
            return
        steady = steady_mask(t, self.mission)
        any_steady = steady.any()
        chunk_errors = errors(chunk)
        self.verdict.update(t, chunk_errors, steady,
                            {"elevation": chunk["plant.elevation"], "pitch": chunk["plant.pitch"]})
        for axis, err in chunk_errors.items():
            self.peak[axis] = _max(self.peak[axis], np.max(np.abs(err)))
            if any_steady:
                e = err[steady]
                self.steady_max[axis] = _max(self.steady_max[axis], np.max(np.abs(e)))
                self.steady_squares[axis] += np.sum(e ** 2)
        self.steady_count += int(np.count_nonzero(steady))
        self.pitch_min = _min(self.pitch_min, np.min(chunk["plant.pitch"]))
        self.pitch_max = _max(self.pitch_max, np.max(chunk["plant.pitch"]))
        if self.v_limits:
            lo, hi = self.v_limits
            vf, vb = (chunk[c] for c in MOTOR_COLUMNS)
            self.clipped += int(np.sum((vf >= hi) | (vf <= lo) | (vb >= hi) | (vb <= lo)))
        self.first_times = (self.first_times + list(t[:2]))[:2]
        self.last_time = t[-1]
        self.count += len(t)

    def result(self):
        n = self.steady_count
        out = {"mission": self.mission,
               "stop_time": float(self.last_time) if self.count else 0.0, "errors_deg": {}}
        for axis in AXES:
            out["errors_deg"][axis] = {
                "peak": _float(self.peak[axis]),
                "steady_max": _float(self.steady_max[axis]),
                "steady_rms": float(np.sqrt(self.steady_squares[axis] / n)) if n else None,
            }
        out["pitch_deg"] = {"max": None if self.count == 0 else float(self.pitch_max * DEG),
                            "min": None if self.count == 0 else float(self.pitch_min * DEG)}
        out["saturation_time_s"] = None
        interval = (self.first_times[1] - self.first_times[0]) if self.count > 1 else 0.0
        if self.v_limits and self.count > 1:
            out["saturation_time_s"] = float(self.clipped * interval)
        if self.count:
            out["tracking"] = self.verdict.result(
                {axis: values["steady_max"] for axis, values in out["errors_deg"].items()},
                out["saturation_time_s"], float(self.last_time - self.first_times[0]),
                float(interval))
        return out


def summary(data, mission, v_limits=None, stops=None):
    """Peak, steady max and steady rms tracking errors, the pitch range, the time with a
    motor voltage at its limit (if v_limits) and the verdict (``tracking``: the stops
    criterion where ``stops`` are given), of a run's arrays."""
    accumulator = SummaryAccumulator(mission, v_limits, stops)
    accumulator.update(data)
    return accumulator.result()


def format_summary(s):
    lines = [f"mission {s['mission']}, {s['stop_time']:g} s"]
    for axis, v in s["errors_deg"].items():
        lines.append(f"  {axis:9s} error [deg]: peak {shown(v['peak'])}, steady max "
                     f"{shown(v['steady_max'])}, steady rms {shown(v['steady_rms'])}")
    if any(v["steady_max"] is None for v in s["errors_deg"].values()):
        lines.append(f"  ({STEADY_NOTE})")
    lines.append(f"  pitch [deg]: {s['pitch_deg']['min']:.2f} .. {s['pitch_deg']['max']:.2f}")
    sat = s["saturation_time_s"]
    lines.append(f"  motor saturation: {NOT_AVAILABLE if sat is None else f'{sat:.2f} s'}")
    if "tracking" in s:
        lines.append(format_verdict(s["tracking"]))
    return "\n".join(lines)
