"""The couplings: how values pass between the FMUs at a communication point, and where
the points lie. One class each over one interface (as libcosim's ``algorithm``); the
master asks its coupling and names none.

``ordered`` (the default; OMSimulator's too) propagates in the order of the
direct-feedthrough graph (an edge A -> B where B is fed by an output of A that depends
directly on A's inputs, from the FMUs' ModelStructure: B is fed once that output is final;
an FMU that declares no dependencies depends on all its inputs, FMI 2.0 §2.2.8, FMI 3.0
§2.4.8). So a direct-feedthrough controller sees this step's measurements and the plant
gets this step's voltages. A cycle of such edges is an algebraic loop, solved by
fixed-point iteration at the communication point. Its points are t_k = t_0 + k h.

``jacobi`` is what Ecos does: at t_k every output is read with the inputs set at t_(k-1)
and passed on to the inputs, and then every FMU steps; so each connection out of a
direct-feedthrough output carries one step of delay, and there is no algebraic loop. The
recorders get each output as its FMU gives it at t_k once its inputs at t_k are set (what
Ecos writes), and the points are t_(k+1) = t_k + h, a sum, as Ecos advances its clock (it
differs from t_0 + k h in the last bits, which is enough to move an encoder count a
hundred seconds later): so a run reproduces Ecos's to the digits it prints.

``jacobi-ns`` is the same coupling with libcosim's conventions: its clock counts integer
nanoseconds (t_k = (t_0 + k h in ns) / 1e9, each step h_k = t_(k+1) - t_k) and it records
each output as read, before the point's inputs are set (the value passed on); with them a
run reproduces libcosim's to the last bit. Before t_0 is recorded it makes libcosim's
initial passes too, as many rounds of reading every output and passing it on as there are
components: an output that depends directly on connected inputs is recorded at t_0 with
their values, not their start values. The jacobi couplings run in the Python loop.

In every coupling the last step ends on the stop time the FMUs were told (FMI 2.0's
fmi2SetupExperiment, FMI 3.0's fmi3EnterInitializationMode), never past it: where the last
step's start plus h is not the stop time (t_0 + k h, or a sum of steps, may pass it by an
ulp, and OpenModelica's and MapleSim's FMUs refuse such a step), that step is the stop time
less its start (``last_step``), and the last point is the stop time. A step that already
ends there keeps h. A slower component's last step (multi-rate) likewise.
"""
import math

from ..errors import UsageError
from ..fmi.failures import ComponentError


class AlgebraicLoopError(ComponentError):
    pass


def last_step(t, h, stop):
    """The size of the last step, from t: h where t + h is the stop time, else the stop
    time less t, checked (moved by an ulp until t + step is the stop time, never past it),
    so that no FMU is asked to step past the stop time it was told."""
    if t + h == stop:
        return h
    step = stop - t                   # (exact where t >= stop / 2: Sterbenz)
    for _ in range(4):
        if t + step == stop:
            return step
        step = math.nextafter(step, math.inf if t + step < stop else -math.inf)
    while t + step > stop:
        step = math.nextafter(step, -math.inf)
    return step


class Clock:
    """A run's communication points t_0 .. t_n = stop and the step from each; a
    coupling's own arithmetic in ``time`` and ``span``."""

    def __init__(self, start, h, n, stop):
        self.start, self.h, self.n, self.stop = start, h, n, stop

    def time(self, k, previous):
        """The time of point k (``previous``: point k - 1's)."""
        return self.start + k * self.h

    def span(self, k, j, t):
        """From point k (at t) to point j."""
        return (j - k) * self.h

    def point(self, k, previous):
        """(t_k, the step from it): the last point the stop time, the last step ending
        there (``last_step``)."""
        t = self.stop if k == self.n > 0 else self.time(k, previous)
        step = self.span(k, k + 1, t)
        return t, last_step(t, step, self.stop) if k == self.n - 1 else step

    def own_step(self, k, m, t):
        """A slower component's step from point k (at t): m base steps, to the point
        k + m, the last cut at the stop time."""
        j = min(k + m, self.n)
        own = self.span(k, j, t)
        return last_step(t, own, self.stop) if j == self.n else own


class SumClock(Clock):
    """Ecos's: each point the last one plus h."""

    def time(self, k, previous):
        return self.start if k == 0 else previous + self.h


class NanosecondClock(Clock):
    """libcosim's: integer nanoseconds, each step the difference of two points."""

    def __init__(self, start, h, n, stop):
        super().__init__(start, h, n, stop)
        self.t0_ns, self.h_ns = round(start * 1e9), round(h * 1e9)

    def time(self, k, previous):
        return (self.t0_ns + k * self.h_ns) / 1e9

    def span(self, k, j, t):
        return (self.t0_ns + j * self.h_ns) / 1e9 - t


