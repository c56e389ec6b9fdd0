"""The FMI 3.0 plumbing of the four blocks, on pythonfmu3, written once.

``BlockSlave3`` registers a facade's declarations (common/facade.py) with pythonfmu3 as
Float64/Int32/Boolean variables in the order the FMI 2.0 slave uses, so both builds of a
block have the same value references; ``time``, the independent variable FMI 3.0 asks
for, comes last. Checks, errors and the FMU state are the facade's. pythonfmu3's binary
turns an exception into fmi3Fatal; the launcher in front of it (common/launcher,
launcher3.c) returns fmi3Error, which ``guarded`` makes true, and takes the same fast
path into the slave as the FMI 2.0 launcher (facade.BlockFacade._bridge_reader).
"""
from pythonfmu3 import Boolean, Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64, Int32

from .facade import TIME, TIME_DESCRIPTION, BlockFacade, guard

_FMI_TYPES = {bool: Boolean, int: Int32, float: Float64}


class BlockSlave3(BlockFacade, Fmi3Slave):
    """A facade's FMI 3.0 slave: the entry class of an FMU is (facade, BlockSlave3)."""

    _REAL = Float64

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self._set_up("logger" in kwargs)  # (pythonfmu3's binary passes a logger)

    def _register_more(self):
        self.register_variable(Float64(
            TIME, causality=Fmi3Causality.independent,
            variability=Fmi3Variability.continuous, description=TIME_DESCRIPTION,
            getter=lambda: self.time))

    def _variable(self, kind, name, causality, description, getter, setter):
        variability = Fmi3Variability.fixed if causality == "parameter" else \
            Fmi3Variability.continuous     # (locals: a state's derivative, an indicator)
        return _FMI_TYPES[kind](name, causality=getattr(Fmi3Causality, causality),
                                variability=variability, description=description,
                                getter=getter, setter=setter)

    def setup_experiment(self, start_time):
        BlockFacade.setup_experiment(self, start_time)
        self.time = start_time

    def do_step(self, current_time, step_size):
        self._check_step(current_time, step_size)
        self.model.step(current_time, step_size)
        self.time = current_time + step_size
        return True

    def _get_fmu_state(self):
        return {**BlockFacade._get_fmu_state(self), "time": self.time}

    def _set_fmu_state(self, state):
        BlockFacade._set_fmu_state(self, state)
        self.time = state["time"]


class _Update:
    """What pythonfmu3's updateDiscreteStates reads of the slave's answer. Its binary asks
    for ``nominalContinuousStatesChanged`` (its own dataclass names it
    nominalsOfContinuousStatesChanged, so it would read an unwritten flag): both given."""

    def __init__(self, values_changed):
        self.discreteStatesNeedUpdate = self.terminateSimulation = False
        self.nominalContinuousStatesChanged = self.nominalsOfContinuousStatesChanged = False
        self.valuesOfContinuousStatesChanged = values_changed
        self.nextEventTimeDefined, self.nextEventTime = False, 0.0


class BlockExchange3:
    """pythonfmu3's model-exchange interface on the facade's (facade.BlockFacade,
    "model exchange"), for a block with continuous states: the entry class of its FMU is
    (facade, BlockExchange3, BlockSlave3, Fmi3Slave, ModelExchange). pythonfmu3's
    ModelExchange comes last: its metaclass wraps each class's __init__ in one that ends
    in object.__init__, which must not be reached before BlockSlave3's. pythonfmu3 finds states through variables'
    derivative attributes; ours are the facade's ``continuous_states``, so the state calls
    are answered here. Its enterEventMode, enterContinuousTimeMode and
    completedIntegratorStep do not reach Python (nothing to do for them)."""

    def set_time(self, time):
        self.exchange_set_time(time)
        self.time = time

    def get_number_of_continuous_states(self):
        return len(self.continuous_states)

    def get_number_of_event_indicators(self):
        return len(self.indicators)

    def get_continuous_states(self):
        return self.exchange_states()

    def set_continuous_states(self, values):
        self.exchange_set_states(values)

    def get_continuous_state_derivatives(self):
        return self.exchange_derivatives()

    def get_event_indicators(self):
        return self.exchange_indicators()

    def get_nominals_of_continuous_states(self, size):
        return self.exchange_nominals()

    def update_discrete_states(self):
        return _Update(self.exchange_update())


guard(BlockExchange3, ("set_time", "get_number_of_continuous_states",
                       "get_number_of_event_indicators", "get_continuous_states",
                       "set_continuous_states", "get_continuous_state_derivatives",
                       "get_event_indicators", "get_nominals_of_continuous_states",
                       "update_discrete_states"))

# Every method pythonfmu3's wrapper calls on an instance is guarded (facade.guarded).
guard(BlockSlave3, ("setup_experiment", "enter_initialization_mode",
                    "exit_initialization_mode", "do_step", "terminate", "get_float64",
                    "get_int32", "get_int64", "get_uint64", "get_boolean", "get_string",
                    "set_float64", "set_int32", "set_int64", "set_uint64", "set_boolean",
                    "set_string", "_get_fmu_state", "_set_fmu_state"))
