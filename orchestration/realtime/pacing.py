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
import contextlib
import math
import time
from pathlib import Path

import numpy as np

from ..errors import UsageError
from ..fmi.failures import ComponentError
from . import lateness
from .isolation import isolated

SPIN_S = 0.3e-3       # the last part of a wait is spun, not slept
LATE_S = 1e-3         # a point released later than this after its due time is late
MISS_FRACTION = 0.1   # a point later than this part of the period missed its deadline
MISS_POLICIES = ("warn", "abort")
STALL_S = 0.1e-3      # a gap in the spin longer than this: the CPU was taken from the loop
OVERRUNS_LISTED = 50  # the summary names the first overruns, and counts them all
CHUNK_WALL_S = 0.1    # a paced compiled loop returns to Python this often (Ctrl-C, rows)
ARRAYS = {            # a Pacer's arrays, a slot per point: (fill, dtype); lateness.py
    "lateness": (0.0, float), "compute": (np.nan, float), "slowest": (-1, np.intc),
    "slowest_s": (0.0, float),
    "stall": (np.nan, float),     # the compiled loop's spin fills it
    "arrive": (np.nan, float),    # when the loop came to the wait, against the due time
    "woke": (np.nan, float),      # when its sleep returned, against the due time
    "first": (False, bool),       # after a hand-over to Python
    "gil": (np.nan, float),       # and how long it then waited for the GIL
    "python": (np.nan, float),    # and the Python between the chunks, on the Pacer's clock
}


class DeadlineMissed(ComponentError):
    """--deadline-miss abort: a point came later than MISS_FRACTION of the period; the run
    ends there as a failed run (its rows kept)."""


def checked_factor(factor):
    """The real-time factor as a float; a UsageError for one that is not a number > 0."""
    try:
        value = float(factor)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"--real-time must be a number > 0 (1 = wall clock), got {factor}")
    return value


def checked_policy(policy):
    """--deadline-miss's value; a UsageError for another."""
    if policy not in MISS_POLICIES:
        raise UsageError(f"--deadline-miss must be {' or '.join(MISS_POLICIES)}, got {policy}")
    return policy


def rt_budget():
    """The part of each second the kernel lets real-time threads run (sched_rt_runtime_us
    over sched_rt_period_us; 0.95 by default), and the two numbers; None where unknown or
    unlimited."""
    kernel = Path("/proc/sys/kernel")
    try:
        runtime = int((kernel / "sched_rt_runtime_us").read_text())
        period = int((kernel / "sched_rt_period_us").read_text())
    except (OSError, ValueError):
        return None
    return (runtime / period, runtime, period) if runtime >= 0 and period > 0 else None


def _check_throttling(spin, period):
    """A spin that would keep a SCHED_FIFO loop running longer than the kernel lets a
    real-time thread run is bad input: the kernel would stop the loop for the rest of
    every second (50 ms at the default budget), each time a stall of whole periods."""
    budget = rt_budget()
    if budget is None or spin < budget[0] * period:
        return
    raise UsageError(
        f"--spin-us {spin * 1e6:g} spins {min(spin / period, 1):.0%} of the "
        f"{period * 1e3:g} ms period at SCHED_FIFO: the kernel lets a real-time thread run "
        f"{budget[0]:.0%} of each second (sched_rt_runtime_us {budget[1]} of "
        f"sched_rt_period_us {budget[2]}) and stops it for the rest; spin under "
        f"{budget[0] * period * 1e6:g} us")


