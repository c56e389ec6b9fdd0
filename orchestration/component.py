"""One FMU instance in the system, on fmpy's FMI 2.0 co-simulation classes.

A ``Component`` knows its FMU's variables by name, sets and gets them by name (and, on
the master's hot path, in batches of Reals on preallocated arrays), keeps what the FMU logs, and turns every failed FMI call into a ``ComponentError`` that
names the component, the call, the variable (where there is one) and the FMU's own message.
It is always terminated and freed by ``close``, also after an error.
"""
import contextlib
import zipfile
from pathlib import Path

from ctypes import byref

from fmpy import calloc, free, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)

from .unpack import unpacked

FMI2_WARNING = 1


class ComponentError(RuntimeError):
    """An FMU or its use failed; the message names the component and what failed."""


@contextlib.contextmanager
def initialised(name, path, model_description=None, stop_time=None, parameters=None):
    """One instance, instantiated, its parameters set and initialised; freed afterwards."""
    with Component(name, path, model_description) as c:
        c.instantiate()
        for variable, value in (parameters or {}).items():
            c.set(variable, value)
        c.setup(0.0, stop_time)
        c.exit_initialization()
        yield c


def load_model_description(path, component="FMU"):
    path = Path(path)
    if not path.is_file():
        raise ComponentError(f"{component}: FMU file not found: {path}")
    if not zipfile.is_zipfile(path):
        raise ComponentError(f"{component}: {path} is not an FMU (not a zip archive)")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as error:   # fmpy raises a variety of parse errors
        raise ComponentError(f"{component}: cannot read the modelDescription.xml of "
                             f"{path}: {error}") from None
    if md.fmiVersion != "2.0":
        raise ComponentError(f"{component}: {path} is FMI {md.fmiVersion}; FMI 2.0 is needed")
    if md.coSimulation is None:
        raise ComponentError(f"{component}: {path} offers no co-simulation interface")
    return md


