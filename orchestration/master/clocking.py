"""When the FMUs' input clocks tick, and what of a clocked FMU is read and set at a tick.

The master is the importer of FMI 3.0 §2.2.9: time-based input clocks tick on the
communication grid (a periodic clock at t_start + shift + i interval; a changing clock
when the interval it gave at its last tick is over; a countdown clock when the FMU has
given an interval in an event), a triggered input clock when an output clock connected to
it ticks (clock connections), in the same communication point. A tick off the grid is
refused naming the clock (the master would have to cut a step; it does not). docs/clocks.md.
"""
import math
from dataclasses import dataclass, field

from ..errors import HeliCosimError
from ..fmi.failures import SimulationEnded
from ..fmi import clocks as fmi_clocks
from ..fmi.clocks import CHANGED, NOT_YET_KNOWN
from ..fmi.values import kind as kind_of
from .stepper import CALL_GET, CALL_SET


def whole_steps(span, step):
    """How many steps of ``step`` make ``span`` (a positive whole number, to the last
    bits of the quotient), or None if it is none: a clock's interval, a component's own
    communication step."""
    m = span / step if span > 0 and math.isfinite(span) else 0.0
    if round(m) < 1 or abs(m - round(m)) > 1e-9 * max(1.0, m):
        return None
    return int(round(m))


class ClockError(HeliCosimError, ValueError):
    """A clock the master cannot carry out (a tick off the grid, an interval it refuses,
    a clock connection FMI does not allow); names the clock."""


@dataclass
class _Timed:
    """One time-based input clock's next tick (a communication point), and its period in
    points for a periodic one."""
    clock: object
    next: int = None            # point index, None: not scheduled
    first: int = None
    every: int = None           # periodic: the interval in points


@dataclass
class Schedule:
    """The ticks of every input clock of the system at the points t_k = t_0 + k h."""
    start: float
    step: float
    points: int                  # n: the last point
    links: dict                  # (component, output clock) -> [(component, input clock)]
    timed: dict = field(default_factory=dict)     # component -> [_Timed]
    # the user's ticks of triggered input clocks (--tick): component -> {point: [clocks]}
    given: dict = field(default_factory=dict)

    def give(self, component, times):
        """Ticks the user gives triggered input clocks ({clock name: [t]}, --tick)."""
        by_name = {c.name: c for c in component.clocks}
        for name, ticks in times.items():
            clock = by_name.get(name)
            if clock is None or clock.causality != "input":
                raise ClockError(f"{component.name}.{name}: no input clock of that name "
                                 f"(its input clocks: {', '.join(c.name for c in component.clocks if c.causality == 'input') or 'none'})")
            if clock.variability != "triggered":
                raise ClockError(f"{component.name}.{name}: is a {clock.variability} clock, "
                                 "which ticks on its own; only a triggered clock takes ticks")
            for t in ticks:
                k = self.point(component.name, clock, float(t))
                if 0 <= k <= self.points:
                    self.given.setdefault(component.name, {}).setdefault(k, []).append(clock)

    def point(self, component, clock, t):
        """The index of the point at time t, or a ClockError if t is off the grid."""
        k = (t - self.start) / self.step
        near = round(k)
        if not math.isfinite(k) or abs(k - near) > 1e-9 * max(1.0, abs(k)):
            raise ClockError(
                f"{component}.{clock.name}: ticks at t = {t:.12g} s, between the "
                f"communication points of the step {self.step:g} s; choose a step that "
                "divides its interval (and shift)")
        return near

    def initialise(self, component):
        """In initialisation mode: each time-based input clock's interval and shift, from
        the model description or the FMU (fmi3GetIntervalDecimal, fmi3GetShiftDecimal),
        and its first tick."""
        timed = []
        for clock in component.clocks:
            if clock.causality != "input" or not clock.time_based:
                continue
            entry = _Timed(clock)
            if clock.periodic:
                interval = component.clock_intervals.get(clock.name, clock.interval)
                shift = clock.shift
                if interval is None:
                    (interval,), _ = component.intervals([clock])
                    (shift,) = component.shifts([clock])
                if not (interval > 0 and math.isfinite(interval)):
                    raise ClockError(f"{component.name}.{clock.name}: the FMU gives the "
                                     f"interval {interval!r} s for a periodic clock")
                first = self.point(component.name, clock, self.start + shift)
                every = whole_steps(interval, self.step)
                if every is None:
                    raise ClockError(
                        f"{component.name}.{clock.name}: its interval {interval:g} s is no "
                        f"whole number of communication steps of {self.step:g} s; choose a "
                        "step that divides it")
                entry.first, entry.every, entry.next = first, every, first
            else:                           # changing, countdown: asked of the FMU
                (interval,), (qualifier,) = component.intervals([clock])
                if qualifier != NOT_YET_KNOWN and (
                        qualifier == CHANGED or clock.variability == "changing"):
                    entry.next = self._after(component, clock, self.start, interval)
            timed.append(entry)
        self.timed[component.name] = timed

    def _after(self, component, clock, t, interval):
        if not (interval >= 0 and math.isfinite(interval)):
            raise ClockError(f"{component.name}.{clock.name}: the FMU gives the interval "
                             f"{interval!r} s")
        return self.point(component.name, clock, t + interval)

    def due(self, component, k):
        """The component's input clocks ticking at point k: time-based ones, and triggered
        ones the user gave this point (--tick)."""
        return [e.clock for e in self.timed.get(component, ()) if e.next == k] + \
            self.given.get(component, {}).get(k, [])

    def ticked(self, component, clocks, k, t):
        """After the clocks ticked at point k (time t): the next ticks of periodic and
        changing clocks, the countdown clocks the FMU has now given an interval; returns
        the clocks that tick again at this instant (a countdown of 0 s)."""
        now = []
        for e in self.timed.get(component.name, ()):
            clock = e.clock
            if clock.periodic:
                if e.next == k:
                    e.next += e.every
            elif clock.variability == "changing":
                if clock in clocks:
                    (interval,), _ = component.intervals([clock])
                    e.next = self._after(component, clock, t, interval)
            else:                                               # countdown
                if clock in clocks and e.next == k:
                    e.next = None
                (interval,), (qualifier,) = component.intervals([clock])
                if qualifier == CHANGED:
                    e.next = self._after(component, clock, t, interval)
                    if e.next == k and clock not in clocks:
                        now.append(clock)
        return now

    def driven(self, component, output_clocks):
        """(component, input clock name) pairs the ticking output clocks drive."""
        return [target for clock in output_clocks
                for target in self.links.get((component, clock.name), ())]


