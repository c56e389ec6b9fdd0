"""The master algorithm: fixed-step co-simulation of a System on fmpy, of FMI 2.0 and
FMI 3.0 co-simulation FMUs alike (mixed; what differs is in ``standards``).

Step semantics, at each communication point t_k = k h:

1. every component's outputs are read;
2. values are propagated along the connections in the order of the direct-feedthrough
   graph (an edge A -> B where B is fed by an output of A that depends directly on A's
   inputs, from the FMUs' ModelStructure: B is fed once that output is final; an FMU
   that declares no dependencies depends on all its inputs, FMI 2.0 §2.2.8, FMI 3.0
   §2.4.8). So a direct-feedthrough controller sees this step's
   measurements and the plant gets this step's voltages. A cycle of such edges is an
   algebraic loop, solved by fixed-point iteration at the communication point;
3. the recorders get the consistent values at t_k;
4. every FMU is stepped from t_k to t_k + h.

That is the ``ordered`` coupling (the default; OMSimulator's too), at the points
t_k = t_0 + k h. ``jacobi`` coupling is what Ecos does: at t_k every output is read with
the inputs set at t_(k-1) and passed on to the inputs, and then every FMU steps; so each
connection out of a direct-feedthrough output carries one step of delay, and there is no
algebraic loop. The recorders get each output as its FMU gives it at t_k once its inputs
at t_k are set (what Ecos writes), and the points are t_(k+1) = t_k + h, a sum, as
Ecos advances its clock (it differs from t_0 + k h in the last bits, which is enough to
move an encoder count a hundred seconds later): so a run reproduces Ecos's to the digits
it prints. ``jacobi-ns`` is the same coupling with libcosim's conventions: its clock
counts integer nanoseconds (t_k = (t_0 + k h in ns) / 1e9, each step h_k = t_(k+1) - t_k)
and it records each output as read, before the point's inputs are set (the value passed
on); with them a run reproduces libcosim's to the last bit. Before t_0 is recorded it
makes libcosim's initial passes too, as many rounds of reading every output and passing
it on as there are components: an output that depends directly on connected inputs is
recorded at t_0 with their values, not their start values. The jacobi couplings run in
the Python loop.

In every coupling the last step ends on the stop time the FMUs were told (FMI 2.0's
fmi2SetupExperiment, FMI 3.0's fmi3EnterInitializationMode), never past it: where the
last step's start plus h is not the stop time (t_0 + k h, or a sum of steps, may pass it
by an ulp, and OpenModelica's and MapleSim's FMUs refuse such a step), that step is the
stop time less its start (``last_step``), and the last point is the stop time. A step
that already ends there keeps h. A slower component's last step (multi-rate) likewise.

An FMU may end the run itself (FMI 2.0: fmi2Discard from doStep with fmi2Terminated
true; FMI 3.0: terminateSimulation): the point's other FMUs still step, the point the
FMU reached is recorded (the next one, where it completed its step; none, where it
stopped inside it: the run ends at the last recorded point), and the run is completed,
its RunResult saying who ended it and when. That FMU is neither fed nor stepped again.
"""
import contextlib
import math
import time as _time
from dataclasses import dataclass

from . import clocking, stepper
from ..building.runnable import prepare
from ..errors import UsageError
from ..fmi.failures import ComponentError, IgnoredValueError, SimulationEnded
from ..fmi.instances import make_component
from ..fmi.together import bind
from ..fmi.values import element_names, size
from .interrupt import is_interruption
from .selection import Rows, Selection


class AlgebraicLoopError(ComponentError):
    pass


COUPLINGS = ("ordered", "jacobi", "jacobi-ns")


def checked_coupling(coupling):
    """``coupling`` if it is one the master knows; a UsageError naming them otherwise."""
    if coupling not in COUPLINGS:
        raise UsageError(f"coupling '{coupling}': the master knows {', '.join(COUPLINGS)}")
    return coupling


class _Interrupted(Exception):
    """The caller's ``interrupted()`` said stop (Ctrl-C): the run ends where it is."""


def record_rows(recorder, rows):
    """Give a recorder a block of rows (a 2-D array): at once where it can take them."""
    take = getattr(recorder, "record_rows", None)
    if take is not None:
        take(rows)
    else:
        for row in rows.tolist():
            recorder.record(row)


