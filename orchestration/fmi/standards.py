"""What differs between FMI 2.0 and FMI 3.0 in an instance's life, and nothing else.

``Component`` is one class for both standards; it asks ``standard(md)`` for the few
things that differ: fmpy's slave class, instantiation and the callbacks it takes, how
initialisation is entered, what doStep returns, the names of the status codes and of the
FMU-state calls; and for model exchange (fmi.exchange) fmpy's model class, its
instantiation and the name of the discrete-state update. The master uses FMI 3.0's
co-simulation the way it uses FMI 2.0's:
fmi3InstantiateCoSimulation with earlyReturnAllowed false and no intermediate update
callback, eventModeUsed only for an FMU with clocks (fmi.clocks); doStep's
terminateSimulation is passed up as the FMU's end of the run (with its lastSuccessfulTime),
as FMI 2.0's fmi2Discard is where fmi2GetBooleanStatus(fmi2Terminated) says so; its
eventHandlingNeeded (in event mode) goes to the master. Scheduled execution: fmpy's FMU3ScheduledExecution.
"""
from ctypes import byref

from fmpy import calloc, free, platform, platform_tuple, sharedLibraryExtension
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2LastSuccessfulTime,
                       fmi2Terminated)
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3ScheduledExecution, FMU3Slave, fmi3Boolean, fmi3Float64

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal"]


class _Standard:
    """One FMI standard as the master uses it; ``version`` is its major number."""

    version = None
    slave = None
    platform = None                   # the binaries/ folder of this machine's binary
    state_word = None                 # FMUstate (FMI 2.0), FMUState (FMI 3.0)

    def binary(self, model_description, interface_name=None):
        """The path inside the FMU of the binary fmpy loads here for that interface (None:
        the one interface() chooses)."""
        identifier = model_identifier(model_description, interface_name)
        return f"binaries/{self.platform}/{identifier}{sharedLibraryExtension}"

    def status_name(self, status):
        """fmi2Error, fmi3Discard, ...; the number for a status outside the standard."""
        if 0 <= status < len(_STATUS):
            return f"fmi{self.version}{_STATUS[status]}"
        return f"status {status}"

    def state_call(self, direction, fmu):
        """(the FMI function's name, fmpy's method) of Get/Set/Free FMU state."""
        return (f"fmi{self.version}{direction}{self.state_word}",
                getattr(fmu, f"{direction.lower()}{self.state_word}"))

    def forget(self, callbacks):
        """The instance is gone: its callbacks are no longer routed."""


class _Fmi2(_Standard):
    version = 2
    slave, model = FMU2Slave, FMU2Model
    platform, state_word = platform, "FMUstate"
    update_discrete_states = "newDiscreteStates"

    def callbacks(self, log):
        return _fmi2_callbacks(log)

    def instantiate(self, fmu, callbacks):
        fmu.instantiate(False, callbacks, True)

    instantiate_model = instantiate             # (fmpy's FMU2Model takes the same)

    def experiment(self, fmu, start_time, stop_time):
        """The calls before the master's values are set: fmi2SetupExperiment (an FMU may
        reset its parameters there, as 20-sim's do: values set before it are lost)."""
        return [("setupExperiment", lambda: fmu.setupExperiment(startTime=start_time,
                                                                stopTime=stop_time))]

    def enter_initialization(self, fmu, start_time, stop_time):
        return "enterInitializationMode", fmu.enterInitializationMode

    def stepper(self, fmu, on_event=None):
        """doStep(t, h): None, or where the FMU ended the simulation (``ended``); any other
        failure raised (FMICallException)."""
        def step(t, h):
            try:
                fmu.doStep(t, h)
            except FMICallException as error:
                end = self.ended(fmu, t, error.status)
                if end is None:
                    raise
                return end
            return None
        return step

    def ended(self, fmu, t, status):
        """After a doStep from t returned ``status``: the time the FMU reached if it ended
        the simulation, None if it did not. FMI 2.0 §4.2.3: an fmi2Discard with
        fmi2GetBooleanStatus(fmi2Terminated) true is the FMU's end, reached at
        fmi2LastSuccessfulTime (t where the FMU does not give it: the step not counted);
        a Discard without it, or a status that cannot be asked, is no end."""
        if status != DISCARD:
            return None
        try:
            if not fmu.getBooleanStatus(fmi2Terminated):
                return None
        except Exception:            # (the FMU cannot say: a Discard, as before)
            return None
        try:
            return fmu.getRealStatus(fmi2LastSuccessfulTime)
        except Exception:
            return t

    def forget(self, callbacks):
        if callbacks is not None:
            _LOGS.pop(callbacks.componentEnvironment, None)


