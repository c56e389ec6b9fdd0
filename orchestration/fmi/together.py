"""Model-exchange FMUs solved together: one CVODE over the continuous states of all of
them, the connections between them solved at every evaluation of the right-hand side.

A model-exchange FMU integrated alone (``exchange.ExchangeComponent``) holds its inputs
over the communication step: two such FMUs coupled tightly (two halves of one mechanism)
then see each other one step late, and the result moves with the step. Solved together,
as OMSimulator solves a strongly coupled system (an SSD system with its
``oms:VariableStepSolver``) and as fmpy integrates one model-exchange FMU, they are one
ODE: x = (x_1, ..., x_n), and at each evaluation of x' = f(t, x) every member gets the
time and its states, the connections between members carry their values in the order of
the direct-feedthrough graph (a member whose inputs an output of another depends on comes
after it; a cycle of such connections, an algebraic loop, is iterated to a fixed point
within the master's loop tolerance and refused if it does not converge), and every member
gives its derivatives. Root finding runs over all members' event indicators; the time
events are the earliest of the members' next event times; a step event of any member
(completedIntegratorStep) stops the integration too. At an event every member enters
event mode, the connections are solved and the discrete states updated until no member
needs a further update, then CVODE restarts.

Towards the rest of the system the group is one co-simulation block stepped at the
communication step: its inputs from outside the group are held over the step (a change
at a point is an event of the whole group there). The members stay components of the
system under their own names (their outputs recorded, their inputs fed by the master);
``GroupMember.do_step`` steps the whole group once per communication point, the inputs
that come from inside the group are the group's to set, not the master's.

``Together`` is what a run asks for (``--solve-together NAME,NAME``, an SSD system's
``oms:VariableStepSolver``); ``bind`` makes the members of a system's components.
"""
import ctypes
import graphlib
import math
from dataclasses import dataclass

from .component import EVENT_ITERATIONS, Component
from .failures import ComponentError
from .exchange import RELATIVE_TOLERANCE, ExchangeComponent, _HeldInputs, _same, counted
from .standards import ERROR
from .values import size

INTEGRATOR = "CVODE (SUNDIALS, via fmpy): BDF, dense linear solver"
_DOUBLE = ctypes.sizeof(ctypes.c_double)


@dataclass(frozen=True)
class Together:
    """Components to solve together, and what asked for it. ``relative_tolerance`` and
    ``max_step`` (s) are the asker's (an SSD's VariableStepSolver), None: the members'
    DefaultExperiment tolerance (the smallest), else 1e-6; no limit on the step."""
    names: tuple
    asked_by: str = "--solve-together"
    relative_tolerance: float = None
    max_step: float = None


def _at(pointer, offset):
    """The C array ``pointer`` from element ``offset`` on (a member's part of x)."""
    address = ctypes.addressof(pointer.contents) + offset * _DOUBLE
    return ctypes.cast(address, ctypes.POINTER(ctypes.c_double))


def _reported(callback):
    """A CVODE callback that keeps our failure and returns -1 (CVODE stops) for it."""
    def reporting(self, *args):
        try:
            return callback(self, *args)
        except Exception as error:
            self.failure = self.failure or error
            return -1
    return reporting


def _solver_class():
    """fmpy's CVodeSolver, whose callbacks report a failure of ours to CVODE (a negative
    return: it stops) instead of letting ctypes print it and go on; the failure is kept
    for the step to raise. Made on first use (SUNDIALS only where it is used)."""
    from fmpy.sundials import CVodeSolver

    class Solver(CVodeSolver):
        failure = None
        f = _reported(CVodeSolver.f)
        g = _reported(CVodeSolver.g)
    return Solver


class GroupMember(ExchangeComponent):
    """A model-exchange FMU of a group: its life is its own (instantiated, initialised,
    closed as any), its integration the group's."""

    def __init__(self, name, path, model_description, group):
        super().__init__(name, path, model_description)
        self.group = group

    def exit_initialization(self):
        Component.exit_initialization(self)
        self.group.initialised(self)

    def reset(self):
        self.group.forget()
        super().reset()

    def close(self):
        self.group.forget()
        super().close()

    def writer(self, names):
        return self.group.writer(self, names)

    def do_step(self, t, h):
        self.group.step(self, t, h)

    def integration(self):
        return self.group.integration(self)


