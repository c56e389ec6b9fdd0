"""The two loops that walk a run's communication points: the Python loop (every coupling,
clocks, multi-rate, the reference) and the compiled one (stepper.c: the ordered coupling
where it gives the same results by construction, stepper.applicable). Each keeps
``reached``, (point, last recorded time), current, so that a failed or interrupted run is
reported where it stopped whichever loop ran it.
"""
import time as _time

from . import stepper
from .couplings import last_step
from ..fmi.failures import SimulationEnded


class Interrupted(Exception):
    """The caller's ``interrupted()`` said stop (Ctrl-C): the run ends where it is."""


def record_rows(recorder, rows):
    """Give a recorder a block of rows (a 2-D array): at once where it can take them."""
    take = getattr(recorder, "record_rows", None)
    if take is not None:
        take(rows)
    else:
        for row in rows.tolist():
            recorder.record(row)


class Loop:
    """One run's walk over the points 0..n of a wired master, from ``start`` to ``stop``."""
    name = None                 # Master.loop_used

    def __init__(self, master, start, n, stop):
        self.master, self.start, self.n, self.stop = master, start, n, stop
        self.h = master.step_size
        self.reached = (0, None)

    def run(self, recorders, record_every, progress, interrupted, pacer):
        """Every point to the end (or to where an FMU ended the run): (steps, last
        recorded time); a failure raised as the FMU's call raised it."""
        raise NotImplementedError

    @staticmethod
    def chosen(master, pacer):
        """The loop for this wired master: the compiled one where it applies (and, for a
        paced run, paces), else the Python loop."""
        if master.compiled and stepper.applicable(master) and \
                (pacer is None or stepper.pacing() is not None):
            return StepperLoop
        return PythonLoop


class PythonLoop(Loop):
    name = "python"

    def run(self, recorders, record_every, progress, interrupted, pacer):
        m, n, stop_time = self.master, self.n, self.stop
        comps = list(m.components.values())
        clock = _time.perf_counter
        points = m.coupling.clock(self.start, self.h, n, stop_time)
        timing, stopped = m.timing, m._stopped
        k, last, t = 0, None, self.start
        try:
            while True:
                t, step = points.point(k, t)
                if stopped and not all(e.reached for e in stopped.values()):
                    k -= 1          # (an FMU ended the run inside the step to this point:
                    break           # neither the step nor the point is the run's)
                if m.watch is not None:
                    m.watch.k = k
                if pacer is not None:
                    pacer.wait(k)
                a = clock()
                if k == 0:
                    m.coupling.settle(m)
                values = m._propagate(t, k)
                b = clock()
                m._clocks.count()
                if k % record_every == 0 or k == n or stopped:
                    row = m._row(t, values)
                    for r in recorders:
                        r.record(row)
                    last = t
                c = clock()
                timing["get/set"] += b - a
                timing["recording"] += c - b
                if k == n or stopped:
                    if pacer is not None:
                        pacer.done(k, c - a)
                    break
                due = m.rates.due(comps, k, t, step, points)
                if pacer is None:
                    for comp, own in due:
                        m._do_step(comp, t, own)
                else:
                    self._paced_steps(due, t, k, pacer, a)
                timing["doStep"] += clock() - c
                k += 1
                if progress:
                    progress(k, n)
                if interrupted and interrupted():
                    raise Interrupted
            return k, last
        finally:
            self.reached = (k, last)

    def _paced_steps(self, due, t, k, pacer, released):
        """The doSteps of a paced point, each timed: the pacer learns the point's
        computation time and its slowest component."""
        m, clock = self.master, _time.perf_counter
        longest, slowest, s0 = -1.0, -1, clock()
        for comp, own in due:
            i = m._index[comp.name]
            m._do_step(comp, t, own)
            s1 = clock()
            if s1 - s0 > longest:
                longest, slowest = s1 - s0, i
            s0 = s1
        pacer.done(k, s0 - released, slowest, longest)


class StepperLoop(Loop):
    """The loop in C (stepper.c), chunk by chunk: the same calls in the same order; the
    rows of each chunk go to the recorders, a failed call is raised as the Python loop
    raises it; a ``pacer``'s points are waited for in C (its arrays filled there), a
    missed deadline raised after the chunk's rows are recorded; an FMU that ends the
    simulation ends the run here as in the Python loop (``_ended``)."""
    name = "compiled"

    def run(self, recorders, record_every, progress, interrupted, pacer):
        m, start_time, h, n, stop_time = self.master, self.start, self.h, self.n, self.stop
        last_h = last_step(start_time + (n - 1) * h, h, stop_time)   # (the ordered grid)
        loop = stepper.CompiledLoop(m)
        pace = pacer.pace(stepper) if pacer is not None else None
        for r in recorders if pace is not None else ():
            getattr(r, "prepare_rows", lambda: None)()   # (nothing started between periods)
        clock = _time.perf_counter
        k, last = 0, None
        while True:
            if pacer is not None:
                pacer.chunk(k, pace)          # (its wall time: CHUNK_WALL_S)
            outcome, rows = loop.run(start_time, h, k, n, record_every, pace, stepper.CHUNK_ROWS,
                                     stop_time, last_h)
            if pacer is not None:            # first: how long the GIL took to come back
                pacer.returned(outcome.k, pace, outcome.done)
            a = clock()
            if len(rows):
                for r in recorders:
                    record_rows(r, rows)
                last = float(rows[-1, 0])
            m.timing["recording"] += clock() - a + outcome.seconds[2]
            m.timing["doStep"] += outcome.seconds[0]
            m.timing["get/set"] += outcome.seconds[1]
            k = outcome.k
            self.reached = (k, last)
            if pacer is not None:
                pacer.reached_compiled(k, pace, outcome.done)
            if outcome.component >= 0:
                component = m.components[loop.names[outcome.component]]
                t = component.time = start_time + k * h
                step = last_h if k == n - 1 else h
                try:
                    if outcome.call == stepper.CALL_END:
                        component.ended(t, reached=outcome.last_time, step_end=t + step)
                    if outcome.call == stepper.CALL_STEP:
                        component.ending(t, step, outcome.status)
                    component.check_status(stepper.call_name(component, outcome.call),
                                           outcome.status)
                except SimulationEnded as end:
                    m._stopped[component.name] = end
                    return self._ended(outcome.component, k, last_h, recorders, last)
            if progress:
                progress(k, n)
            if outcome.done:
                return k, last
            if interrupted and interrupted():
                raise Interrupted

    def _ended(self, index, k, last_h, recorders, last):
        """The compiled loop stopped at point k on the doStep of the component ``index``,
        which ended the simulation: the components after it step (as the C loop would
        have), then the point k + 1 is propagated and recorded here if every FMU that
        ended got to it. Returns (steps, last recorded time)."""
        m, h, n = self.master, self.h, self.n
        t = self.start + k * h
        for comp in list(m.components.values())[index + 1:]:
            m._do_step(comp, t, last_h if k == n - 1 else h)
        if not all(end.reached for end in m._stopped.values()):
            return k, last
        k += 1
        t = self.stop if k == n else self.start + k * h
        row = m._row(t, m._propagate(t, k))
        for r in recorders:
            record_rows(r, stepper.np.array([row], dtype=float))
        return k, t