class _Fmi3(_Standard):
    version = 3
    slave, model = FMU3Slave, FMU3Model
    platform, state_word = platform_tuple, "FMUState"
    update_discrete_states = "updateDiscreteStates"

    def callbacks(self, log):
        """FMI 3.0's logger gets the message formatted: one callback per instance."""
        return lambda env, status, category, message: log(status, category, message)

    def instantiate(self, fmu, callbacks, event_mode=False):
        fmu.instantiate(visible=False, loggingOn=True, eventModeUsed=event_mode,
                        earlyReturnAllowed=False, logMessage=callbacks)

    def instantiate_model(self, fmu, callbacks):
        fmu.instantiate(visible=False, loggingOn=True, logMessage=callbacks)

    instantiate_scheduled = instantiate_model       # (fmpy's clock callbacks: no-ops; the
    scheduled = FMU3ScheduledExecution              # master asks the FMU, clocking.py)

    def experiment(self, fmu, start_time, stop_time):
        """None: FMI 3.0 tells the experiment in fmi3EnterInitializationMode."""
        return []

    def enter_initialization(self, fmu, start_time, stop_time):
        return "enterInitializationMode", lambda: fmu.enterInitializationMode(
            startTime=start_time, stopTime=stop_time)

    def stepper(self, fmu, on_event=None):
        """doStep(t, h): None, or its lastSuccessfulTime where the FMU set
        terminateSimulation (the time it reached); on out-arguments made
        once (fmpy's FMU3Slave.doStep makes four ctypes objects a call: ~0.7 µs of the
        2.3 µs a step of the C reference costs through it, benchmarks/bench_fmi3.py).
        ``on_event()`` is told when the FMU sets eventHandlingNeeded (event mode)."""
        call = fmu.dll.fmi3DoStep              # (its argtypes as fmpy set them)
        instance = fmu.component
        terminate, event, last = fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        out = (byref(event), byref(terminate), byref(fmi3Boolean()), byref(last))

        def step(t, h):
            status = call(instance, t, h, True, *out)
            if status > WARNING:
                if status == DISCARD and terminate.value:   # (a Discard that ends the
                    return last.value                       # simulation: as in 2.0)
                raise FMICallException("fmi3DoStep", status)
            if on_event is not None and event.value:
                on_event()
            return last.value if terminate.value else None
        return step

    def ended(self, fmu, t, status):
        """FMI 3.0 ends a run by doStep's terminateSimulation flag, never by a status."""
        return None


_STANDARDS = {2: _Fmi2(), 3: _Fmi3()}


# An SSP component's implementation attribute (SSP 1.0 5.3.1) -> the interface it asks for
IMPLEMENTATIONS = {"any": None, "CoSimulation": "co-simulation",
                   "ModelExchange": "model exchange",
                   "ScheduledExecution": "scheduled execution"}
_PARTS = {"co-simulation": "coSimulation", "model exchange": "modelExchange",
          "scheduled execution": "scheduledExecution"}


def offered(model_description):
    """The interfaces the FMU offers, co-simulation first, scheduled execution last."""
    return [name for name, part in _PARTS.items()
            if getattr(model_description, part, None) is not None]


def interface(model_description, implementation="any"):
    """The FMU's interface the master drives for a component's ``implementation``
    (IMPLEMENTATIONS): the one asked for, or for "any" co-simulation where the FMU has it,
    else model exchange (integrated by the master, fmi.exchange); None if the FMU does not
    offer the one asked for."""
    asked = IMPLEMENTATIONS[implementation]
    interfaces = offered(model_description)
    if asked is None:
        return interfaces[0] if interfaces else None
    return asked if asked in interfaces else None


def model_identifier(model_description, interface_name=None):
    """The model identifier (its binary's name) of that interface (None: the one "any"
    chooses)."""
    if interface_name is None:
        interface_name = interface(model_description)
    return getattr(model_description, _PARTS[interface_name]).modelIdentifier


def standard(model_description):
    """The standard of an FMU, from its model description's fmiVersion (2.0 or 3.x)."""
    return _STANDARDS[int(str(model_description.fmiVersion).split(".")[0])]


# FMI 2.0: fmpy's logger proxy (which formats the variadic message in C) keeps one Python
# logger per process: the last one registered. So every instance gets the same logger,
# which hands each message to its own component by the componentEnvironment key the
# instance was given. (A logger per instance sent all messages to the last instantiated
# one: an error in the attitude controller lost its message to the plant's log.)
_LOGS = {}                    # componentEnvironment key -> Component._log
_next_key = [0]


def _dispatch(env, instance, status, category, message):
    log = _LOGS.get(env)
    if log is not None:
        log(status, category, message)


_DISPATCH = fmi2CallbackLoggerTYPE(_dispatch)


def _fmi2_callbacks(log):
    """FMI 2.0 callbacks that route the FMU's log messages to ``log`` (fmpy formats them)."""
    _next_key[0] += 1
    key = _next_key[0]
    _LOGS[key] = log
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _DISPATCH
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.componentEnvironment = key
    try:
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(byref(callbacks))
    except Exception:   # fmpy without its logging helper: messages arrive unformatted
        pass
    return callbacks
