"""What a block's FMU facade declares and checks, whatever the FMI version.

A facade (``fmus/<block>/fmu.py``) is a plain class: its model class, its inputs,
outputs and parameters with units, descriptions and output dependencies. It imports no
FMI package, so one declaration serves every standard: ``slave.py`` registers it with
pythonfmu (FMI 2.0), ``slave3.py`` with pythonfmu3 (FMI 3.0), and the build step writes
units, descriptions and the ModelStructure of either modelDescription.xml from it.

``BlockFacade`` holds what both slaves do alike: the model instance, the checks of every
value that comes in (errors name the instance, the block and the variable), the
parameters' validation at the end of initialisation, and the model's full internal state
for the FMU state functions.
"""
import functools
import math
import operator
import threading

from .model import ParameterError


class Input:
    def __init__(self, name, unit, description):
        self.name, self.unit, self.description = name, unit, description


class Output:
    """An output; ``depends_on`` lists the inputs it depends on directly (ModelStructure):
    empty for an output computed from states alone; ``of_state``: in a block with model
    exchange, the continuous state it is computed from (a state itself: that state)."""

    def __init__(self, name, unit, description, depends_on=(), of_state=None):
        self.name, self.unit, self.description = name, unit, description
        self.depends_on = tuple(depends_on)
        self.of_state = of_state


class Local:
    """A variable of a block's model-exchange interface (FMI causality local): one of its
    states' derivatives, or one of its event indicators (FMI 3.0 declares both as
    variables; FMI 2.0 the derivatives only, its event indicators are a count)."""

    def __init__(self, name, unit, description):
        self.name, self.unit, self.description = name, unit, description


# the unit of a state's derivative, by the state's unit
_PER_SECOND = {"rad": "rad/s", "rad/s": "rad/s2"}


def derivative_name(state):
    """The name of a state's derivative variable, as Modelica tools write it."""
    return f"der({state})"


def state_derivatives(facade):
    """The derivative variables of a facade's continuous states (Local), in the states'
    order."""
    units = {o.name: o.unit for o in facade.outputs}
    return tuple(Local(derivative_name(state), _PER_SECOND[units[state]],
                       f"time derivative of {state}") for state in facade.continuous_states)


def output_states(facade, output):
    """The continuous states an output is computed from (model exchange's ModelStructure:
    its dependencies besides the inputs)."""
    if output.name in facade.continuous_states:
        return (output.name,)
    return (output.of_state,) if output.of_state else ()


def has_model_exchange(facade):
    """A block with continuous states offers model exchange besides co-simulation."""
    return bool(facade.continuous_states)


# FMI 3.0's independent variable (the FMI 3.0 slave declares it; FMI 2.0 has none).
TIME, TIME_DESCRIPTION, TIME_UNIT = "time", "simulation time", "s"


class Param:
    def __init__(self, name, unit, description):
        self.name, self.unit, self.description = name, unit, description


# pythonfmu 0.7's and pythonfmu3 0.3's C++ wrappers release their references to the
# instance, its class and its log queue when a call raises, and release them again when
# the instance is freed: without a counterweight the second release frees live objects
# and the host crashes later (seen as a segfault in the garbage collector). ``guarded``
# adds the references that those releases take. The cost is that a failed instance is
# never reclaimed, a small leak.
_RELEASED_BY_PYTHONFMU = []


def guarded(method):
    @functools.wraps(method)
    def call(self, *args):
        try:
            return method(self, *args)
        except BaseException:
            refs = (self, type(self), self.log_queue)
            _RELEASED_BY_PYTHONFMU.extend(refs)          # the release in the error handler
            if not self.__dict__.get("_failed"):
                self._failed = True
                _RELEASED_BY_PYTHONFMU.extend(refs)      # the one in the free function
            raise
    return call


def guard(cls, names):
    """Guard the methods ``names`` of ``cls`` (those a wrapper calls on an instance)."""
    for name in names:
        setattr(cls, name, guarded(getattr(cls, name)))


def forget_path_entry(resources):
    """pythonfmu (both) inserts the FMU's resources folder at the front of sys.path on
    every instantiation, only to import the FMU's module, which is imported by now. Taken
    out again, so that sys.path does not grow with every instance (nor keep folders a host
    has since deleted)."""
    import sys
    if resources:
        sys.path[:] = [p for p in sys.path if p != resources]