class Component:
    def __init__(self, name, path, model_description=None):
        self.name = name
        self.path = Path(path)
        self.md = model_description or load_model_description(self.path, name)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        self._fmu = None
        self._unzipped = None
        self._instantiated = False
        self._failed = False      # after an error or fatal status only freeInstance is allowed
        self.time = None

    # -- what the FMU declares -------------------------------------------------------
    def variable(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise ComponentError(f"{self.name}: no variable '{name}' in {self.path.name}") from None

    def names(self, causality):
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def output_dependencies(self):
        """Output name -> input names it depends on directly. An output without a declared
        ``dependencies`` attribute depends on every input (FMI 2.0, 2.2.8)."""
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
    def _log(self, env, instance, status, category, message):
        text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
        self.messages.append((status, text.strip()))

    def last_message(self):
        return self.messages[-1][1] if self.messages else ""

    def _call(self, what, fn, *args, variable=None):
        try:
            return fn(*args)
        except Exception as error:
            self._failed = True
            where = f"{self.name}.{variable}" if variable else self.name
            at = f" at t = {self.time:g} s" if self.time is not None else ""
            detail = self.last_message() or str(error)
            raise ComponentError(f"{where}: {what} failed{at}: {_one_line(detail)}") from None

    def instantiate(self):
        self._unzipped = unpacked(self.path)
        self._fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self._unzipped,
                              modelIdentifier=self.md.coSimulation.modelIdentifier,
                              instanceName=self.name)
        self._callbacks = _callbacks(self._log)
        self._call("instantiate", self._fmu.instantiate, False, self._callbacks, True)
        self._instantiated = True

    @property
    def reusable(self):
        """Instantiated and never failed: fmi2Reset can bring it back to its start."""
        return self._instantiated and not self._failed

    def reset(self):
        """fmi2Reset: back to the state right after fmi2Instantiate (FMI 2.0 §2.1.6),
        without unzipping and loading the FMU again."""
        self.time = None
        self._call("reset", self._fmu.reset)

    def setup(self, start_time, stop_time):
        self._call("setupExperiment", lambda: self._fmu.setupExperiment(
            startTime=start_time, stopTime=stop_time))
        self._call("enterInitializationMode", self._fmu.enterInitializationMode)

    def exit_initialization(self):
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)

    def do_step(self, t, h):
        self.time = t
        self._call("doStep", self._fmu.doStep, t, h)

    def close(self):
        """Terminate and free, whatever state the instance is in; never raises."""
        fmu, self._fmu = self._fmu, None
        if fmu is not None:
            if self._instantiated:
                if not self._failed:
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
        _forget_callbacks(getattr(self, "_callbacks", None))
        self._callbacks = None

    @property
    def instance(self):
        """The fmpy FMU2Slave, for calls this class does not wrap."""
        return self._fmu

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- values --------------------------------------------------------------------------
    def set(self, name, value):
        var = self.variable(name)
        kind = var.type
        if kind == "Real":
            value = float(value)
            self._call("fmi2SetReal", self._fmu.setReal, [var.valueReference], [value],
                       variable=name)
        elif kind in ("Integer", "Enumeration"):
            self._call("fmi2SetInteger", self._fmu.setInteger, [var.valueReference],
                       [int(value)], variable=name)
        elif kind == "Boolean":
            self._call("fmi2SetBoolean", self._fmu.setBoolean, [var.valueReference],
                       [bool(value)], variable=name)
        else:
            self._call("fmi2SetString", self._fmu.setString, [var.valueReference],
                       [str(value).encode()], variable=name)

    def get(self, name):
        var = self.variable(name)
        if var.type == "Real":
            return self._call("fmi2GetReal", self._fmu.getReal, [var.valueReference],
                              variable=name)[0]
        if var.type in ("Integer", "Enumeration"):
            return self._call("fmi2GetInteger", self._fmu.getInteger, [var.valueReference],
                              variable=name)[0]
        if var.type == "Boolean":
            return self._call("fmi2GetBoolean", self._fmu.getBoolean, [var.valueReference],
                              variable=name)[0]
        return self._call("fmi2GetString", self._fmu.getString, [var.valueReference],
                          variable=name)[0].decode()

    def real_refs(self, names):
        """Value references of Real variables, for the fast batched calls below."""
        refs = []
        for name in names:
            var = self.variable(name)
            if var.type != "Real":
                raise ComponentError(f"{self.name}.{name}: is {var.type}, Real expected")
            refs.append(var.valueReference)
        return refs

    # The master's hot path: the FMU's own fmi2GetReal/fmi2SetReal on arrays made once,
    # which saves fmpy's per-call array building (about 40 % of a call's cost here).
    def _real_arrays(self, names, function):
        refs = self.real_refs(names)
        n = len(refs)
        return (getattr(self._fmu.dll, function), self._fmu.component, n,
                (fmi2ValueReference * n)(*refs), (fmi2Real * n)())

    def real_reader(self, names):
        """A function returning the current values of the Real variables ``names``."""
        call, instance, n, vr, buf = self._real_arrays(names, "fmi2GetReal")

        def read():
            status = call(instance, vr, n, buf)
            if status > FMI2_WARNING:
                self._status_error("fmi2GetReal", status)
            return buf[:]
        return read

    def real_writer(self, names):
        """A function setting the Real variables ``names`` from a sequence of values."""
        call, instance, n, vr, buf = self._real_arrays(names, "fmi2SetReal")

        def write(values):
            buf[:] = values
            status = call(instance, vr, n, buf)
            if status > FMI2_WARNING:
                self._status_error("fmi2SetReal", status)
        return write

    def _status_error(self, what, status):
        self._failed = True
        at = f" at t = {self.time:g} s" if self.time is not None else ""
        raise ComponentError(f"{self.name}: {what} failed{at} with status {status}: "
                             f"{_one_line(self.last_message())}")

    def get_state(self):
        return self._call("fmi2GetFMUstate", self._fmu.getFMUstate)

    def set_state(self, state):
        self._call("fmi2SetFMUstate", self._fmu.setFMUstate, state)

    def free_state(self, state):
        self._call("fmi2FreeFMUstate", self._fmu.freeFMUstate, state)


# fmpy's logger proxy (which formats the variadic message in C) keeps one Python logger
# per process: the last one registered. So every instance gets the same logger, which
# hands each message to its own component by the componentEnvironment key the instance
# was given. (A logger per instance sent all messages to the last instantiated one: an
# error in the attitude controller lost its message to the plant's log.)
_LOGS = {}                    # componentEnvironment key -> Component._log
_next_key = [0]


def _dispatch(env, instance, status, category, message):
    log = _LOGS.get(env)
    if log is not None:
        log(env, instance, status, category, message)


_DISPATCH = fmi2CallbackLoggerTYPE(_dispatch)


def _callbacks(log):
    """FMI callbacks that route the FMU's log messages to ``log`` (fmpy formats them)."""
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


def _forget_callbacks(callbacks):
    if callbacks is not None:
        _LOGS.pop(callbacks.componentEnvironment, None)


def _one_line(text):
    return " ".join(str(text).split())