class SolvedTogether:
    """The group's integrator (see the module's docstring)."""

    def __init__(self, together, connections, loop_tolerance=1e-10, loop_iterations=50):
        self.names = list(together.names)
        self.asked_by = together.asked_by
        self.max_step = together.max_step
        self.requested_tolerance = together.relative_tolerance
        self.loop_tolerance, self.loop_iterations = loop_tolerance, loop_iterations
        inside = set(self.names)
        self.links = [c for c in connections if c.source in inside and c.target in inside]
        self.members = []
        self.events = dict.fromkeys(("time", "state", "step", "input"), 0)
        self.forget()

    def forget(self):
        """No integrator (after a reset or close): the next initialisation makes one."""
        self._solver, self._ready, self._stepped = None, set(), None
        self._next_event = math.inf

    # -- set-up ---------------------------------------------------------------------------
    def adopt(self, members):
        """The group's members, in the system's order; the order the connections are
        solved in (the direct-feedthrough graph's), or a loop to iterate."""
        self.members = [members[n] for n in self.names]
        by_name = {m.name: m for m in self.members}
        deps = {m.name: m.output_dependencies() for m in self.members}
        graph = graphlib.TopologicalSorter({n: set() for n in self.names})
        for c in self.links:
            if deps[c.source].get(c.output):
                graph.add(c.target, c.source)
        try:
            order = list(graph.static_order())
            self.loop = False
        except graphlib.CycleError:
            order, self.loop = list(self.names), True
        self.order = [(by_name[n], [c for c in self.links if c.target == n]) for n in order]
        self.order = [(m, links) for m, links in self.order if links]
        self.states = [int(m.md.numberOfContinuousStates or 0) for m in self.members]
        self.indicators = [int(m.md.numberOfEventIndicators or 0) for m in self.members]
        tolerances = [m.relative_tolerance for m in self.members
                      if m.md.defaultExperiment and m.md.defaultExperiment.tolerance]
        self.relative_tolerance = self.requested_tolerance or \
            (min(tolerances) if tolerances else RELATIVE_TOLERANCE)

    def _wire(self):
        """Readers of the sources, writers of the targets (the FMUs are instantiated)."""
        by_name = {m.name: m for m in self.members}
        self._flows = [(by_name[c.source].reader([c.output]), Component.writer(member, [c.input]),
                        c.transformation) for member, links in self.order for c in links]
        self._last = [None] * len(self._flows)

    def initialised(self, member):
        """A member left initialisation mode (it is in event mode, FMI 2.0 §3.2.1, FMI
        3.0 §3.2.2); after the last one: the connections solved, the event iteration of
        all, continuous-time mode, and the integrator made."""
        self._ready.add(member.name)
        if len(self._ready) < len(self.members):
            return
        t = self.members[0]._start
        self.events = dict.fromkeys(self.events, 0)
        self._wire()
        for m in self.members:
            m.in_event_mode = True
        self._settle(t)
        self._continuous()
        self._solver = _solver_class()(
            nx=sum(self.states), nz=sum(self.indicators), get_x=self._get("get_x"),
            set_x=self._set_x, get_dx=self._get("get_dx"), get_z=self._get_z,
            get_nominals=self._get("get_nominals"), set_time=self._set_time,
            input=_HeldInputs(), startTime=t, relativeTolerance=self.relative_tolerance,
            maxStep=self.max_step or math.inf, maxNumSteps=100_000)

    # -- the right-hand side ----------------------------------------------------------------
    def solve(self):
        """The connections between the members, in dependency order; an algebraic loop
        iterated to its fixed point as far as the arithmetic goes (until no value moves,
        or the change stops shrinking once within the loop tolerance), refused if not
        within the loop tolerance after the iterations allowed. Not merely to the loop
        tolerance: the right-hand side would then carry the iteration's remainder, a
        noise of about that size that depends on where the iteration started, and CVODE's
        difference-quotient Jacobian, over increments far smaller, is garbage (measured
        on two members in a loop of gain 0.25: 1.6e-2 off the exact solution at a
        relative tolerance of 1e-6 when stopped at 1e-10, 1e-5 iterated to the bit;
        tests/fmi/test_solved_together_ours.py)."""
        change = previous = math.inf
        for _ in range(self.loop_iterations if self.loop else 1):
            previous, change = change, 0.0
            for i, (read, write, transformation) in enumerate(self._flows):
                new = read()
                if transformation is not None:
                    new = [transformation.apply(v) for v in new]
                write(new)
                if self.loop:
                    old = self._last[i]
                    change = max([change] + ([abs(a - b) for a, b in zip(new, old)]
                                             if old is not None else [math.inf]))
                    self._last[i] = new
            if not self.loop or change == 0.0 or previous <= change <= self.loop_tolerance:
                return
        if change <= self.loop_tolerance:
            return
        raise ComponentError(f"{', '.join(self.names)} (solved together): the algebraic "
                             f"loop of their connections did not converge within "
                             f"{self.loop_iterations} iterations (last change {change:.3g})")

    def _parts(self, counts):
        offset = 0
        for member, n in zip(self.members, counts):
            if n:
                yield member, offset, n
            offset += n

    def _get(self, what):
        calls = {"get_x": lambda m: m._fmu.getContinuousStates,
                 "get_nominals": lambda m: m._fmu.getNominalsOfContinuousStates,
                 "get_dx": lambda m: m._fmu.getContinuousStateDerivatives
                 if m.standard.version == 3 else m._fmu.getDerivatives}
        parts = [(m, offset, n, calls[what](m)) for m, offset, n in self._parts(self.states)]

        def get(pointer, _):
            if what == "get_dx":
                self.solve()              # (the states are set: the inputs follow them)
            for member, offset, n, call in parts:
                member._call(what, call, _at(pointer, offset), n)
        return get

    def _set_x(self, pointer, _):
        for member, offset, n in self._parts(self.states):
            member._call("setContinuousStates", member._fmu.setContinuousStates,
                         _at(pointer, offset), n)

    def _get_z(self, pointer, _):
        self.solve()
        for member, offset, n in self._parts(self.indicators):
            member._call("getEventIndicators", member._fmu.getEventIndicators,
                         _at(pointer, offset), n)

    def _set_time(self, t):
        for m in self.members:
            m._call("setTime", m._fmu.setTime, t)

    # -- events -----------------------------------------------------------------------------
    def _settle(self, t):
        """The event iteration of all members together (FMI 2.0 §3.2.2, FMI 3.0 §3.2.3):
        the connections solved, each member's discrete states updated, until none needs
        a further update; the earliest next time event kept."""
        for _ in range(EVENT_ITERATIONS):
            self.solve()
            needed, when = False, math.inf
            for m in self.members:
                what = m.standard.update_discrete_states
                more, terminate, _, _, defined, at = m._call(what, getattr(m._fmu, what))
                if terminate:
                    m.ended(t, what)
                needed = needed or more
                when = min(when, at) if defined else when
            if not needed:
                self._next_event = when
                return
        raise ComponentError(f"{', '.join(self.names)} (solved together): still needing a "
                             f"discrete update after {EVENT_ITERATIONS} rounds at t = {t:g} s")

    def _continuous(self):
        for m in self.members:
            m._call("enterContinuousTimeMode", m._fmu.enterContinuousTimeMode)
            m.in_event_mode = False
        self.solve()

    def _event(self, t, change=None):
        """Event mode in every member at t (``change`` sets values there), the event
        iteration, continuous-time mode, the integrator restarted at t."""
        for m in self.members:
            m._call("enterEventMode", m._fmu.enterEventMode)
            m.in_event_mode = True
        if change is not None:
            change()
        self._settle(t)
        self._continuous()
        self._solver.reset(t)

    # -- the master's side ------------------------------------------------------------------
    def writer(self, member, names):
        """The master's writer of a member's connected inputs: those fed from inside the
        group are the group's (dropped here); the others are held over the step, and a
        change is an event of the whole group."""
        inside = {c.input for c in self.links if c.target == member.name}
        keep, position = [], 0
        for name in names:
            n = size(member.variable(name))
            if name not in inside:
                keep.extend(range(position, position + n))
            position += n
        outside = [n for n in names if n not in inside]
        write = Component.writer(member, outside) if outside else None
        last = [None]

        def held(inputs):
            if write is None:
                return
            inputs = [inputs[i] for i in keep]
            if inputs == last[0]:
                return
            last[0] = inputs
            self.events["input"] += 1
            t = member.time if member.time is not None else member._start
            self._event(t, lambda: write(inputs))
        return held

    def step(self, member, t, h):
        """The group's step from t to t + h, once per communication point (the first
        member the master steps there); the others' the same step."""
        if self._stepped != (t, h):
            if self._stepped is not None and not _same(sum(self._stepped), t):
                raise ComponentError(f"{member.name}: the members of {', '.join(self.names)} "
                                     "are solved together, so they step together (one "
                                     "communication step)")
            self._integrate(t, t + h)
            self._stepped = (t, h)
        member.time = t + h

    def _integrate(self, t, end):
        now = t
        for m in self.members:
            m.time = t
        while now < end and not _same(now, end):
            target = end
            if self._next_event < target and not _same(self._next_event, target):
                target = self._next_event
            self._solver.failure = None
            try:
                state_event, _, now = self._solver.step(now, target)
            except Exception as error:            # CVODE's failure, or one of ours in it
                failure = self._solver.failure
                for m in self.members:
                    m.time, m.status = now, max(m.status, ERROR)
                if isinstance(failure, ComponentError):
                    raise failure from None
                raise ComponentError(f"{', '.join(self.names)} (solved together): the "
                                     f"integration failed at t = {now:g} s: "
                                     f"{failure or error}") from None
            for m in self.members:
                m.time = now
            self._set_time(now)
            self.solve()
            step_event = [m.completed_step(now) for m in self.members]  # (every one)
            if counted(self.events, _same(now, self._next_event), state_event,
                       any(step_event)):
                self._event(now)
        for m in self.members:
            m.time = end

    def integration(self, member):
        """What the run's summary says of a member: the group's integrator and events."""
        return {"interface": "model exchange", "solved_together": list(self.names),
                "asked_by": self.asked_by,
                "integrator": f"{INTEGRATOR}, one over the states of {', '.join(self.names)}",
                "relative_tolerance": self.relative_tolerance,
                "absolute_tolerance": "each state's nominal value x the relative tolerance",
                "max_step": self.max_step,
                "continuous_states": sum(self.states),
                "event_indicators": sum(self.indicators),
                "connections_solved": len(self.links), "algebraic_loop": self.loop,
                "events": dict(self.events)}


def bind(components, groups, connections, loop_tolerance=1e-10, loop_iterations=50):
    """Make the components of every group (``Together``) its members (GroupMember, in
    place of their ExchangeComponent); returns the groups' integrators."""
    solved = []
    for together in groups:          # (all checked first: a refusal leaves none half bound)
        for name in together.names:
            c = components[name]
            if c.interface != "model exchange":
                raise ComponentError(f"{name}: solved together ({together.asked_by}) needs "
                                     f"its model-exchange interface; it runs {c.interface}")
            if c.has_clocks:
                raise ComponentError(f"{name}: an FMU with clocks is not solved together "
                                     f"({together.asked_by})")
    for together in groups:
        group = SolvedTogether(together, connections, loop_tolerance, loop_iterations)
        for name in together.names:
            c = components[name]
            if not isinstance(c, GroupMember):
                components[name] = GroupMember(c.name, c.path, c.md, group)
            else:
                components[name].group = group
        group.adopt(components)
        solved.append(group)
    return solved