@dataclass
class RunResult:
    completed: bool
    stop_time: float
    last_time: float        # last communication point recorded
    steps: int
    error: str = ""
    fatal: bool = False     # an FMU returned fmi2Fatal: none of its FMU may be used again
    interrupted: bool = False   # stopped by the user (Ctrl-C), not by a failure
    ended: object = None        # a SimulationEnded: an FMU ended the (completed) run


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


def _strongly_connected(nodes, edges):
    """Tarjan's algorithm; components come out in topological order of the graph."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            out.append(group)

    for v in nodes:
        if v not in index:
            visit(v)
    return out[::-1]


def propagation_plan(components, connections):
    """The order in which values are propagated at a communication point: a list of
    (group of component names, is an algebraic loop), and per component whether any of its
    outputs depends directly on its inputs. Needs only the model descriptions."""
    deps = {name: c.output_dependencies() for name, c in components.items()}
    feedthrough = {name: any(d.values()) for name, d in deps.items()}
    edges = {name: set() for name in components}
    for conn in connections:
        # the target is fed after the source, if that output moves with the source's inputs,
        # or is a clock's or clocked (known only once the source's clocks ticked at the point)
        var = components[conn.source].variable(conn.output)
        if deps[conn.source].get(conn.output) or var.type == "Clock" or \
                getattr(var, "clocks", None):
            edges[conn.source].add(conn.target)
    plan = [(g, len(g) > 1 or g[0] in edges[g[0]])
            for g in _strongly_connected(list(components), edges)]
    return plan, feedthrough


def _positions(component, outputs):
    """Output name -> the position of its first value in the component's flat outputs."""
    positions, position = {}, 0
    for name in outputs:
        positions[name] = position
        position += size(component.variable(name))
    return positions


def _change(new, old):
    """How far an iterate moved: the difference of numbers, any change of a string or a
    Binary value."""
    if isinstance(new, (str, bytes)):
        return 0.0 if new == old else float("inf")
    return abs(new - old)


