"""A verdict on every run: did the loop track (``ok``), track worse than the paper's
controller does (``degraded``), or lose the helicopter (``lost``)?

A run's numbers alone do not say it: at a 50 ms communication step the loop is unstable,
the helicopter spins, and the summary still prints figures (a travel error of thousands of
degrees). The verdict reads the same rows as the summary, chunk by chunk, in memory that
does not grow with the run, and states the criteria and the figures behind it:

lost, at the first time any of these holds:
  * an elevation or travel tracking error beyond LOST_ERROR_DEG (30°: more than the
    square wave's whole travel step of 20°, so the reference is no longer followed);
  * a pitch tracking error beyond LOST_PITCH_ERROR_DEG (60°: the pitch reference stays
    within ±25° in the missions, so the pitch is near a stop, or flipping over).
degraded, if not lost and any of these holds:
  * envelope: a tracking error (reference minus angle) outside the paper's envelope of
    its rig's square-mission errors (elevation -2...6°, travel -4...8°; Figs. 6-7);
  * steady: the steady-state maximum of the elevation or travel error above
    STEADY_LIMIT_DEG (0.5°, ten times what the paper's controller leaves in simulation:
    the loop settles, but not as the paper's does; without RCITA the travel's is 0.6-0.7°);
  * growing: the steady-state error of elevation or travel at the end of the run more than
    GROWTH_FACTOR (2) times, and more than 0.2° above, its level in the first steady
    window (a slow divergence or a growing oscillation);
  * saturation: a motor voltage at its limit for more than SATURATION_FRACTION (5 %) of
    the run;
  * stops: the elevation or pitch at a mechanical stop at any time.
ok otherwise.
"""
import math

import numpy as np

LOST_ERROR_DEG = 30.0
LOST_PITCH_ERROR_DEG = 60.0
PAPER_ENVELOPE = {"elevation": (-2.0, 6.0), "travel": (-4.0, 8.0)}
STEADY_LIMIT_DEG = 0.5
GROWTH_FACTOR = 2.0
GROWTH_MIN_DEG = 0.2
SATURATION_FRACTION = 0.05
STOP_MARGIN = math.radians(0.2)       # an encoder reading this close to a stop is at it
WINDOW_S = 10.0                       # steady-state windows for the growth criterion
CRITERIA = {"lost_error_deg": LOST_ERROR_DEG, "lost_pitch_error_deg": LOST_PITCH_ERROR_DEG,
            "envelope_deg": PAPER_ENVELOPE, "steady_max_deg": STEADY_LIMIT_DEG,
            "growth_factor": GROWTH_FACTOR, "growth_min_deg": GROWTH_MIN_DEG,
            "saturation_fraction": SATURATION_FRACTION}


