"""A paced run's late periods, each attributed to the run's own work or to the machine
(simulation/lateness.py), and the run's own work between chunks, which must cost the
same after many periods as at the start (a test rig runs for hours)."""
import sys
import time

import numpy as np
import pytest

from heli_cosim.realtime import pacing
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import CsvRecorder, MemoryRecorder
from heli_cosim.helicopter.loop_recorder import LoopRecorder
from heli_cosim.helicopter.runner import make_system


def noted_pacer(**arrays):
    """A Pacer of 1 ms deadlines (x1, 10 ms periods) whose arrays for points 1 .. 8 are
    ``arrays`` (the rest: on time, in time, nothing spun)."""
    pacer = pacing.Pacer(1, 0.01)
    pacer.begin(8)
    pacer._last_k = 8
    pacer.compute[:] = 0.03e-3
    pacer.arrive[:] = -9e-3
    pacer.woke[:] = -0.4e-3
    for name, values in arrays.items():
        getattr(pacer, name)[1:] = values
    return pacer


def test_each_late_period_is_the_runs_own_or_the_machines_with_its_cause():
    """Point 1 came 3 ms late to its wait after a hand-over (Python's work): the run's own;
    2 came in time and its sleep woke 1.6 ms after the release: the machine's; 3 after a
    hand-over whose wait for the GIL (2.5 ms) alone made it late: the run's own; 4 after
    a computation (3's) 1.5 ms longer than the period: the run's own (an overrun); 5 woke in
    time, its spin lost the CPU for 1.8 ms: the machine's; 6 came late because 5's
    lateness reached into it: carried, the machine's; 7 came late with nothing of the
    run before it: the thread was preempted, the machine's. 8 is on time."""
    ms = 1e-3
    pacer = noted_pacer(
        lateness=[3 * ms, 1.6 * ms, 2.6 * ms, 2 * ms, 1.8 * ms, 1.5 * ms, 1.2 * ms, 0.0],
        arrive=[3 * ms, -9 * ms, 2.6 * ms, 2 * ms, -9 * ms, 1.5 * ms, 1.2 * ms, -9 * ms],
        woke=[3 * ms, 1.6 * ms, 2.6 * ms, 2 * ms, -0.5 * ms, 1.5 * ms, 1.2 * ms, -0.5 * ms],
        stall=[0.0, 0.0, 0.0, 0.0, 1.8 * ms, 0.0, 0.0, 0.0],
        first=[True, False, True, False, False, False, False, False],
        gil=[0.1 * ms, np.nan, 2.5 * ms, np.nan, np.nan, np.nan, np.nan, np.nan])
    pacer.compute[3] = 11.5 * ms           # point 3's work alone ran 1.5 ms into point 4
    pacer.compute[5] = 9.0 * ms            # 5 released 1.8 ms late + 9 ms: 0.8 ms into 6
    found = pacer.figures()["late_periods"]
    own, machine = found["own"], found["machine"]
    assert own["count"] == 3 and machine["count"] == 4
    assert own["by_cause"] == {"overrun": 1, "gil": 1, "handover": 1}
    assert machine["by_cause"] == {"preempted": 1, "wake": 1, "stall": 2, "release": 0}
    assert own["max_ms"] == pytest.approx(3.0) and machine["max_ms"] == pytest.approx(1.8)
    assert [e["time_s"] for e in own["listed"]] == pytest.approx([0.01, 0.03, 0.04])
    assert [e["cause"] for e in own["listed"]] == ["handover", "gil", "overrun"]
    assert [(e["cause"], e["carried"]) for e in machine["listed"]] == [
        ("wake", False), ("stall", False), ("stall", True), ("preempted", False)]