class Master:
    """Steps a System. With ``keep_instances`` the FMU instances outlive a run: the next
    run resets them (fmi2Reset) instead of loading them again, for campaigns of many runs
    of one system; call ``close`` at the end. After a failed run they are freed."""

    def __init__(self, system, step_size=0.01, loop_tolerance=1e-10, loop_iterations=50,
                 keep_instances=False, compiled=True, coupling="ordered", watch=None,
                 allow_ignored_values=False, component_steps=None, record=None):
        if not step_size > 0:
            raise UsageError(f"step size must be positive, got {step_size}")
        if loop_iterations < 1:
            raise UsageError(f"the loop iteration cap must be at least 1, got {loop_iterations}")
        if not loop_tolerance >= 0:
            raise UsageError(f"the loop tolerance must be >= 0, got {loop_tolerance}")
        self.system = system
        self.coupling = checked_coupling(coupling)
        # stepper.Watch, kept current (point, component, call) where another process
        # must know what was under way if this one dies (campaigns.isolation)
        self.watch = watch
        self.step_size = step_size
        self.loop_tolerance = loop_tolerance
        self.loop_iterations = loop_iterations
        self.keep_instances = keep_instances
        # a value set that the FMU does not hold: refused (False) or only reported
        self.allow_ignored_values = allow_ignored_values
        self.values_set = {}            # after the start: what was set and read back
        self.compiled = compiled        # the compiled hot path where it applies (stepper)
        self.loop_used = None           # "compiled" or "python", after a run
        self.components = {}
        self.timing = {"doStep": 0.0, "get/set": 0.0, "recording": 0.0, "total": 0.0}
        self.integration = {}           # after a run: each model-exchange FMU's integrator
        # multi-rate: component -> its communication step, a whole multiple of step_size
        # (held between its steps: neither fed nor read); the system's, then these
        self.component_steps = dict(component_steps or {})
        self.clock_ticks = {}           # after a run: "component.clock" -> its ticks
        # what is recorded (selection.py: --record's patterns; None: the outputs)
        self.selection = record if isinstance(record, Selection) else Selection(record)
        self._stopped = {}              # in a run: component -> its SimulationEnded

    # -- set-up -----------------------------------------------------------------------
    def _open(self, start_time, stop_time):
        descriptions = self.system.check()
        paths = {name: run.path for name, run in prepare(self.system).items()}
        reuse = (self.components and all(c.reusable for c in self.components.values())
                 and {n: c.path for n, c in self.components.items()} == paths
                 and all(c.interface == self.system.interface(n)
                         for n, c in self.components.items()))
        if not reuse:
            self.close()
            for name, path in paths.items():
                self.components[name] = make_component(name, path, descriptions[name],
                                                       self.system.implementation(name))
        # model-exchange FMUs solved together (fmi.together): members of one integrator
        bind(self.components, self.system.together, self.system.connections,
             self.loop_tolerance, self.loop_iterations)
        for name, c in self.components.items():
            if reuse:
                c.reset()
            else:
                c.instantiate()
            c.start(start_time, stop_time, self.system.parameters.get(name, {}))
        self._schedule = clocking.Schedule(start_time, self.step_size, self._points,
                                           self._clock_links())
        for c in self.components.values():
            if c.clocks:
                self._schedule.initialise(c)        # (intervals asked in initialisation)
                self._schedule.give(c, self.system.ticks.get(c.name, {}))
        for c in self.components.values():
            c.exit_initialization()
        self._check_held()
        self._wire()

    def _clock_links(self):
        """(component, output clock) -> the (component, input clock) it drives."""
        links = {}
        for conn in self.system.connections:
            var = self.components[conn.source].variables.get(conn.output)
            if var is not None and var.type == "Clock":
                links.setdefault((conn.source, conn.output), []).append(
                    (conn.target, conn.input))
        return links

    def _rates(self):
        """component -> how many base steps its communication step is (1: every point)."""
        steps = {**self.system.step_sizes, **self.component_steps}
        rates = {}
        for name in self.components:
            H = steps.get(name)
            if H is None:
                rates[name] = 1
                continue
            m = clocking.whole_steps(H, self.step_size)
            if m is None:
                raise UsageError(f"{name}: its communication step {H:g} s is no whole "
                                 f"multiple of the base step {self.step_size:g} s")
            if m > 1 and self.components[name].has_clocks:
                raise UsageError(f"{name}: an FMU with clocks steps at the base step "
                                 f"(its clocks give its rate), not {H:g} s")
            rates[name] = m
        return rates

    def _check_held(self):
        """Every value set at the start read back (held.lost): one the FMU does not hold
        is an IgnoredValueError before any step, or, with ``allow_ignored_values``, in
        ``values_set`` for the summary."""
        ignored = [i for c in self.components.values() for i in c.ignored()]
        self.values_set = {
            "count": sum(len(c.set_values) for c in self.components.values()),
            "read_back": "after initialisation",
            "set_again_in_initialization_mode": [f"{c.name}.{v}" for c in
                                                 self.components.values()
                                                 for v in c.set_again],
            "ignored": [i.as_dict() for i in ignored]}
        if ignored and not self.allow_ignored_values:
            raise IgnoredValueError(ignored)

    def _wire(self):
        """Readers, writers and the flat positions of every value: a component's outputs
        are read as one flat list, an array's elements in its place (row-major), and a
        connection of arrays feeds its input element by element."""
        comps = list(self.components.values())
        self._outputs = {c.name: [n for n in c.names("output")
                                  if c.variable(n).type != "Clock"] for c in comps}
        self._read = {c.name: c.reader(self._outputs[c.name]) for c in comps}
        self._position = {c.name: _positions(c, self._outputs[c.name]) for c in comps}
        self._inputs = {c.name: [] for c in comps}      # (input, source, position) a value
        self._changes = {c.name: [] for c in comps}     # the connections' transformations
        for conn in self.system.connections:
            if conn.output not in self._position[conn.source]:
                continue                                # (a clock connection: clocking)
            start = self._position[conn.source][conn.output]
            for i in range(size(self.components[conn.target].variable(conn.input))):
                self._inputs[conn.target].append((conn.input, conn.source, start + i))
                self._changes[conn.target].append(conn.transformation)
        self._write = {c.name: c.writer(list(dict.fromkeys(i[0] for i in self._inputs[c.name])))
                       for c in comps}
        self._clocked = {c.name: clocking.ClockedIO(c, self._outputs[c.name],
                                                    self._inputs[c.name], c.raw_writer,
                                                    c.writer)
                         for c in comps if c.has_clocks}
        self._rate = self._rates()
        self._held = {}                      # multi-rate: outputs of the last own point
        self._plan, self._feedthrough = propagation_plan(self.components,
                                                         self.system.connections)
        self._reread = []                   # jacobi: re-read for the record only
        if self.coupling != "ordered":       # every output as read, no loop
            if self.coupling == "jacobi":    # (re-read after the feed, as Ecos records)
                self._reread = [n for n, through in self._feedthrough.items() if through]
            if self._clocked:
                raise UsageError(f"{', '.join(self._clocked)}: FMUs with clocks run in the "
                                 f"ordered coupling, not {self.coupling} (a tick's inputs, "
                                 "activation and outputs belong to one point)")
            self._plan = [([name], False) for name in self.components]
            self._feedthrough = dict.fromkeys(self.components, False)
        for group, is_loop in self._plan:      # (a cycle of clock connections is one too)
            if is_loop and any(name in self._clocked for name in group):
                raise UsageError(f"algebraic loop through {', '.join(group)}, with clocks: "
                                 "the master does not iterate a clocked FMU's tick")
        self._tick_columns = [(c.name, clock.name) for c in comps for clock in c.clocks]
        self.clock_ticks = {f"{n}.{clock}": 0 for n, clock in self._tick_columns}
        self._ticks = set()                  # (component, clock name) ticking at this point
        self._rows = Rows(self.selection, self.components, self._outputs)
        self.columns = ["time"] + [f"{name}.{element}" for name, c in self.components.items()
                                   for o in self._rows.recorded[name]
                                   for element in element_names(c.variable(o))] + \
            [f"{name}.{clock}" for name, clock in self._tick_columns]
        self._index = {name: i for i, name in enumerate(self.components)}

    def _picked(self, name, outputs):
        """A component's recorded values at this point (selection.Rows: --record)."""
        if name in self._rows.read:
            self._mark(name, stepper.CALL_GET)
        return self._rows.values(name, outputs)

    def close(self):
        for c in self.components.values():
            c.close()
        self.components = {}

    # -- one communication point ------------------------------------------------------
    def _mark(self, name, call):
        if self.watch is not None:
            self.watch.component, self.watch.call = self._index[name], call

    def _inputs_from(self, name, values):
        """A component's inputs from its sources' current outputs, changed on the way
        where a connection says so (one value an element, as the writers take them)."""
        inputs = [values[source][pos] for _, source, pos in self._inputs[name]]
        if any(self._changes[name]):
            inputs = [v if change is None else change.apply(v)
                      for v, change in zip(inputs, self._changes[name])]
        return inputs

    def _feed(self, name, values):
        """Set a component's inputs from its sources' current outputs (not of one that
        ended the simulation: after fmi2Discard only its getters may be called)."""
        if name in self._stopped:
            return
        self._mark(name, stepper.CALL_SET)
        inputs = self._inputs_from(name, values)
        if inputs:
            self._write[name](inputs)

    def _own(self, name, k):
        """Whether point k is one of the component's own (multi-rate: its step's start)."""
        return k % self._rate[name] == 0

    def _propagate(self, t, k=0):
        comps = self.components
        for c in comps.values():
            c.time = t
        values = {}
        for n in comps:
            if n in self._clocked:
                values[n] = self._clocked[n].read(frozenset())
            elif not self._own(n, k):
                values[n] = self._held[n]          # (held between its own points)
            else:
                self._mark(n, stepper.CALL_GET)
                values[n] = self._read[n]()
        self._ticks = set()
        triggered = {}                             # component -> input clocks driven now
        for group, is_loop in self._plan:
            if is_loop:
                self._solve_loop(group, values, t)
                continue
            name = group[0]
            if name in self._clocked:
                self._tick(name, values, t, k, triggered.pop(name, []), triggered)
                continue
            if not self._own(name, k):
                continue
            self._feed(name, values)
            if self._feedthrough[name]:
                self._mark(name, stepper.CALL_GET)
                values[name] = self._read[name]()
        for name in self._reread:
            if self._own(name, k):
                values[name] = self._read[name]()
        for name in comps:
            if self._rate[name] > 1 and self._own(name, k):
                self._held[name] = values[name]
        return values

    def _tick(self, name, values, t, k, driven, triggered):
        """A clocked FMU at point k: its input clocks that tick (time-based ones due,
        triggered ones driven by output clocks) activated with its inputs set, its outputs
        read while they are active, its output clocks passed on along the clock
        connections, countdowns of 0 s at once; then the event ended (FMI 3.0 §2.2.9,
        §4.2: event mode; §5: model partitions). No tick: only unclocked connectors."""
        c, io = self.components[name], self._clocked[name]
        if name in self._stopped:                 # (it ended the simulation)
            values[name] = io.read(frozenset())
            return
        by_name = {clock.name: clock for clock in c.clocks}
        active = self._schedule.due(name, k) + [by_name[n] for n in driven]
        active = list(dict.fromkeys(active))
        if not active and not c.in_event_mode and not c.pending_event:
            self._feed_clocked(name, values, frozenset(), False)
            values[name] = io.read(frozenset())
            return
        if c.pending_event:
            c.enter_event_mode()                  # (the FMU's own event, from doStep)
        while active:
            names = frozenset(clock.name for clock in active)
            self._mark(name, stepper.CALL_SET)
            c.activate(active, t, lambda: self._feed_clocked(name, values, names, True))
            self._mark(name, stepper.CALL_GET)
            values[name] = io.read(names)
            self._ticks.update((name, n) for n in names)
            for clock in c.ticking_outputs():
                self._ticks.add((name, clock.name))
                for target, input_clock in self._schedule.driven(name, [clock]):
                    triggered.setdefault(target, []).append(input_clock)
            active = self._schedule.ticked(c, active, k, t)
        if not self._ticks & {(name, n) for n in by_name}:
            self._schedule.ticked(c, [], k, t)     # (countdowns asked in every event)
            self._feed_clocked(name, values, frozenset(), c.in_event_mode)
            values[name] = io.read(frozenset())
        try:
            c.end_event(t)  # (what its clocks drive comes later in the plan: _wire)
        except SimulationEnded as end:            # (fmi3UpdateDiscreteStates: this point
            self._stopped[name] = end             # is its last, recorded)

    def _feed_clocked(self, name, values, active, in_event_mode):
        """Set a clocked FMU's inputs: its unclocked ones, and those of ``active`` clocks."""
        inputs = self._inputs_from(name, values)
        if inputs:
            self._clocked[name].write(inputs, active, in_event_mode)

    def _settle(self, t):
        """libcosim's initial passes (jacobi-ns, before the point t_0 is recorded): as many
        rounds as there are components, each reading every output and passing it on, so
        that an output that depends directly on inputs is recorded at t_0 with its
        connected inputs, not with their start values; the last round is _propagate's."""
        for _ in range(len(self.components) - 1):
            values = {n: self._read[n]() for n in self.components}
            for name in self.components:
                self._feed(name, values)

    def _solve_loop(self, group, values, t):
        """Fixed-point iteration of an algebraic loop at the communication point."""
        for _ in range(self.loop_iterations):
            change = 0.0
            for name in group:
                self._feed(name, values)
                new = self._read[name]()
                change = max([change] + [_change(a, b) for a, b in zip(new, values[name])])
                values[name] = new
            if change <= self.loop_tolerance:
                return
        raise AlgebraicLoopError(
            f"algebraic loop through {', '.join(group)} did not converge at t = {t:g} s "
            f"within {self.loop_iterations} iterations (last change {change:.3g})")

    def _run_compiled(self, start_time, h, n, recorders, record_every, progress,
                      interrupted, pacer=None, stop_time=None):
        """The loop of ``run`` in C (stepper.c), chunk by chunk: the same calls in the same
        order; the rows of each chunk go to the recorders, a failed call is raised as the
        Python loop raises it; a ``pacer``'s points are waited for in C (its arrays
        filled there), a missed deadline raised after the chunk's rows are recorded; an
        FMU that ends the simulation ends the run here as in the Python loop
        (``_ended_compiled``). Returns (steps, last recorded time)."""
        stop_time = start_time + n * h if stop_time is None else stop_time
        last_h = last_step(start_time + (n - 1) * h, h, stop_time)
        loop = stepper.CompiledLoop(self)
        pace = pacer.pace(stepper) if pacer is not None else None
        for r in recorders if pace is not None else ():
            getattr(r, "prepare_rows", lambda: None)()   # (nothing started between periods)
        clock = _time.perf_counter
        k, last = 0, None
        self._reached = (k, last)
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
            self.timing["recording"] += clock() - a + outcome.seconds[2]
            self.timing["doStep"] += outcome.seconds[0]
            self.timing["get/set"] += outcome.seconds[1]
            k = outcome.k
            self._reached = (k, last)
            if pacer is not None:
                pacer.reached_compiled(k, pace, outcome.done)
            if outcome.component >= 0:
                component = self.components[loop.names[outcome.component]]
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
                    self._stopped[component.name] = end
                    return self._ended_compiled(outcome.component, start_time, k, n,
                                                stop_time, last_h, recorders, last)
            if progress:
                progress(k, n)
            if outcome.done:
                return k, last
            if interrupted and interrupted():
                raise _Interrupted

    def _ended_compiled(self, index, start_time, k, n, stop_time, last_h, recorders, last):
        """The compiled loop stopped at point k on the doStep of the component ``index``,
        which ended the simulation: the components after it step (as the C loop would
        have), then the point k + 1 is propagated and recorded here if every FMU that
        ended got to it. Returns (steps, last recorded time)."""
        h = self.step_size
        t = start_time + k * h
        for comp in list(self.components.values())[index + 1:]:
            self._do_step(comp, t, last_h if k == n - 1 else h)
        if not all(end.reached for end in self._stopped.values()):
            return k, last
        k += 1
        t = stop_time if k == n else start_time + k * h
        row = self._row(t, self._propagate(t, k))
        for r in recorders:
            record_rows(r, stepper.np.array([row], dtype=float))
        return k, t

    def _row(self, t, values):
        """The row of a point: its time, every component's recorded values (its outputs,
        or what --record picks), the clocks' ticks."""
        row = [t]
        for name in self.components:
            row.extend(values[name] if name not in self._rows.pick
                       else self._picked(name, values[name]))
        if self._tick_columns:
            row.extend(1 if tick in self._ticks else 0 for tick in self._tick_columns)
        return row

    def _do_step(self, comp, t, h):
        """One doStep; an FMU that ends the simulation there is kept in ``_stopped`` (the
        point's other FMUs step on)."""
        self._mark(comp.name, stepper.CALL_STEP)
        try:
            comp.do_step(t, h)
        except SimulationEnded as end:
            self._stopped.setdefault(comp.name, end)

    def _ended(self):
        """The SimulationEnded of the FMU that ended this run (the first), or None."""
        return next(iter(self._stopped.values()), None)

    @property
    def _multirate(self):
        return any(m > 1 for m in self._rate.values())

    def _own_step(self, stop_time, h, k, n, m, t, t0_ns, h_ns):
        """A slower component's step from point k: m base steps, to the point k + m (the
        last cut at the stop time: ``last_step``), its end on the coupling's own clock."""
        j = min(k + m, n)
        own = (t0_ns + j * h_ns) / 1e9 - t if self.coupling == "jacobi-ns" else (j - k) * h
        return last_step(t, own, stop_time) if j == n else own

    def _paced_steps(self, due, t, k, pacer, released):
        """The doSteps of a paced point in the Python loop, each timed: the pacer learns
        the point's computation time and its slowest component."""
        clock = _time.perf_counter
        longest, slowest, s0 = -1.0, -1, clock()
        for comp, own in due:
            i = self._index[comp.name]
            self._do_step(comp, t, own)
            s1 = clock()
            if s1 - s0 > longest:
                longest, slowest = s1 - s0, i
            s0 = s1
        pacer.done(k, s0 - released, slowest, longest)

    # -- the run ---------------------------------------------------------------------------
    def run(self, stop_time, recorders=(), record_every=1, progress=None, start_time=0.0,
            interrupted=None, pacer=None):
        """Simulate to stop_time; returns a RunResult. A failure part way keeps what the
        recorders got up to the failure; instances are always terminated and freed.
        ``interrupted()``, if given, is asked after every step (every chunk of the
        compiled loop): True ends the run there, as an interrupted RunResult. A ``pacer``
        (pacing.Pacer) holds each point to the wall clock: in C where the compiled loop
        runs (an absolute-deadline sleep per point), else in the Python loop; the loop
        runs inside the pacer's real-time isolation (realtime.Isolation)."""
        if not stop_time > start_time:
            raise UsageError(f"stop time must be after the start time, got {stop_time}")
        if record_every < 1:
            raise UsageError(f"record every N-th point needs N >= 1, got {record_every}")
        h = self.step_size
        n = int(round((stop_time - start_time) / h))
        t = start_time
        k = 0
        last = None
        clock = _time.perf_counter
        began = clock()
        self.timing = dict.fromkeys(self.timing, 0.0)
        failed = True
        stack = contextlib.ExitStack()
        self._points = n
        self._stopped = {}               # component -> its SimulationEnded, in this run
        try:
            self._open(start_time, stop_time)
            for r in recorders:
                r.open(self.columns)
            if pacer is not None:
                pacer.begin(n, list(self.components))
                stack.enter_context(pacer.isolated())
            if self.compiled and stepper.applicable(self) and \
                    (pacer is None or stepper.pacing() is not None):
                self.loop_used = "compiled"
                k, last = self._run_compiled(start_time, h, n, recorders, record_every,
                                             progress, interrupted, pacer, stop_time)
                failed = False
                return RunResult(True, stop_time, last, k, ended=self._ended())
            self.loop_used = "python"
            comps = list(self.components.values())
            t = start_time
            t0_ns, h_ns = round(start_time * 1e9), round(h * 1e9)     # (jacobi-ns)
            while True:
                step, at_end = h, k == n > 0       # (the last point: the stop time)
                if self.coupling == "jacobi":
                    t = start_time if k == 0 else stop_time if at_end else t + h
                elif self.coupling == "jacobi-ns":
                    t = stop_time if at_end else (t0_ns + k * h_ns) / 1e9
                    step = (t0_ns + (k + 1) * h_ns) / 1e9 - t
                else:
                    t = stop_time if at_end else start_time + k * h
                if k == n - 1:      # (never past the stop time: last_step)
                    step = last_step(t, step, stop_time)
                if self._stopped and not all(e.reached for e in self._stopped.values()):
                    k -= 1          # (an FMU ended the run inside the step to this point:
                    break           # neither the step nor the point is the run's)
                if self.watch is not None:
                    self.watch.k = k
                if pacer is not None:
                    pacer.wait(k)
                a = clock()
                if k == 0 and self.coupling == "jacobi-ns":
                    self._settle(t)
                values = self._propagate(t, k)
                b = clock()
                for tick in self._ticks:
                    self.clock_ticks["%s.%s" % tick] += 1
                if k % record_every == 0 or k == n or self._stopped:
                    row = self._row(t, values)
                    for r in recorders:
                        r.record(row)
                    last = t
                c = clock()
                self.timing["get/set"] += b - a
                self.timing["recording"] += c - b
                if k == n or self._stopped:
                    if pacer is not None:
                        pacer.done(k, c - a)
                    break
                due = [(comp, step) for comp in comps] if not self._multirate else \
                    [(comp, step if self._rate[comp.name] == 1 else self._own_step(
                        stop_time, h, k, n, self._rate[comp.name], t, t0_ns, h_ns))
                     for comp in comps if k % self._rate[comp.name] == 0]
                if pacer is None:
                    for comp, own in due:
                        self._do_step(comp, t, own)
                else:
                    self._paced_steps(due, t, k, pacer, a)
                self.timing["doStep"] += clock() - c
                k += 1
                if progress:
                    progress(k, n)
                if interrupted and interrupted():
                    raise _Interrupted
            failed = False
            return RunResult(True, stop_time, last, k, ended=self._ended())
        except IgnoredValueError:
            raise                       # bad input, before any step: not a failed run
        except clocking.ClockError as error:      # a clock the master cannot carry out:
            if last is None and self.loop_used != "compiled" and k == 0:
                raise                   # bad input where the start shows it; later, the
            return RunResult(False, stop_time, last, k, str(error))  # run stops there
        except (ComponentError, _Interrupted) as error:
            if self.loop_used == "compiled":
                k, last = self._reached
            if isinstance(error, _Interrupted) or is_interruption(str(error)):
                return RunResult(False, stop_time, last, k,
                                 f"interrupted at t = {start_time + k * h:g} s",
                                 getattr(error, "fatal", False), interrupted=True)
            return RunResult(False, stop_time, last, k, str(error), error.fatal)
        finally:
            stack.close()                       # (the isolation ends with the loop)
            self.timing["total"] = clock() - began
            self.integration = {n: c.integration() for n, c in self.components.items()
                                if c.integrated}        # (model exchange: what integrated it)
            for r in recorders:
                r.close()
            if failed or not self.keep_instances:
                self.close()
