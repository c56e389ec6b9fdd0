"""One FMU instance in the system, on fmpy's FMI 2.0 or 3.0 co-simulation classes (a
model-exchange FMU: ``exchange``, the same class with an integrator).

A ``Component`` knows its FMU's variables by name, sets and gets them by name (and, on
the master's hot path, in batches on preallocated arrays, ``values``), keeps what the FMU
logs, and turns every failed FMI call into a ``ComponentError`` (``failures``) that names
the component, the call, the variable (where there is one), the time and the FMU's own
message. Its model description is read by ``model_description``.

The standard is read from the model description (``fmiVersion``), never assumed: what
differs between FMI 2.0 and 3.0 in an instance's life (instantiation and its callbacks,
the start of initialisation, doStep's results, the status names) is in ``standards``;
everything else here is the same code for both.

It follows the standards' error states (FMI 2.0 §2.1.3, FMI 3.0 §2.2.3/§2.3): after
Discard the instance may still be terminated, reset and freed; after Error only Reset or
FreeInstance may be called; after Fatal no function of that FMU may be called again, not
even FreeInstance on any of its instances, so its library stays loaded and its callbacks
alive for the rest of the process. ``close`` ends every instance as its state allows.
"""
from pathlib import Path

from fmpy.fmi1 import FMICallException

from . import clocks, held, keeper, values
from .failures import ComponentError, SimulationEnded, fmu_message
from .model_description import load_model_description
from .standards import DISCARD, ERROR, FATAL, OK, WARNING, standard
from .unpack import unpacked

__all__ = ["Component", "fatal_fmus", "OK", "WARNING", "DISCARD", "ERROR", "FATAL"]

EVENT_ITERATIONS = 1000     # an event's updates at most before the FMU is said not to settle

# FMU files (resolved paths) that returned fmi2Fatal or fmi3Fatal in this process, and the
# objects of their instances, which must outlive the process's use of them (the FMU may
# still call its logger or hold the memory it was given).
_FATAL_FMUS = set()
_KEPT_ALIVE = []


def fatal_fmus():
    """The FMU files that went fatal in this process: none of them may be used again."""
    return set(_FATAL_FMUS)