class Pacer:
    """Holds the points of one run to the wall clock and measures how late they came.
    ``deadline_miss`` "abort" ends the run at the first point later than MISS_FRACTION of
    the period (DeadlineMissed); ``isolation`` (realtime.Isolation options) is what the
    master applies around its loop."""

    def __init__(self, factor, step_size, clock=time.perf_counter, deadline_miss="warn",
                 isolation=None, spin=0.0):
        self.factor = checked_factor(factor)
        self.step_size = step_size
        self.period = step_size / self.factor          # wall seconds between two points
        self.deadline_miss = checked_policy(deadline_miss)
        self.isolation = isolation or {}
        self.spin = spin          # s: the compiled loop spins the last part of each wait
        if spin and self.isolation.get("priority") is not None:
            _check_throttling(spin, self.period)
        self.isolation_report = {}
        self.loop = "python"                           # who paced: "python", "compiled"
        self.chunk_wall = CHUNK_WALL_S   # s: a paced compiled loop's chunk (a live view's less)
        self._clock = clock          # the Python loop's, and the hand-overs' Python
        self._start = None
        self._last_k = 0
        self.names = []
        self.begin(0)

    @contextlib.contextmanager
    def isolated(self):
        """``with pacer.isolated():`` the loop's thread isolated as asked (isolation.py),
        its report kept for the figures."""
        with isolated(**self.isolation) as isolation:
            self.isolation_report = isolation.report
            yield isolation

    @property
    def miss_limit(self):
        return MISS_FRACTION * self.period

    @property
    def last_point(self):
        """The last point released so far (its lateness noted; a live view reads it)."""
        return self._last_k

    def begin(self, n, names=()):
        """A run of points 0 .. n of the components ``names`` (the master's order): its
        arrays, one slot per point, made here once (nothing grows during the run)."""
        self.names = list(names)
        for name, (fill, dtype) in ARRAYS.items():
            setattr(self, name, np.full(n + 1, fill, dtype=dtype))
        self._start, self._last_k, self.missed, self._handed = None, 0, None, None

    def _room(self, k):
        if k >= len(self.lateness):                    # (a Pacer used without begin)
            extra = max(k + 1 - len(self.lateness), len(self.lateness))
            for name, (fill, dtype) in ARRAYS.items():
                setattr(self, name, np.concatenate([getattr(self, name),
                                                    np.full(extra, fill, dtype=dtype)]))

    def wait(self, k):
        """Wait until point t_k is due, then note how late it is released. Point t_0 is
        due when it is reached: it starts the clock the others are due against."""
        clock = self._clock
        self._room(k)
        if k == 0:
            self._start = clock()
            return
        due = self._start + k * self.period
        came = clock()
        self.arrive[k], self.first[k] = came - due, True   # (Python ran before each one)
        remaining = due - came
        if remaining > SPIN_S:
            time.sleep(remaining - SPIN_S)
        self.woke[k] = clock() - due
        while clock() < due:
            pass
        self.reached(k, clock() - due)

    def reached(self, k, lateness):
        """Point k was released ``lateness`` s after its due time (the Python loop)."""
        self.lateness[k] = lateness
        self._last_k = k
        if self.deadline_miss == "abort" and lateness > self.miss_limit:
            self.missed = k
            raise self.missed_error(k)

    def done(self, k, computation, slowest=-1, slowest_s=0.0):
        """Point k's work took ``computation`` s, the doStep of component ``slowest``
        (an index in ``names``) the longest, ``slowest_s``."""
        self.compute[k], self.slowest[k], self.slowest_s[k] = computation, slowest, slowest_s

    def chunk(self, k, pace):
        """The next chunk of the paced compiled loop, from point k: it returns to Python
        before waiting for the point CHUNK_WALL_S of wall time later (pace.until), so
        Ctrl-C is seen within it and the rows reach results.csv as they come, whatever
        --record-every (unpaced, a chunk is 500 rows: 5 s at real time; paced, it ends
        at 500 rows too if that comes first). A live view of the run shortens the chunk
        (``chunk_wall``), so that its rows reach the page more often."""
        pace.until = k + max(1, int(self.chunk_wall / self.period))
        if self._handed is not None and self.first[k]:
            self.python[k] = self._clock() - self._handed

    def pace(self, stepper):
        """A stepper.Pace on this Pacer's arrays, for the compiled loop to fill."""
        import ctypes
        doubles = ctypes.POINTER(ctypes.c_double)
        self.loop = "compiled"
        return stepper.Pace(self.period * 1e9, -1,
                            self.miss_limit if self.deadline_miss == "abort" else 0.0,
                            self.lateness.ctypes.data_as(doubles),
                            self.compute.ctypes.data_as(doubles),
                            self.slowest.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                            self.slowest_s.ctypes.data_as(doubles), -1, self.spin * 1e9,
                            self.stall.ctypes.data_as(doubles),
                            self.arrive.ctypes.data_as(doubles),
                            self.woke.ctypes.data_as(doubles), -1)

    def returned(self, k, pace, done=False):
        """A chunk of the compiled loop returned to Python before point k (its next; not
        ``done``): k follows a hand-over, and the loop waited ``gil`` s to run Python
        again, from the end of point k - 1's work (the C loop's clock: the monotonic one)
        to now: the GIL held by another thread of the run (or, for a loop that is not
        SCHED_FIFO, the kernel running something else). Called first thing after the
        chunk, once a chunk: a constant cost."""
        if done or pace.missed >= 0 or pace.origin_ns < 0 or \
                not 0 < k < len(self.lateness) or np.isnan(self.compute[k - 1]):
            return
        ended = 1e-9 * (pace.origin_ns + (k - 1) * pace.period_ns) \
            + self.lateness[k - 1] + self.compute[k - 1]
        self.first[k] = True
        self.gil[k] = max(0.0, 1e-9 * time.clock_gettime_ns(time.CLOCK_MONOTONIC) - ended)
        self._handed = self._clock()     # chunk() notes the Python since, in ``python``

    def reached_compiled(self, k, pace, done):
        """After a chunk of the compiled loop that stopped at point k (done: the last
        point, or a missed deadline: k was released; else k is the next to come): note
        how far it got, and raise DeadlineMissed if it stopped on a missed deadline."""
        self._last_k = max(self._last_k, k if done or pace.missed >= 0 else k - 1)
        if pace.missed >= 0:
            self.missed = pace.missed
            raise self.missed_error(pace.missed)

    def missed_error(self, k):
        t = k * self.step_size
        return DeadlineMissed(
            f"deadline missed at t = {t:g} s: the period began "
            f"{self.lateness[k] * 1e3:.3g} ms late (more than {MISS_FRACTION:.0%} of the "
            f"{self.period * 1e3:g} ms period; --deadline-miss abort)")

    def achieved_factor(self):
        """Simulated time over the wall time it took (None before the first step)."""
        k = self._last_k
        wall = k * self.period + self.lateness[k] if k else 0.0
        return k * self.step_size / wall if k and wall > 0 else None

    def figures(self):
        """summary.json's pacing figures: the old ones (steps late by
        more than LATE_S, largest, mean) and the deadline figures."""
        k = self._last_k
        late = self.lateness[1:k + 1]
        steps = len(late)
        achieved = self.achieved_factor()
        compute = self.compute[:k + 1]
        done = ~np.isnan(compute)
        over = np.flatnonzero(done & (np.nan_to_num(compute) > self.period))

        def ms(values, q):
            return float(np.percentile(values, q) * 1e3) if len(values) else 0.0

        return {"factor": self.factor,
                "achieved_factor": achieved,
                "steps": steps,
                "steps_late": int(np.count_nonzero(late > LATE_S)),
                "late_threshold_ms": LATE_S * 1e3,
                "max_lateness_ms": float(late.max() * 1e3) if steps else 0.0,
                "mean_lateness_ms": float(late.mean() * 1e3) if steps else 0.0,
                "loop": self.loop,
                "period_ms": self.period * 1e3,
                "lateness_ms": {"p50": ms(late, 50), "p99": ms(late, 99),
                                "p99.9": ms(late, 99.9), "max": ms(late, 100)},
                "computation_ms": {"p50": ms(compute[done], 50),
                                   "p99": ms(compute[done], 99),
                                   "max": ms(compute[done], 100)},
                "deadline_threshold_ms": self.miss_limit * 1e3,
                "periods_late": int(np.count_nonzero(late > self.miss_limit)),
                "deadline_miss": self.deadline_miss,
                "overrun_count": len(over),
                "overruns": [self._overrun(i) for i in over[:OVERRUNS_LISTED]],
                "machine_stalls": self._stalls(k),
                "late_periods": lateness.late_periods(self, k),
                "handover_ms": lateness.handovers(self, k),
                "isolation": self.isolation_report}

    def _stalls(self, k):
        """What the spin of the compiled loop saw of the machine (None where nothing
        spun): the longest gap between two of its clock reads in a period's wait (the CPU
        given to an interrupt, another task or, in a virtual machine, the host), the waits
        with a gap over STALL_S, and the late periods whose gap alone made them late (the
        lateness would have been within the deadline without it): those are the
        machine's, not the run's."""
        stall = self.stall[1:k + 1]
        spun = ~np.isnan(stall)
        if not spun.any():
            return None
        late = self.lateness[1:k + 1]
        gaps = np.where(spun, stall, 0.0)
        theirs = (late > self.miss_limit) & (late - gaps <= self.miss_limit)
        return {"largest_ms": float(gaps.max() * 1e3),
                "over_threshold": int(np.count_nonzero(gaps > STALL_S)),
                "threshold_ms": STALL_S * 1e3,
                "periods_late_by_stall": int(np.count_nonzero(theirs)),
                "periods_late": int(np.count_nonzero(late > self.miss_limit))}

    def _overrun(self, k):
        i = int(self.slowest[k])
        return {"time_s": k * self.step_size, "computation_ms": float(self.compute[k] * 1e3),
                "slowest": self.names[i] if 0 <= i < len(self.names) else None,
                "slowest_ms": float(self.slowest_s[k] * 1e3)}

    def shortfall(self):
        """One line saying the run did not keep up, or None if it did: it fell behind when
        its achieved factor is below 99 % of the one asked, or when a point came a whole
        step period (h / factor) or more late. Shorter hiccups (the scheduler preempting
        the process for a few ms, after which the next points catch up) are only counted
        in the figures."""
        achieved = self.achieved_factor()
        figures = self.figures()
        largest = figures["max_lateness_ms"] / 1e3
        behind = achieved is not None and achieved < 0.99 * self.factor
        if not (behind or largest >= self.period):
            return None
        return (f"real time x{self.factor:g} not kept: {figures['steps_late']} of "
                f"{figures['steps']} steps late (by more than {LATE_S * 1e3:g} ms), largest "
                f"{largest * 1e3:.1f} ms; achieved x{achieved:.3g}")

    def warnings(self):
        """The lines a paced run warns with: the shortfall, and the overruns."""
        lines = [self.shortfall()]
        figures = self.figures()
        if figures["overrun_count"]:
            first = figures["overruns"][0]
            lines.append(f"{figures['overrun_count']} overrun(s): a step's computation "
                         f"longer than the {self.period * 1e3:g} ms period, the first at "
                         f"t = {first['time_s']:g} s ({first['computation_ms']:.3g} ms, "
                         f"longest doStep: {first['slowest']})")
        return [line for line in lines if line]
