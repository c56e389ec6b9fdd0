"""The FMI plumbing every block facade shares, written once.

A facade declares its model class, its inputs, outputs and parameters (with units,
descriptions and output dependencies); ``BlockSlave`` registers them with pythonfmu,
checks every value that comes in, validates the parameters at the end of initialisation
and saves/restores the model's full internal state for fmi2Get/SetFMUstate.

Errors are raised as exceptions whose message names the instance, the block and the
variable: pythonfmu turns them into an fmi2Fatal status and hands the message to the
FMI logger; the launcher in front of pythonfmu's binary (common/launcher) returns
fmi2Error instead, which ``_guarded`` below makes true: the instance stays usable.
The build step (heli_cosim.build) reads the same declarations to write units,
descriptions and the ModelStructure into modelDescription.xml.
"""
import functools
import math
import sys

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

from .model import ParameterError


class Input:
    def __init__(self, name, unit, description):
        self.name, self.unit, self.description = name, unit, description


class Output:
    """An output; ``depends_on`` lists the inputs it depends on directly (FMI 2.0
    ModelStructure): empty for an output computed from states alone."""

    def __init__(self, name, unit, description, depends_on=()):
        self.name, self.unit, self.description = name, unit, description
        self.depends_on = tuple(depends_on)


class Param:
    def __init__(self, name, unit, description):
        self.name, self.unit, self.description = name, unit, description


_FMI_TYPES = {bool: Boolean, int: Integer, float: Real}

# pythonfmu 0.7's C++ wrapper releases its references to the instance, its class and its
# log queue when a call raises, and releases them again in fmi2FreeInstance: without a
# counterweight the second release frees live objects and the host crashes later (seen
# as a segfault in the garbage collector). ``_guarded`` adds the references that those
# releases take. The cost is that a failed instance is never reclaimed, a small leak.
_RELEASED_BY_PYTHONFMU = []


def _guarded(method):
    @functools.wraps(method)
    def call(self, *args):
        try:
            return method(self, *args)
        except BaseException:
            refs = (self, type(self), self.log_queue)
            _RELEASED_BY_PYTHONFMU.extend(refs)          # the release in the error handler
            if not self.__dict__.get("_failed"):
                self._failed = True
                _RELEASED_BY_PYTHONFMU.extend(refs)      # the one in fmi2FreeInstance
            raise
    return call


def _keep_one_path(folder):
    """pythonfmu 0.7's fmi2Instantiate puts the FMU's resources folder at the front of
    sys.path every time and never takes it out: a process making instances one after
    another had thousands of copies (memory, and every import searching them). One is
    enough; the one at the front goes."""
    if folder and sys.path.count(folder) > 1:
        sys.path.remove(folder)


class BlockSlave(Fmi2Slave):
    """Base of the four facades: a pythonfmu slave over one plain block model."""

    model_class = None
    inputs = ()
    outputs = ()
    parameters = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        _keep_one_path(kwargs.get("resources"))
        self.model = self.model_class()
        self.initialized = False
        for par in self.parameters:
            kind = type(getattr(self.model.p, par.name))
            self.register_variable(_FMI_TYPES[kind](
                par.name, causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed, description=par.description,
                getter=self._parameter_getter(par.name),
                setter=self._parameter_setter(par.name, kind)))
        for var in self.inputs:
            self.register_variable(Real(
                var.name, causality=Fmi2Causality.input, description=var.description,
                getter=self._attribute_getter(var.name), setter=self._input_setter(var.name)))
        for var in self.outputs:
            self.register_variable(Real(
                var.name, causality=Fmi2Causality.output, description=var.description,
                getter=self._attribute_getter(var.name)))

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
            if not math.isfinite(value):
                raise ValueError(f"{self._where()}: input '{name}' = {value!r} is not finite")
            set_input(name, value)
        return setter

    def _parameter_setter(self, name, kind):
        def setter(value):
            if self.initialized:
                raise ValueError(f"{self._where()}: parameter '{name}' is fixed; "
                                 "set it before the end of initialisation")
            if kind is float and not math.isfinite(value):
                raise ValueError(f"{self._where()}: parameter '{name}' = {value!r} "
                                 "is not finite")
            setattr(self.model.p, name, kind(value))
            self.model.initialize()   # outputs reflect the parameters in initialisation mode
        return setter

    def exit_initialization_mode(self):
        try:
            self.model.validate()
        except ParameterError as error:
            raise ValueError(f"{self._where()}: {error}") from None
        self.model.initialize()
        self.initialized = True

    def do_step(self, current_time, step_size):
        if not self.initialized:
            raise ValueError(f"{self._where()}: doStep called before the end of initialisation")
        if not (math.isfinite(step_size) and step_size > 0):
            raise ValueError(f"{self._where()}: communication step {step_size!r} "
                             f"at t = {current_time} must be positive")
        self.model.step(current_time, step_size)
        return True

    # FMU state: the model's whole object graph, not only the registered variables.
    def _get_fmu_state(self):
        return {"model": self.model.snapshot(), "initialized": self.initialized}

    def _set_fmu_state(self, state):
        self.model.restore(state["model"])
        self.initialized = state["initialized"]


# Every method pythonfmu's wrapper calls on an instance is guarded (see _guarded).
for _name in ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode",
              "do_step", "terminate", "get_real", "get_integer", "get_boolean", "get_string",
              "set_real", "set_integer", "set_boolean", "set_string", "_get_fmu_state",
              "_set_fmu_state"):
    setattr(BlockSlave, _name, _guarded(getattr(BlockSlave, _name)))
