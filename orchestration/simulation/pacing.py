"""Real-time pacing of a run: each communication point waits for its wall-clock time.

Hardware- or operator-in-the-loop sessions need the 10 ms loop to run at the rig's pace,
not as fast as the machine can. Point t_k = t_0 + k h is released at
start + k h / factor (factor 1: the wall clock, 10: ten times faster), where start is the
moment point t_0 was reached. The wait sleeps until SPIN_S before the due time and spins
on the monotonic clock for the rest: time.sleep overshoots by ~0.1 ms (up to ~1.5 ms on
this shared 2-core machine), the spin brings a point that is not held up by the run
itself to within a few µs of its due time.

Pacing only waits: the same calls on the same values, so the trajectory equals an unpaced
run's bit for bit (tested). A point released more than LATE_S after its due time is late;
a run that cannot keep up (``shortfall``: below 99 % of the factor, or a whole step late)
is reported in one line and goes on.
"""
import math
import time

from ..errors import UsageError

SPIN_S = 0.3e-3       # the last part of a wait is spun, not slept
LATE_S = 1e-3         # a point released later than this after its due time is late


def checked_factor(factor):
    """The real-time factor as a float; a UsageError for one that is not a number > 0."""
    try:
        value = float(factor)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"--real-time must be a number > 0 (1 = wall clock), got {factor}")
    return value


class Pacer:
    """Holds the points of one run to the wall clock and measures how late they came."""

    def __init__(self, factor, step_size, clock=time.perf_counter):
        self.factor = checked_factor(factor)
        self.step_size = step_size
        self._clock = clock
        self._start = None
        self._released = None       # when the last paced point was released
        self._last_k = 0
        self.steps = 0              # paced points t_1 .. t_k
        self.steps_late = 0
        self.max_lateness_s = 0.0
        self._lateness_sum = 0.0

    def wait(self, k):
        """Wait until point t_k is due, then note how late it is released. Point t_0 is
        due when it is reached: it starts the clock the others are due against."""
        clock = self._clock
        if k == 0:
            self._start = self._released = clock()
            return
        due = self._start + k * self.step_size / self.factor
        remaining = due - clock()
        if remaining > SPIN_S:
            time.sleep(remaining - SPIN_S)
        while clock() < due:
            pass
        self._released = clock()
        lateness = self._released - due
        self._last_k = k
        self.steps += 1
        self._lateness_sum += lateness
        self.max_lateness_s = max(self.max_lateness_s, lateness)
        if lateness > LATE_S:
            self.steps_late += 1

    def achieved_factor(self):
        """Simulated time over the wall time it took (None before the first step)."""
        wall = (self._released or 0.0) - (self._start or 0.0)
        return self._last_k * self.step_size / wall if self._last_k and wall > 0 else None

    def figures(self):
        """The pacing figures of summary.json's ``real_time``."""
        achieved = self.achieved_factor()
        return {"factor": self.factor,
                "achieved_factor": achieved,
                "steps": self.steps,
                "steps_late": self.steps_late,
                "late_threshold_ms": LATE_S * 1e3,
                "max_lateness_ms": self.max_lateness_s * 1e3,
                "mean_lateness_ms": (self._lateness_sum / self.steps * 1e3
                                     if self.steps else 0.0)}

    def shortfall(self):
        """One line saying the run did not keep up, or None if it did: it fell behind when
        its achieved factor is below 99 % of the one asked, or when a point came a whole
        step period (h / factor) or more late. Shorter hiccups (the scheduler preempting
        the process for a few ms, after which the next points catch up) are only counted
        in the figures."""
        achieved = self.achieved_factor()
        behind = achieved is not None and achieved < 0.99 * self.factor
        if not (behind or self.max_lateness_s >= self.step_size / self.factor):
            return None
        return (f"real time x{self.factor:g} not kept: {self.steps_late} of {self.steps} "
                f"steps late (by more than {LATE_S * 1e3:g} ms), largest "
                f"{self.max_lateness_s * 1e3:.1f} ms; achieved x{achieved:.3g}")