def _before_first_tick(var, n):
    kind = kind_of(var)
    zero = {"Real": 0.0, "Float32": 0.0, "Boolean": False, "String": "",
            "Binary": b""}.get(kind, 0)
    start = getattr(var, "start", None)
    if start is None or n > 1:
        return [zero] * n
    try:
        return [type(zero)(start) if kind not in ("Boolean", "Binary") else zero]
    except (TypeError, ValueError):
        return [zero]


class ClockedIO:
    """Reads and sets a clocked FMU's connectors: unclocked ones at every point, clocked
    ones only while one of their clocks is active (FMI 3.0 §2.2.9.4); what was last read
    is held between the ticks."""

    def __init__(self, component, outputs, inputs, raw_writer, writer):
        self.c = component
        # before its first tick a clocked output is its start value, else its type's zero
        self.values = [v for o in outputs for v in _before_first_tick(component.variable(o),
                                                                      component.size(o))]
        self._readers = self._groups(outputs, component.reader)
        names = list(dict.fromkeys(i[0] for i in inputs))
        index = {}
        for position, (name, _, _) in enumerate(inputs):
            index.setdefault(name, []).append(position)
        self._writers = []
        for clocks, group in self._by_clocks(names):
            positions = [p for name in group for p in index[name]]
            self._writers.append((clocks, positions, raw_writer(group),
                                  writer(group) if not clocks else None))

    def _by_clocks(self, names):
        groups = {}
        for name in names:
            groups.setdefault(frozenset(fmi_clocks.clocks_of(self.c.variable(name))),
                              []).append(name)
        return list(groups.items())

    def _groups(self, outputs, make):
        start, slices = 0, {}
        for name in outputs:
            n = self.c.size(name)
            slices[name] = (start, start + n)
            start += n
        readers = []
        for clocks, group in self._by_clocks(outputs):
            spans = [slices[name] for name in group]
            readers.append((clocks, spans, make(group)))
        return readers

    def read(self, active):
        """The outputs now: the unclocked ones read, the clocked ones read where one of
        their clocks is in ``active`` (names), else held."""
        for clocks, spans, read in self._readers:
            if clocks and not clocks & active:
                continue
            got, at = read(), 0
            for a, b in spans:
                self.values[a:b] = got[at:at + b - a]
                at += b - a
        return list(self.values)

    def write(self, inputs, active, in_event_mode):
        """Set the inputs (values by position in the master's flat list): the unclocked
        ones always, the clocked ones where a clock of theirs is active."""
        for clocks, positions, raw, outside in self._writers:
            if clocks and not clocks & active:
                continue
            values = [inputs[p] for p in positions]
            (raw if in_event_mode or outside is None else outside)(values)


