"""The master algorithm: fixed-step co-simulation of a System on fmpy, of FMI 2.0 and
FMI 3.0 co-simulation FMUs alike (mixed; what differs is in ``standards``).

Step semantics, at each communication point t_k:

1. every component's outputs are read;
2. values are propagated along the connections as the coupling says (couplings.py:
   ``ordered``, the default, in the order of the direct-feedthrough graph, an algebraic
   loop solved at the point; ``jacobi`` and ``jacobi-ns``, every output as read), clocked
   FMUs ticking where their clocks do (clocking.Clocked), a slower component (multi-rate)
   only at its own points (multirate.Rates);
3. the recorders get the point's values;
4. every FMU due is stepped from t_k to t_(k+1), the last step ending on the stop time.

The points are walked by one of two loops (loops.py): the Python loop, the reference,
or the compiled one (stepper.c) where it gives the same results by construction.

An FMU may end the run itself (FMI 2.0: fmi2Discard from doStep with fmi2Terminated
true; FMI 3.0: terminateSimulation): the point's other FMUs still step, the point the
FMU reached is recorded (the next one, where it completed its step; none, where it
stopped inside it: the run ends at the last recorded point), and the run is completed,
its RunResult saying who ended it and when. That FMU is neither fed nor stepped again.
"""
import contextlib
import time as _time
from dataclasses import dataclass

from . import clocking, stepper
from .couplings import coupling as _coupling
# (the couplings' names, their check and errors, the last step: imported from here too)
from .couplings import COUPLINGS, AlgebraicLoopError, checked_coupling, last_step  # noqa: F401
from .loops import Interrupted, Loop
from .multirate import Rates
from ..building.runnable import prepare
from ..errors import UsageError
from ..fmi.failures import ComponentError, IgnoredValueError, SimulationEnded
from ..fmi.instances import make_component
from ..fmi.together import bind
from ..fmi.values import element_names, size
from .interrupt import is_interruption
from .selection import Rows, Selection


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