def test_the_python_loop_notes_what_came_before_each_release():
    """The Python loop's wait notes when it came and when its sleep returned (a clock of
    the test's own): a period whose Python before it ran past its release is the run's own
    (a hand-over: in the Python loop each period is one), one whose sleep returned late is
    the machine's."""
    now = [0.0]

    def clock():
        now[0] += 1e-5                                   # each read takes 10 us
        return now[0]

    def sleep(seconds):
        now[0] += seconds + (3e-3 if k == 5 else 0.0)   # point 5's sleep: 3 ms too long
    pacer = pacing.Pacer(1, 0.01, clock=clock)
    real_sleep, pacing.time.sleep = pacing.time.sleep, sleep
    try:
        pacer.wait(0)
        for k in range(1, 9):
            now[0] += 0.02e-3 + (12e-3 if k == 3 else 0.0)   # 12 ms of Python before 3
            pacer.wait(k)
            pacer.done(k, 0.02e-3)
    finally:
        pacing.time.sleep = real_sleep
    found = pacer.figures()["late_periods"]
    assert [(e["time_s"], e["cause"]) for e in found["own"]["listed"]] == [
        (pytest.approx(0.03), "handover")]
    assert [(e["time_s"], e["cause"]) for e in found["machine"]["listed"]] == [
        (pytest.approx(0.05), "wake")]


class CountingProfile:
    """Counts the Python and C calls the loop's thread makes between two of the compiled
    loop's chunks (sys.setprofile: it only sees Python, never the C loop itself)."""

    def __init__(self):
        self.calls = 0

    def __call__(self, frame, event, arg):
        if event in ("call", "c_call"):
            self.calls += 1


def test_the_work_between_chunks_does_not_grow_with_the_periods_flown(tmp_path):
    """A paced compiled run of 60 000 periods (the mission at x200, 600 s, so it flies in
    3 s) with the command line's recorders (results.csv, the summary and figure series):
    the Python between two chunks, measured on the Pacer's clock (the test's own: the loop
    thread's CPU time, so another process on the machine does not count) and counted in
    calls, is no larger over the last 30 chunks than over the first 30."""
    system = make_system("square", native=True)
    pacer = pacing.Pacer(200, 0.01, clock=time.thread_time)
    recorders = [CsvRecorder(tmp_path / "results.csv"),
                 LoopRecorder("square", rows=60001)]
    profile = CountingProfile()
    counts = []
    returned, chunk = pacer.returned, pacer.chunk

    def counted_returned(k, pace, done=False):
        returned(k, pace, done)
        profile.calls = 0

    def counted_chunk(k, pace):
        counts.append(profile.calls)
        chunk(k, pace)
    pacer.returned, pacer.chunk = counted_returned, counted_chunk
    sys.setprofile(profile)
    try:
        assert Master(system).run(600, recorders, pacer=pacer).completed
    finally:
        sys.setprofile(None)
    firsts = np.flatnonzero(pacer.first[2:]) + 2
    took = pacer.python[firsts]
    assert len(took) >= 100 and not np.isnan(took).any()
    early, late = took[:30], took[-30:]
    assert np.median(late) <= 1.5 * np.median(early) + 20e-6
    assert late.max() <= 1.5 * early.max() + 0.5e-3
    calls = np.array(counts[1:])          # (the first chunk: nothing handed over yet)
    assert calls[-30:].max() <= 1.25 * calls[:30].max()     # (the mission's phases: a few
    assert calls[-30:].sum() <= 1.25 * calls[:30].sum()     # branches more or less)
    handover = pacer.figures()["handover_ms"]
    assert handover["count"] == len(firsts)
    assert handover["last_tenth"]["p50"] <= 2 * handover["first_tenth"]["p50"] + 0.05


def test_a_paced_compiled_chunk_is_as_long_in_time_whatever_the_rows_recorded():
    """With --record-every 1000 a chunk of rows would span 1000 periods (10 s at real
    time: Ctrl-C unseen and the rows not written for that long); the paced compiled loop
    hands over to Python every CHUNK_WALL_S of wall time instead, and the rows are the
    unpaced ones."""
    system = make_system("hover", native=True)
    pacer = pacing.Pacer(10, 0.01)
    memory, fast = MemoryRecorder(), MemoryRecorder()
    master = Master(system)
    assert master.run(25, [memory], record_every=1000, pacer=pacer).completed
    assert master.loop_used == "compiled"
    firsts = np.flatnonzero(pacer.first)
    assert len(firsts) >= 20
    assert np.diff(firsts).max() * pacer.period <= pacing.CHUNK_WALL_S + 1e-9
    assert Master(system).run(25, [fast], record_every=1000).completed
    assert memory.rows == fast.rows and len(fast.rows) == 4     # t = 0, 10, 20, 25 s