def _change(new, old):
    """How far an iterate moved: the difference of numbers, any change of a string or a
    Binary value."""
    if isinstance(new, (str, bytes)):
        return 0.0 if new == old else float("inf")
    return abs(new - old)


class Coupling:
    """What a coupling decides: the order values pass in at a point (``wire``: the
    plan), what is read again for the record, its clock, what it does before the first
    point, and whether the compiled loop (stepper.c) carries it."""
    name = None
    clock_class = Clock
    compiled = False          # stepper.c walks the plan as the ordered coupling does

    def __init__(self, loop_tolerance=1e-10, loop_iterations=50):
        self.loop_tolerance, self.loop_iterations = loop_tolerance, loop_iterations

    @property
    def loop(self):
        """(tolerance, iteration cap) of an algebraic loop: the ordered coupling's own, and
        what groups of model-exchange FMUs solve their connections to (fmi.together)."""
        return self.loop_tolerance, self.loop_iterations

    def wire(self, plan, feedthrough, clocked):
        """(plan, feedthrough, reread) for the master, from the system's propagation
        plan and feedthrough (propagation_plan) and its clocked FMUs' names."""
        raise NotImplementedError

    def clock(self, start, h, n, stop):
        return self.clock_class(start, h, n, stop)

    def settle(self, master):
        """Before the first point is propagated: nothing but in jacobi-ns."""


class Ordered(Coupling):
    name = "ordered"
    compiled = True

    def wire(self, plan, feedthrough, clocked):
        for group, is_loop in plan:      # (a cycle of clock connections is one too)
            if is_loop and any(name in clocked for name in group):
                raise UsageError(f"algebraic loop through {', '.join(group)}, with clocks: "
                                 "the master does not iterate a clocked FMU's tick")
        return plan, feedthrough, []

    def solve(self, master, group, values, t):
        """Fixed-point iteration of an algebraic loop at the communication point."""
        for _ in range(self.loop_iterations):
            change = 0.0
            for name in group:
                master.feed(name, values)
                new = master.read(name)
                change = max([change] + [_change(a, b) for a, b in zip(new, values[name])])
                values[name] = new
            if change <= self.loop_tolerance:
                return
        raise AlgebraicLoopError(
            f"algebraic loop through {', '.join(group)} did not converge at t = {t:g} s "
            f"within {self.loop_iterations} iterations (last change {change:.3g})")


class Jacobi(Coupling):
    """Every output as read, passed on, no loop; the feedthrough outputs read again
    after the feed, for the record (as Ecos records)."""
    name = "jacobi"
    clock_class = SumClock

    def wire(self, plan, feedthrough, clocked):
        if clocked:
            raise UsageError(f"{', '.join(clocked)}: FMUs with clocks run in the "
                             f"ordered coupling, not {self.name} (a tick's inputs, "
                             "activation and outputs belong to one point)")
        return ([([name], False) for name in feedthrough], dict.fromkeys(feedthrough, False),
                self._reread(feedthrough))

    def _reread(self, feedthrough):
        return [n for n, through in feedthrough.items() if through]


class JacobiNs(Jacobi):
    """Jacobi on libcosim's clock, recording each output as read, after its initial
    passes."""
    name = "jacobi-ns"
    clock_class = NanosecondClock

    def _reread(self, feedthrough):
        return []

    def settle(self, master):
        """libcosim's initial passes (before the point t_0 is recorded): as many rounds as
        there are components, each reading every output and passing it on, so that an
        output that depends directly on inputs is recorded at t_0 with its connected
        inputs, not with their start values; the last round is the point's own."""
        for _ in range(len(master.components) - 1):
            values = {n: master.read(n) for n in master.components}
            for name in master.components:
                master.feed(name, values)


REGISTRY = {c.name: c for c in (Ordered, Jacobi, JacobiNs)}
COUPLINGS = tuple(REGISTRY)


def _coupling_class(name):
    if name not in REGISTRY:
        raise UsageError(f"coupling '{name}': the master knows {', '.join(COUPLINGS)}")
    return REGISTRY[name]


def checked_coupling(coupling):
    """``coupling`` if it is one the master knows; a UsageError naming them otherwise."""
    _coupling_class(coupling)
    return coupling


def coupling(name, loop_tolerance=1e-10, loop_iterations=50):
    """The coupling of that name (or a Coupling as it is), its algebraic loops solved
    to ``loop_tolerance`` within ``loop_iterations`` (both checked)."""
    if isinstance(name, Coupling):
        return name
    if loop_iterations < 1:
        raise UsageError(f"the loop iteration cap must be at least 1, got {loop_iterations}")
    if not loop_tolerance >= 0:
        raise UsageError(f"the loop tolerance must be >= 0, got {loop_tolerance}")
    return _coupling_class(name)(loop_tolerance, loop_iterations)