class Component:
    integrated = False             # a model-exchange FMU the master integrates: exchange.py
    interface = "co-simulation"    # the FMU's interface it drives (standards.interface)

    def __init__(self, name, path, model_description=None):
        self.name = name
        self.path = Path(path)
        self.md = model_description or load_model_description(self.path, name)
        self.standard = standard(self.md)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        self._fmu = None
        self._unzipped = None
        self._instantiated = False
        self._initialised = False
        self.status = OK          # the worst status an FMI call of this instance returned
        self.time = None
        self._key = str(self.path.resolve())
        self._accessors = {}      # (variable, "Get"/"Set") -> values.reader/writer
        self.set_values, self.set_again = {}, []      # what start() set (held)
        # FMI 3.0 clocks (fmi.clocks): its input and output clocks; an FMU with clocks is
        # run in event mode (co-simulation) and its clocks activated by the master
        self.clocks = clocks.declared(self.md, self.path) if self.standard.version == 3 else []
        self.has_clocks = self.standard.version == 3 and clocks.has_clocks(self.md)
        self.in_event_mode = False      # (event mode: after initialisation, at a tick)
        self.clock_intervals = {}       # the intervals set for its clocks (start)
        self.pending_event = False      # doStep said eventHandlingNeeded

    # -- what the FMU declares -------------------------------------------------------
    def variable(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise ComponentError(f"{self.name}: no variable '{name}' in {self.path.name}") from None

    def names(self, causality):
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def size(self, name):
        """How many values the variable is (an array's elements)."""
        return values.size(self.variable(name))

    def output_dependencies(self):
        """Output name -> input names it depends on directly. An output without a declared
        ``dependencies`` attribute depends on every input (FMI 2.0 §2.2.8, FMI 3.0
        §2.4.8; fmpy resolves FMI 3.0's value references and FMI 2.0's indices)."""
        inputs = self.names("input")
        deps = {}
        for unknown in self.md.outputs:
            if unknown.dependencies is None:
                deps[unknown.variable.name] = list(inputs)
            else:
                deps[unknown.variable.name] = [d.name for d in unknown.dependencies
                                               if d.causality == "input"]
        for name in self.names("output"):
            deps.setdefault(name, list(inputs))
        return deps

    # -- life cycle --------------------------------------------------------------------
    def _log(self, status, category, message):
        text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
        self.messages.append((status, text.strip()))

    def last_message(self):
        return self.messages[-1][1] if self.messages else ""

    def _call(self, what, fn, *args, variable=None):
        try:
            return fn(*args)
        except FMICallException as error:
            self._fail(what, error.status, variable, error)
        except Exception as error:        # fmpy's own checks, ctypes: as an FMI error
            self._fail(what, ERROR, variable, error)

    def _fail(self, what, status, variable=None, error=None):
        """Record the state a failed call leaves and raise the error that names it."""
        self.status = max(self.status, status)
        if status == FATAL:
            _FATAL_FMUS.add(self._key)
        where = f"{self.name}.{variable}" if variable else self.name
        at = f" at t = {self.time:g} s" if self.time is not None else ""
        detail = fmu_message(self.last_message()) or (str(error) if error else "")
        returned = "" if status == ERROR else f" ({self.standard.status_name(status)})"
        raise ComponentError(f"{where}: {what} failed{at}{returned}"
                             + (f": {detail}" if detail else ""), status)

    def check_status(self, what, status):
        """For the batched calls of ``values``: raise for anything worse than a warning."""
        if status > WARNING:
            self._fail(what, status)

    def instantiate(self):
        std = self.standard
        if self._key in _FATAL_FMUS:
            raise ComponentError(f"{self.name}: {self.path.name} reported "
                                 f"{std.status_name(FATAL)} earlier in this process; "
                                 f"FMI {std.version}.0 allows no further call to it", FATAL)
        self._unzipped = unpacked(self.path)
        fmu_class, identifier, instantiate = self._interface()
        try:
            self._fmu = fmu_class(guid=self.md.guid, unzipDirectory=self._unzipped,
                                  modelIdentifier=identifier, instanceName=self.name)
        except Exception as error:       # no binary here, or one that does not load
            raise ComponentError(f"{self.name}: cannot load "
                                 f"{std.binary(self.md, self.interface)} of "
                                 f"{self.path.name}: {error}") from None
        self._callbacks = std.callbacks(self._log)
        with keeper.instantiating(self._fmu.dll):     # (pythonfmu's exit defect: keeper.py)
            self._call("instantiate", instantiate, self._fmu, self._callbacks,
                       *([True] if self.interface == "co-simulation" and self.event_mode
                         else []))
        self._instantiated = True
        self._step = std.stepper(self._fmu, self._event_needed if self.event_mode else None)

    @property
    def event_mode(self):
        """Co-simulation in event mode (eventModeUsed): for an FMU with clocks, which
        FMI 3.0 §4.2.1 requires it for; refused where the FMU has no event mode."""
        if not self.has_clocks:
            return False
        refusal = clocks.without_event_mode(self.md, self.path.name)
        if refusal:
            raise ComponentError(f"{self.name}: {refusal}")
        return True

    def _event_needed(self):
        self.pending_event = True

    def _interface(self):
        """(fmpy's class, the model identifier, how it is instantiated) of the FMU's
        interface the master drives: co-simulation here, model exchange in exchange.py."""
        return (self.standard.slave, self.md.coSimulation.modelIdentifier,
                self.standard.instantiate)

    @property
    def reusable(self):
        """Instantiated and never failed: a Reset can bring it back to its start."""
        return self._instantiated and self.status <= WARNING and self._key not in _FATAL_FMUS

    def reset(self):
        """Reset: back to the state right after instantiation (FMI 2.0 §2.1.6, FMI 3.0
        §2.3.1), without unzipping and loading the FMU again."""
        self.time = None
        self._initialised = False
        self.in_event_mode = self.pending_event = False
        self._call("reset", self._fmu.reset)

    def start(self, start_time, stop_time, set_values=None):
        """Up to initialisation mode with ``set_values`` ({variable: value}) set, in the
        order every FMU takes them (docs/master-and-build.md, 'Start'): FMI 2.0's
        fmi2SetupExperiment first (an FMU may reset its parameters there), the values,
        enterInitializationMode; a value the FMU dropped on entering it is set again
        there where FMI allows it (an input, an exact variable): ``set_again`` lists
        them. ``ignored()`` reads them all back after initialisation."""
        std, fmu = self.standard, self._fmu
        self.set_values = dict(set_values or {})
        intervals = {n: v for n, v in self.set_values.items()
                     if self.variable(n).type == "Clock"}
        for name in intervals:
            del self.set_values[name]
        for what, call in std.experiment(fmu, start_time, stop_time):
            self._call(what, call)
        for name, value in self.set_values.items():
            self.set(name, value)
        self._call(*std.enter_initialization(fmu, start_time, stop_time))
        self.set_intervals_of(intervals)
        self.set_again = [i.variable for i in held.lost(self, self.set_values)
                          if held.settable_in_initialization(self.variables[i.variable])]
        for name in self.set_again:
            self.set(name, self.set_values[name])

    def ignored(self):
        """The values set at the start that the FMU does not hold now (held.Ignored)."""
        return held.lost(self, self.set_values)

    def exit_initialization(self):
        self._initialised = True         # (Terminate is allowed from here on)
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)
        self.in_event_mode = self.event_mode       # (FMI 3.0 §4.2.2: then in event mode)

    # -- clocks (fmi.clocks; the master's part: master.clocking) ------------------------
    def _clock_call(self, what, status, clock_names=()):
        if status > WARNING:
            self._fail(what, status, ", ".join(clock_names) or None)

    def intervals(self, clock_list):
        """([interval], [qualifier]) of time-based clocks, from the FMU."""
        status, got, qualifiers = clocks.get_intervals(self._fmu, clock_list)
        self._clock_call("fmi3GetIntervalDecimal", status, [c.name for c in clock_list])
        return got, qualifiers

    def shifts(self, clock_list):
        status, got = clocks.get_shifts(self._fmu, clock_list)
        self._clock_call("fmi3GetShiftDecimal", status, [c.name for c in clock_list])
        return got

    def set_intervals(self, clock_list, intervals):
        status = clocks.set_intervals(self._fmu, clock_list, intervals)
        self._clock_call("fmi3SetIntervalDecimal", status, [c.name for c in clock_list])

    def set_intervals_of(self, intervals):
        """The intervals set for fixed and tunable clocks ({clock name: s}), in
        initialisation mode (FMI 3.0 §2.2.9.1); kept in ``clock_intervals`` for the
        master's schedule."""
        by_name = {c.name: c for c in self.clocks}
        self.clock_intervals = dict(intervals)
        for name, value in intervals.items():
            self.set_intervals([by_name[name]], [float(value)])
            (held_interval,), _ = self.intervals([by_name[name]])      # (read back)
            if held_interval != float(value):
                raise ComponentError(f"{self.name}.{name}: interval set {float(value)!r} s, "
                                     f"the FMU gives {held_interval!r} s after it")

    def enter_event_mode(self):
        if not self.in_event_mode:
            self._call("enterEventMode", self._fmu.enterEventMode)
            self.in_event_mode = True

    def activate(self, clock_list, t, feed):
        """The input clocks tick at t: in event mode, fmi3SetClock, then the inputs
        (clocked inputs take values only while their clock is active)."""
        self.time = t
        self.enter_event_mode()
        status = clocks.set_clocks(self._fmu, clock_list)
        self._clock_call("fmi3SetClock", status, [c.name for c in clock_list])
        feed()

    def ticking_outputs(self):
        """The output clocks active now (fmi3GetClock)."""
        outs = [c for c in self.clocks if c.causality == "output"]
        if not outs:
            return []
        status, active = clocks.get_clocks(self._fmu, outs)
        self._clock_call("fmi3GetClock", status, [c.name for c in outs])
        return [c for c, on in zip(outs, active) if on]

    def end_event(self, t):
        """The end of the event at t: fmi3UpdateDiscreteStates until the FMU needs no
        more (its clocks deactivated), then step mode."""
        if not self.in_event_mode:
            return
        needed, terminate, rounds = True, False, 0
        while needed and not terminate:
            if rounds == EVENT_ITERATIONS:
                self.time = t
                self._fail(f"fmi3UpdateDiscreteStates (still needing an update after "
                           f"{EVENT_ITERATIONS} rounds)", ERROR)
            needed, terminate, *_ = self._call("updateDiscreteStates",
                                               self._fmu.updateDiscreteStates)
            rounds += 1
        if terminate:             # (the point's values are the FMU's last)
            self.ended(t, "fmi3UpdateDiscreteStates", reached=t)
        self._call("enterStepMode", self._fmu.enterStepMode)
        self.in_event_mode, self.pending_event = False, False

    def do_step(self, t, h):
        self.time = t
        end = self._call("doStep", self._step, t, h)
        if end is not None:
            self.ended(t, reached=end, step_end=t + h)

    def ending(self, t, h, status):
        """The compiled loop's doStep from t returned ``status`` (a Discard): the end of
        the simulation (raised as ``ended`` does) where the FMU says so, else None."""
        end = self.standard.ended(self._fmu, t, status)
        if end is not None:
            self.ended(t, reached=end, step_end=t + h)

    def ended(self, t, call="doStep", reached=None, step_end=None):
        """The FMU ended the simulation in its ``call`` at t, having got to ``reached``
        (None: not known, the step not counted): raises SimulationEnded, which ends the
        run as completed, with the rows up to t and, where it got to ``step_end`` (the
        end of the step asked; None: t itself, an event's point), that point's too. The
        instance is terminated and freed (as after a Discard: not reset for another run)."""
        self.time = t
        self.status = max(self.status, DISCARD)
        at = t if reached is None else reached
        end = t if step_end is None else step_end
        # (to within 1 ns a second: an FMU's own clock may be a sum of its steps)
        done = reached is not None and at >= end - 1e-9 * max(1.0, abs(end))
        how = ("fmi2Discard, fmi2Terminated" if self.standard.version == 2 and
               self.interface == "co-simulation" else "terminateSimulation")
        raise SimulationEnded(self.name, call, at, done, how)

    def close(self):
        """End the instance as its state allows (FMI 2.0 §2.1.3, FMI 3.0 §2.3); never
        raises. Terminated and freed unless it failed: after Error only freed; after Fatal
        of this FMU (in any of its instances) nothing is called, and the library, its
        files and the callbacks it was given are kept for the rest of the process."""
        fmu, self._fmu = self._fmu, None
        callbacks, self._callbacks = getattr(self, "_callbacks", None), None
        self._accessors = {}
        if fmu is not None and self._key in _FATAL_FMUS:
            _KEPT_ALIVE.append((fmu, callbacks, self._log))
            self._instantiated = False
            self._unzipped = None
            return
        if fmu is not None:
            if self._instantiated:
                if self._initialised and self.status <= DISCARD:
                    try:
                        fmu.terminate()
                    except Exception:
                        pass
                try:
                    fmu.freeInstance()
                except Exception:
                    pass
            self._instantiated = False
        self._unzipped = None          # shared by all instances of the FMU: kept
        self.standard.forget(callbacks)

    @property
    def instance(self):
        """The fmpy FMU2Slave or FMU3Slave, for calls this class does not wrap."""
        return self._fmu

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- values --------------------------------------------------------------------------
    def _accessor(self, name, direction):
        """A cached one-variable reader or writer (``values``), any type, any standard."""
        key = (name, direction)
        if key not in self._accessors:
            var = self.variable(name)
            problem = values.unsupported(var)
            if problem:
                raise ComponentError(f"{self.name}.{name}: cannot be set or read: it is "
                                     f"{problem}")
            make = values.writer if direction == "Set" else values.reader
            self._accessors[key] = make(self._fmu.dll, self._fmu.component, [var],
                                        self._checker(name), self.standard.version)
        return self._accessors[key]

    def _checker(self, variable):
        def check(what, status):
            if status > WARNING:
                self._fail(what, status, variable)
        return check

    def set(self, name, value):
        """Set a variable: a value of its type, or for an array a sequence of all its
        elements, row-major."""
        write = self._accessor(name, "Set")
        var = self.variables[name]
        try:
            if not values.shape(var):
                write([value])
            elif isinstance(value, (str, bytes)) or len(value) != values.size(var):
                raise ValueError(f"an array of {values.size(var)} elements needs "
                                 f"{values.size(var)} values")
            else:
                write(list(value))
        except (TypeError, ValueError) as error:    # a value its type cannot take
            raise ComponentError(f"{self.name}.{name}: cannot set {value!r}: {error}") from None

    def get(self, name):
        """A variable's value; an array's as a list of its elements, row-major."""
        got = self._accessor(name, "Get")()
        return got if values.shape(self.variables[name]) else got[0]

    def reader(self, names):
        """A function returning the current values of the variables ``names``, any type."""
        return values.reader(self._fmu.dll, self._fmu.component,
                             [self.variable(n) for n in names], self.check_status,
                             self.standard.version)

    def raw_writer(self, names):
        """``writer``'s calls as they are, for the master's sets in event mode."""
        return Component.writer(self, names)

    def writer(self, names):
        """A function setting the variables ``names`` from a sequence of values."""
        return values.writer(self._fmu.dll, self._fmu.component,
                             [self.variable(n) for n in names], self.check_status,
                             self.standard.version)

    def get_state(self):
        return self._call(*self.standard.state_call("Get", self._fmu))

    def set_state(self, state):
        self._call(*self.standard.state_call("Set", self._fmu), state)

    def free_state(self, state):
        self._call(*self.standard.state_call("Free", self._fmu), state)