class Clocked:
    """A run's clocked FMUs, as the master asks them: each one's connectors (ClockedIO,
    ``io``), its ticks at a point (``tick``), the clocks ticking at this point (``now``)
    and how often each ticked (``counts``, "component.clock" -> ticks)."""

    def __init__(self, schedule, components, outputs, inputs):
        self.schedule = schedule
        self.io = {c.name: ClockedIO(c, outputs[c.name], inputs[c.name], c.raw_writer,
                                     c.writer)
                   for c in components.values() if c.has_clocks}
        self.columns = [(c.name, clock.name) for c in components.values()
                        for clock in c.clocks]
        self.counts = {f"{n}.{clock}": 0 for n, clock in self.columns}
        self.now = set()                    # (component, clock name) ticking at this point

    def count(self):
        for tick in self.now:
            self.counts["%s.%s" % tick] += 1

    def row(self):
        """A row's tick columns: 1 where the clock ticks at this point."""
        return [1 if tick in self.now else 0 for tick in self.columns]

    def _feed(self, master, name, values, active, in_event_mode):
        """Set a clocked FMU's inputs: its unclocked ones, and those of ``active`` clocks."""
        inputs = master._inputs_from(name, values)
        if inputs:
            self.io[name].write(inputs, active, in_event_mode)

    def tick(self, master, name, values, t, k, driven, triggered):
        """A clocked FMU at point k: its input clocks that tick (time-based ones due,
        triggered ones driven by output clocks) activated with its inputs set, its outputs
        read while they are active, its output clocks passed on along the clock
        connections, countdowns of 0 s at once; then the event ended (FMI 3.0 §2.2.9,
        §4.2: event mode; §5: model partitions). No tick: only unclocked connectors."""
        c, io = master.components[name], self.io[name]
        if name in master._stopped:               # (it ended the simulation)
            values[name] = io.read(frozenset())
            return
        by_name = {clock.name: clock for clock in c.clocks}
        active = self.schedule.due(name, k) + [by_name[n] for n in driven]
        active = list(dict.fromkeys(active))
        if not active and not c.in_event_mode and not c.pending_event:
            self._feed(master, name, values, frozenset(), False)
            values[name] = io.read(frozenset())
            return
        if c.pending_event:
            c.enter_event_mode()                  # (the FMU's own event, from doStep)
        while active:
            names = frozenset(clock.name for clock in active)
            master._mark(name, CALL_SET)
            c.activate(active, t, lambda: self._feed(master, name, values, names, True))
            master._mark(name, CALL_GET)
            values[name] = io.read(names)
            self.now.update((name, n) for n in names)
            for clock in c.ticking_outputs():
                self.now.add((name, clock.name))
                for target, input_clock in self.schedule.driven(name, [clock]):
                    triggered.setdefault(target, []).append(input_clock)
            active = self.schedule.ticked(c, active, k, t)
        if not self.now & {(name, n) for n in by_name}:
            self.schedule.ticked(c, [], k, t)     # (countdowns asked in every event)
            self._feed(master, name, values, frozenset(), c.in_event_mode)
            values[name] = io.read(frozenset())
        try:
            c.end_event(t)  # (what its clocks drive comes later in the plan: _wire)
        except SimulationEnded as end:            # (fmi3UpdateDiscreteStates: this point
            master._stopped[name] = end           # is its last, recorded)