class Master:
    """Steps a System. With ``keep_instances`` the FMU instances outlive a run: the next
    run resets them (fmi2Reset) instead of loading them again, for campaigns of many runs
    of one system; call ``close`` at the end. After a failed run they are freed."""

    def __init__(self, system, step_size=0.01, coupling="ordered", keep_instances=False,
                 compiled=True, watch=None, allow_ignored_values=False,
                 component_steps=None, record=None, **loop):
        if not step_size > 0:
            raise UsageError(f"step size must be positive, got {step_size}")
        self.system = system
        # the coupling (couplings.py), from its name and the algebraic loop's tolerance
        # and iteration cap (``loop``, couplings.coupling's keywords), or a Coupling as it is
        self.coupling = _coupling(coupling, **loop)
        # stepper.Watch, kept current (point, component, call) where another process
        # must know what was under way if this one dies (campaigns.isolation)
        self.watch = watch
        self.step_size = step_size
        self.keep_instances = keep_instances
        # a value set that the FMU does not hold: refused (False) or only reported
        self.allow_ignored_values = allow_ignored_values
        self.values_set = {}            # after the start: what was set and read back
        self.compiled = compiled        # the compiled hot path where it applies (stepper)
        self.loop_used = None           # after a run: its loop's name (loops.py)
        self.components = {}
        self.timing = {"doStep": 0.0, "get/set": 0.0, "recording": 0.0, "total": 0.0}
        self.integration = {}           # after a run: each model-exchange FMU's integrator
        # multi-rate: component -> its communication step, a whole multiple of step_size
        # (held between its steps: neither fed nor read); the system's, then these
        self.component_steps = dict(component_steps or {})
        self.clock_ticks = {}           # after a run: "component.clock" -> its ticks
        self.rates = None               # after the set-up: multirate.Rates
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
             *self.coupling.loop)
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
        self._clocks = clocking.Clocked(self._schedule, self.components, self._outputs,
                                        self._inputs)
        self._clocked = self._clocks.io
        self.clock_ticks = self._clocks.counts
        self.rates = Rates(self.components, self.step_size,
                           {**self.system.step_sizes, **self.component_steps})
        plan, feedthrough = propagation_plan(self.components, self.system.connections)
        self._plan, self._feedthrough, self._reread = self.coupling.wire(plan, feedthrough,
                                                                         self._clocked)
        self._rows = Rows(self.selection, self.components, self._outputs)
        self.columns = ["time"] + [f"{name}.{element}" for name, c in self.components.items()
                                   for o in self._rows.recorded[name]
                                   for element in element_names(c.variable(o))] + \
            [f"{name}.{clock}" for name, clock in self._clocks.columns]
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

    def feed(self, name, values):
        """Set a component's inputs from its sources' current outputs (not of one that
        ended the simulation: after fmi2Discard only its getters may be called)."""
        if name in self._stopped:
            return
        self._mark(name, stepper.CALL_SET)
        inputs = self._inputs_from(name, values)
        if inputs:
            self._write[name](inputs)

    def read(self, name):
        """A component's outputs now (as its coupling reads them: unmarked)."""
        return self._read[name]()

    def _propagate(self, t, k=0):
        """The point k at t: every output read (held, between a slower component's own
        points), the values passed on in the coupling's plan; returns them."""
        comps, own = self.components, self.rates.own
        for c in comps.values():
            c.time = t
        values = {}
        for n in comps:
            if n in self._clocked:
                values[n] = self._clocked[n].read(frozenset())
            elif not own(n, k):
                values[n] = self.rates.held[n]     # (held between its own points)
            else:
                self._mark(n, stepper.CALL_GET)
                values[n] = self._read[n]()
        self._clocks.now = set()
        triggered = {}                             # component -> input clocks driven now
        for group, is_loop in self._plan:
            if is_loop:
                self.coupling.solve(self, group, values, t)
                continue
            name = group[0]
            if name in self._clocked:
                self._clocks.tick(self, name, values, t, k, triggered.pop(name, []),
                                  triggered)
                continue
            if not own(name, k):
                continue
            self.feed(name, values)
            if self._feedthrough[name]:
                self._mark(name, stepper.CALL_GET)
                values[name] = self._read[name]()
        for name in self._reread:
            if own(name, k):
                values[name] = self._read[name]()
        self.rates.hold(values, k)
        return values

    def _row(self, t, values):
        """The row of a point: its time, every component's recorded values (its outputs,
        or what --record picks), the clocks' ticks."""
        row = [t]
        for name in self.components:
            row.extend(values[name] if name not in self._rows.pick
                       else self._picked(name, values[name]))
        if self._clocks.columns:
            row.extend(self._clocks.row())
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
        n = int(round((stop_time - start_time) / self.step_size))
        began = _time.perf_counter()
        self.timing = dict.fromkeys(self.timing, 0.0)
        self._points, self._stopped = n, {}     # (component -> its SimulationEnded)
        loop, failed, stack = None, True, contextlib.ExitStack()
        try:
            self._open(start_time, stop_time)
            for r in recorders:
                r.open(self.columns)
            if pacer is not None:
                pacer.begin(n, list(self.components))
                stack.enter_context(pacer.isolated())
            loop = Loop.chosen(self, pacer)(self, start_time, n, stop_time)
            self.loop_used = loop.name
            k, last = loop.run(recorders, record_every, progress, interrupted, pacer)
            failed = False
            return RunResult(True, stop_time, last, k, ended=self._ended())
        except IgnoredValueError:
            raise                       # bad input, before any step: not a failed run
        except clocking.ClockError as error:      # a clock the master cannot carry out:
            k, last = loop.reached if loop is not None else (0, None)
            if last is None and k == 0:
                raise                   # bad input where the start shows it; later, the
            return RunResult(False, stop_time, last, k, str(error))  # run stops there
        except (ComponentError, Interrupted) as error:
            k, last = loop.reached if loop is not None else (0, None)
            if isinstance(error, Interrupted) or is_interruption(str(error)):
                return RunResult(False, stop_time, last, k,
                                 f"interrupted at t = {start_time + k * self.step_size:g} s",
                                 getattr(error, "fatal", False), interrupted=True)
            return RunResult(False, stop_time, last, k, str(error), error.fatal)
        finally:
            stack.close()                       # (the isolation ends with the loop)
            self.timing["total"] = _time.perf_counter() - began
            self.integration = {n: c.integration() for n, c in self.components.items()
                                if c.integrated}        # (model exchange: what integrated it)
            for r in recorders:
                r.close()
            if failed or not self.keep_instances:
                self.close()