class VerdictAccumulator:
    """The verdict's figures, updated with each chunk of errors (degrees, reference minus
    angle... as ``tracking.errors`` gives them: angle minus reference) and readings.
    ``stops``: {"elevation": (low, high), "pitch": (low, high)} in rad, where known."""

    def __init__(self, stops=None):
        self.stops = stops or {}
        self.lost_at, self.lost_why = None, None
        self.low = dict.fromkeys(PAPER_ENVELOPE)       # reference minus angle, degrees
        self.high = dict.fromkeys(PAPER_ENVELOPE)
        self.windows = {axis: {} for axis in PAPER_ENVELOPE}   # window -> steady max |e|
        self.stop_rows = 0

    def update(self, t, err, steady, readings):
        """``err``: axis -> angle minus reference (degrees) of the chunk's rows ``t``;
        ``steady``: the steady-state mask; ``readings``: axis -> encoder readings (rad)."""
        if self.lost_at is None:
            self._check_lost(t, err)
        for axis in PAPER_ENVELOPE:
            gap = -err[axis]
            low, high = float(np.min(gap)), float(np.max(gap))
            self.low[axis] = low if self.low[axis] is None else min(self.low[axis], low)
            self.high[axis] = high if self.high[axis] is None else max(self.high[axis], high)
            if steady.any():                   # (t in order: each window's rows adjoin)
                buckets = np.floor(t[steady] / WINDOW_S).astype(np.int64)
                magnitude = np.abs(err[axis][steady])
                first = np.flatnonzero(np.r_[True, buckets[1:] != buckets[:-1]])
                peaks = np.maximum.reduceat(magnitude, first)
                for bucket, peak in zip(buckets[first].tolist(), peaks.tolist()):
                    old = self.windows[axis].get(bucket)
                    self.windows[axis][bucket] = peak if old is None else max(old, peak)
        at_stop = np.zeros(len(t), dtype=bool)
        for axis, (low, high) in self.stops.items():
            reading = readings[axis]
            at_stop |= (reading <= low + STOP_MARGIN) | (reading >= high - STOP_MARGIN)
        self.stop_rows += int(np.count_nonzero(at_stop))

    def _check_lost(self, t, err):
        limits = {"elevation": LOST_ERROR_DEG, "travel": LOST_ERROR_DEG,
                  "pitch": LOST_PITCH_ERROR_DEG}
        first = None
        for axis, limit in limits.items():
            beyond = np.flatnonzero(~(np.abs(err[axis]) <= limit))      # NaN is beyond
            if len(beyond) and (first is None or beyond[0] < first[0]):
                first = (beyond[0], axis, limit)
        if first is not None:
            k, axis, limit = first
            self.lost_at = float(f"{float(t[k]):.12g}")
            self.lost_why = (f"{axis} error {abs(float(err[axis][k])):.1f}° beyond "
                             f"{limit:g}°")

    def result(self, steady_max, saturation_s, duration_s, interval_s):
        """The "tracking" entry of summary.json: verdict, criteria, figures, reasons."""
        growth = {axis: _growth(windows) for axis, windows in self.windows.items()}
        stop_s = self.stop_rows * interval_s if self.stops else None
        saturation = (saturation_s / duration_s if saturation_s is not None and duration_s
                      else None)
        reasons = []
        for axis, (lo, hi) in PAPER_ENVELOPE.items():
            if self.low[axis] is not None and not lo <= self.low[axis] <= self.high[axis] <= hi:
                reasons.append(f"envelope: {axis} error {self.low[axis]:.2f}..."
                               f"{self.high[axis]:.2f}° outside {lo:g}...{hi:g}°")
        for axis in PAPER_ENVELOPE:
            value = steady_max.get(axis)
            if value is not None and not value <= STEADY_LIMIT_DEG:
                reasons.append(f"steady: {axis} steady max {value:.3f}° above "
                               f"{STEADY_LIMIT_DEG:g}°")
            if growth[axis] and growth[axis]["growing"]:
                reasons.append(f"growing: {axis} steady error {growth[axis]['first_deg']:.3f}°"
                               f" -> {growth[axis]['last_deg']:.3f}°")
        if saturation is not None and saturation > SATURATION_FRACTION:
            reasons.append(f"saturation: a motor voltage at its limit {100 * saturation:.1f} %"
                           " of the run")
        if stop_s:
            reasons.append(f"stops: at a mechanical stop for {stop_s:.2f} s")
        if self.lost_at is not None:
            verdict = "lost"
            reasons.insert(0, f"lost at t = {self.lost_at:g} s: {self.lost_why}")
        else:
            verdict = "degraded" if reasons else "ok"
        return {"verdict": verdict, "lost_at_s": self.lost_at, "lost_reason": self.lost_why,
                "reasons": reasons,
                "criteria": CRITERIA,
                "figures": {"envelope_deg": {a: [self.low[a], self.high[a]]
                                             for a in PAPER_ENVELOPE},
                            "steady_max_deg": {a: steady_max.get(a) for a in PAPER_ENVELOPE},
                            "growth": growth, "saturation_fraction": saturation,
                            "stop_time_s": stop_s}}


def _growth(windows):
    """The steady error's first and last window maxima, and whether it grew."""
    if len(windows) < 2:
        return None
    first, last = windows[min(windows)], windows[max(windows)]
    growing = bool(last > GROWTH_FACTOR * first and last > first + GROWTH_MIN_DEG) \
        or not math.isfinite(last)
    return {"first_deg": first, "last_deg": last, "growing": growing}


def format_verdict(tracking):
    """The summary's line: the verdict and, unless ok, why (for a lost loop, when it was
    lost; the other criteria it then fails too are in summary.json)."""
    reasons = tracking["reasons"]
    if tracking["verdict"] == "ok":
        return "  tracking: ok"
    if tracking["verdict"] == "lost":
        more = f"; {len(reasons) - 1} more criteria failed" if len(reasons) > 1 else ""
        return (f"  tracking: LOST at t = {tracking['lost_at_s']:g} s "
                f"({tracking['lost_reason']}{more})")
    return f"  tracking: degraded ({'; '.join(reasons)})"


def lost_warning(tracking):
    """The one warning line of a lost loop, or None."""
    if tracking is None or tracking["verdict"] != "lost":
        return None
    return f"tracking lost at t = {tracking['lost_at_s']:g} s: {tracking['lost_reason']}"


_VERDICT_RANK = {"LOST": 0, "degraded": 1, "ok": 2}


def worse_first_key(row):
    """A campaign row's place when the worst come first (ascending): a run that did not
    complete, then one whose tracking was lost, then degraded, then by travel's
    steady-state error, largest first. ``row``: the row's dict (figures as numbers or
    text; a missing one counts as the worst)."""
    status = row.get("status", "completed")
    figure = row.get("travel_steady_max_deg", 0)
    figure = figure if isinstance(figure, (int, float)) and not math.isnan(figure) \
        else math.inf
    return (status == "completed", _VERDICT_RANK.get(row.get("verdict", "ok"), 0), -figure)
