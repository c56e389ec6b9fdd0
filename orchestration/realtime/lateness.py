"""Why each late period of a paced run was late: the run's own doing or the machine's.

A HIL engineer signing off a rig has to know whether a period that started late is
something the software will do again on the rig (its own work ran past the release) or
something the machine did to it (the kernel woke it late, the CPU was taken from it). The
loop notes, beside each period's lateness, what came before its release (pacing.Pacer's
arrays, filled in stepper.c's pace_point or in Pacer.wait):

- ``arrive``: when the loop came to the period's wait, against its due time. After it
  (> 0), the period was late before it could wait: its own work ran past the release.
- ``woke``: when the loop's sleep returned, against the due time (> 0: the kernel woke
  it after the release; with ``--spin-us`` the sleep aims at the spin's start).
- ``stall``: the longest gap in the spin's clock reads (the CPU taken from the loop).
- ``first``: the period follows a hand-over to Python (a chunk of the compiled loop
  returned, its rows went to the recorders; in the Python loop, every period), and
  ``gil``: how long the loop then waited to run Python again (Python's GIL held by
  another thread of the run; for a loop that is not SCHED_FIFO, the kernel may also
  have run something else then: the wait is counted as the run's own either way).

A late period (later than the deadline threshold) is, in this order:

- ``overrun`` (own): its predecessor's computation alone was longer than the period and
  the deadline threshold;
- ``carried``: it came late because the period before was late and its work reached into
  this one; it takes that one's cause (and is counted under it, ``carried`` noted);
- ``overrun`` (own) too: its predecessor's work ran past this release otherwise;
- ``gil`` (own): it followed a hand-over in which the wait for the GIL alone made it late;
- ``handover`` (own): it followed a hand-over whose Python work ran past the release;
- ``preempted`` (machine): it came late with neither its predecessor's computation nor a
  hand-over before it: the thread was not running between the two;
- ``wake`` (machine): it came in time and slept, and the kernel woke it after the release;
- ``stall`` (machine): it woke in time, and a gap in its spin made it late;
- ``release`` (machine): none of these (late between the end of its wait and the clock
  read that released it).
"""
import numpy as np

OWN = ("overrun", "gil", "handover")
MACHINE = ("preempted", "wake", "stall", "release")
CAUSES = OWN + MACHINE
LISTED = 50               # the summary lists the first late periods of each side


def causes(p, k):
    """(late, cause, carried) for points 1 .. k of a Pacer ``p``: the indices of the late
    points, the index in CAUSES of each one's cause, and whether it was carried from the
    period before. Only the late points are looked at (after the run)."""
    late = np.flatnonzero(p.lateness[1:k + 1] > p.miss_limit) + 1
    cause = np.zeros(len(late), dtype=int)
    carried = np.zeros(len(late), dtype=bool)
    known = {}                                   # point -> cause index, for carrying
    for j, i in enumerate(late):
        code, carry = _cause(p, int(i), known)
        cause[j], carried[j], known[int(i)] = code, carry, code
    return late, cause, carried


def _cause(p, i, known):
    limit = p.miss_limit
    arrive = p.arrive[i]
    if np.isnan(arrive):                         # (a Pacer filled by hand: no notes)
        arrive = -1.0
    if arrive > 0:                               # late before it could wait
        before = p.lateness[i - 1] if i > 1 else 0.0
        ran = np.nan_to_num(p.compute[i - 1]) if i > 1 else 0.0
        reached = before + ran - p.period        # where the work before ended, vs due
        if ran - p.period > limit:               # its computation alone made it late
            return CAUSES.index("overrun"), False
        if i - 1 in known and reached > 0:
            return known[i - 1], True
        if reached > 0:
            return CAUSES.index("overrun"), False
        if p.first[i]:
            gil = np.nan_to_num(p.gil[i])
            return CAUSES.index("gil" if p.lateness[i] - gil <= limit else "handover"), False
        return CAUSES.index("preempted"), False
    if np.nan_to_num(p.woke[i]) > 0:
        return CAUSES.index("wake"), False
    if p.lateness[i] - np.nan_to_num(p.stall[i]) <= limit:
        return CAUSES.index("stall"), False
    return CAUSES.index("release"), False


def late_periods(p, k):
    """The pacing figures' ``late_periods``: the late periods split into the run's
    own and the machine's, each counted by cause with its largest lateness, and the first
    LISTED of each with their times."""
    late, cause, carried = causes(p, k)
    out = {"threshold_ms": p.miss_limit * 1e3}
    for side, names in (("own", OWN), ("machine", MACHINE)):
        mine = np.isin(cause, [CAUSES.index(c) for c in names])
        values = p.lateness[late[mine]]
        out[side] = {
            "count": int(mine.sum()),
            "max_ms": float(values.max() * 1e3) if len(values) else 0.0,
            "by_cause": {c: int(np.count_nonzero(cause[mine] == CAUSES.index(c)))
                         for c in names},
            "listed": [{"time_s": float(i * p.step_size),
                        "lateness_ms": float(p.lateness[i] * 1e3),
                        "cause": CAUSES[c], "carried": bool(m)}
                       for i, c, m in list(zip(late[mine], cause[mine],
                                               carried[mine]))[:LISTED]]}
    return out


def handovers(p, k):
    """The pacing figures' ``handover_ms``: the time from the end of the work before
    a hand-over to Python to the loop's next wait (the Python between: the recorders, the
    GIL), over the run and over its first and last tenth (a cost that grows with the run
    shows there), and the longest wait for the GIL; None where there was none."""
    firsts = np.flatnonzero(p.first[2:k + 1]) + 2
    if not len(firsts):
        return None
    reached = p.lateness[firsts - 1] + np.nan_to_num(p.compute[firsts - 1]) - p.period
    took = (p.arrive[firsts] - reached) * 1e3
    tenth = max(1, len(took) // 10)

    def ms(values, q):
        return float(np.percentile(values, q))

    gil = p.gil[firsts]
    return {"count": len(took), "p50": ms(took, 50), "p99": ms(took, 99),
            "max": ms(took, 100),
            "first_tenth": {"p50": ms(took[:tenth], 50), "max": ms(took[:tenth], 100)},
            "last_tenth": {"p50": ms(took[-tenth:], 50), "max": ms(took[-tenth:], 100)},
            "gil_max": float(np.nanmax(gil) * 1e3) if not np.isnan(gil).all() else None}