# The launchers' fast path (common/launcher/bridge.c) takes each slave right after
# pythonfmu or pythonfmu3 made it, on the same thread, from here.
_NEW = threading.local()


def take_new_instance():
    """The slave made last on this thread, once (None if there is none)."""
    slave = getattr(_NEW, "slave", None)
    _NEW.slave = None
    return slave


# The phases of FMI's state machine that the blocks tell apart (FMI 2.0 §4.2.4, FMI 3.0
# §4.2), as the native blocks do (common/native/instance.c): a call out of its phase is
# refused with a message instead of computing something else (a doStep after terminate,
# a second exitInitializationMode re-initialising the model mid-run).
INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED = range(4)
_PHASE_NAMES = ("after instantiation (before initialisation mode)", "in initialisation mode",
                "in step mode", "after terminate (reset the instance first)")


class BlockFacade:
    """Base of the four facades' declarations, and what their slaves share."""

    description = None
    model_class = None
    inputs = ()
    outputs = ()
    parameters = ()
    # Model exchange (a block with continuous states): the output variables that are its
    # states, in the order of its model's state vector ``x``, and its event indicators
    # (Local: ``indicators``, as pythonfmu3 keeps a list named event_indicators); the
    # model gives state_derivatives(t), event_indicators(t),
    # event_update(t) and nominals() (fmus/plant/model.py).
    continuous_states = ()
    indicators = ()
    _REAL = None             # the slave's class of real variables (Real, Float64)

    def _announce(self):
        """Leave this new slave for the launcher's fast path to take."""
        _NEW.slave = self

    # -- the launchers' fast path: one callable per array of value references -------------
    def _bridge_reader(self, refs):
        """A callable returning the values of the real variables ``refs`` (a tuple, or the
        value for one), the same values the getters give; None if one is not a real
        parameter, input or output."""
        names = []
        for vr in refs:
            var = self.vars.get(vr)
            kind = var.causality.name if var is not None else None
            if not isinstance(var, self._REAL) or kind not in ("parameter", "input", "output"):
                return None
            names.append(f"p.{var.name}" if kind == "parameter" else var.name)
        return functools.partial(operator.attrgetter(*names), self.model)

    def _bridge_writer(self, refs):
        """A callable setting the inputs ``refs`` from a sequence of values, checked as
        the inputs' setters check them; None if one is not an input (parameters keep
        pythonfmu's path and its checks)."""
        names = []
        for vr in refs:
            var = self.vars.get(vr)
            if var is None or var.causality.name != "input":
                return None
            names.append(var.name)
        set_input, isfinite = self.model.set_input, math.isfinite

        def write(values):         # (called by the launcher only: no pythonfmu release)
            if self._phase == TERMINATED:
                self._wrong_phase("setting a variable")
            for name, value in zip(names, values):
                if not isfinite(value):
                    raise ValueError(f"{self._where()}: input '{name}' = {value!r} is not "
                                     "finite")
                set_input(name, value)
        return write

    def _set_up(self, made_by_binary):
        """What a slave does once pythonfmu's or pythonfmu3's base class is made: the
        model, the declared variables, then its standard's own (``_register_more``), and
        the new slave left for the launcher's fast path."""
        if made_by_binary:                  # (not by pythonfmu's builder)
            forget_path_entry(self.resources)
        self.model = self.model_class()
        self.initialized = False
        self._phase = INSTANTIATED
        self._register_declared()
        self._register_more()
        self._announce()

    def _register_more(self):
        """Variables a standard adds after the declared ones (FMI 3.0: time)."""

    def _register_declared(self):
        """Register the parameters, inputs and outputs, in this order in both standards
        (so their builds agree on the value references), through the slave's
        ``_variable(kind, name, causality, description, getter, setter)``."""
        for par in self.parameters:
            kind = type(getattr(self.model.p, par.name))
            self.register_variable(self._variable(
                kind, par.name, "parameter", par.description,
                self._parameter_getter(par.name), self._parameter_setter(par.name, kind)))
        for var in self.inputs:
            self.register_variable(self._variable(
                float, var.name, "input", var.description,
                self._attribute_getter(var.name), self._input_setter(var.name)))
        for var in self.outputs:
            self.register_variable(self._variable(
                float, var.name, "output", var.description,
                self._attribute_getter(var.name), None))
        for k, var in enumerate(state_derivatives(self)):
            self.register_variable(self._variable(
                float, var.name, "local", var.description, self._vector_getter(
                    "state_derivatives", k), None))
        for k, var in enumerate(self.indicators):
            self.register_variable(self._variable(
                float, var.name, "local", var.description, self._vector_getter(
                    "event_indicators", k), None))

    def _vector_getter(self, method, k):
        """Element k of the model's ``method``() (derivatives, event indicators)."""
        model = self.model
        return lambda: getattr(model, method)()[k]

    def _where(self):
        return f"{self.instance_name} ({type(self).__name__})"

    def _attribute_getter(self, name):
        model = self.model
        return lambda: getattr(model, name)

    def _parameter_getter(self, name):
        return lambda: getattr(self.model.p, name)

    def _input_setter(self, name):
        set_input = self.model.set_input

        def setter(value):
            if self._phase == TERMINATED:
                self._wrong_phase("setting a variable")
            if not math.isfinite(value):
                raise ValueError(f"{self._where()}: input '{name}' = {value!r} is not finite")
            set_input(name, value)
        return setter

    def _parameter_setter(self, name, kind):
        def setter(value):
            if self._phase == TERMINATED:
                self._wrong_phase("setting a variable")
            if self.initialized:
                raise ValueError(f"{self._where()}: parameter '{name}' is fixed; "
                                 "set it before the end of initialisation")
            if kind is float and not math.isfinite(value):
                raise ValueError(f"{self._where()}: parameter '{name}' = {value!r} "
                                 "is not finite")
            setattr(self.model.p, name, kind(value))
            self.model.initialize()   # outputs reflect the parameters in initialisation mode
        return setter

    def _wrong_phase(self, call):
        raise ValueError(f"{self._where()}: {call} is not allowed {_PHASE_NAMES[self._phase]}")

    def _check_phase(self, call, phase):
        if self._phase != phase:
            self._wrong_phase(call)

    def setup_experiment(self, start_time, *rest):
        self._check_phase("setupExperiment", INSTANTIATED)

    def enter_initialization_mode(self):
        self._check_phase("enterInitializationMode", INSTANTIATED)
        self._phase = INITIALIZATION

    def terminate(self):
        self._check_phase("terminate", STEPPING)
        self._phase = TERMINATED

    def exit_initialization_mode(self):
        self._check_phase("exitInitializationMode", INITIALIZATION)
        try:
            self.model.validate()
        except ParameterError as error:
            raise ValueError(f"{self._where()}: {error}") from None
        self.model.initialize()
        self.initialized = True
        self._phase = STEPPING

    def _check_step(self, current_time, step_size):
        if self._phase < STEPPING:
            raise ValueError(f"{self._where()}: doStep called before the end of initialisation")
        if self._phase == TERMINATED:
            self._wrong_phase("doStep")
        if not (math.isfinite(step_size) and step_size > 0):
            raise ValueError(f"{self._where()}: communication step {step_size!r} "
                             f"at t = {current_time} must be positive")

    # -- model exchange: the calls both standards make on a block with states -------------
    def exchange_set_time(self, time):
        if not math.isfinite(time):
            raise ValueError(f"{self._where()}: setTime: the time {time!r} is not finite")
        self.model.time = time

    def exchange_states(self):
        return list(self.model.x)

    def exchange_set_states(self, values):
        if self._phase == TERMINATED:
            self._wrong_phase("setContinuousStates")
        values = [float(v) for v in values]
        if len(values) != len(self.continuous_states) or \
                not all(map(math.isfinite, values)):
            raise ValueError(f"{self._where()}: setContinuousStates: {values!r} are not "
                             f"{len(self.continuous_states)} finite states")
        self.model.x = values

    def exchange_derivatives(self):
        return list(self.model.state_derivatives())

    def exchange_indicators(self):
        return list(self.model.event_indicators())

    def exchange_nominals(self):
        return list(self.model.nominals())

    def exchange_update(self):
        """The event iteration's update at the model's time: True if the continuous
        states changed (a stop's reset)."""
        if self._phase != STEPPING:
            self._wrong_phase("the discrete states' update")
        return bool(self.model.event_update())

    # FMU state: the model's whole object graph, not only the registered variables.
    def _get_fmu_state(self):
        return {"model": self.model.snapshot(), "initialized": self.initialized,
                "phase": self._phase}

    def _set_fmu_state(self, state):
        self.model.restore(state["model"])
        self.initialized = state["initialized"]
        self._phase = state["phase"]
