"""One FMU instance in the system, on fmpy's FMI 2.0 co-simulation classes.

A ``Component`` knows its FMU's variables by name, sets and gets them by name (and, on
the master's hot path, in batches on preallocated arrays, ``values``), keeps what the FMU
logs, and turns every failed FMI call into a ``ComponentError`` that names the component,
the call, the variable (where there is one), the time and the FMU's own message.

It follows FMI 2.0's error states (§2.1.3): after fmi2Discard the instance may still be
terminated, reset and freed; after fmi2Error only fmi2Reset or fmi2FreeInstance may be
called; after fmi2Fatal no function of that FMU may be called again, not even
fmi2FreeInstance on any of its instances, so its library stays loaded and its callbacks
alive for the rest of the process. ``close`` ends every instance as its state allows.
"""
import contextlib
import re
import zipfile
from pathlib import Path

from ctypes import byref

from fmpy import calloc, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

from . import values
from .errors import HeliCosimError
from .unpack import unpacked

OK, WARNING, DISCARD, ERROR, FATAL = range(5)
STATUS_NAMES = ["fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal"]

# FMU files (resolved paths) that returned fmi2Fatal in this process, and the objects of
# their instances, which must outlive the process's use of them (the FMU may still call
# its logger or hold the memory it was given).
_FATAL_FMUS = set()
_KEPT_ALIVE = []


class ComponentError(HeliCosimError, RuntimeError):
    """An FMU or its use failed; the message names the component and what failed."""

    def __init__(self, message, status=ERROR):
        super().__init__(message)
        self.status = status

    @property
    def fatal(self):
        return self.status == FATAL


def fatal_fmus():
    """The FMU files that went fatal in this process: none of them may be used again."""
    return set(_FATAL_FMUS)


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
        self._initialised = False
        self.status = OK          # the worst status an FMI call of this instance returned
        self.time = None
        self._key = str(self.path.resolve())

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
        returned = "" if status == ERROR else f" ({STATUS_NAMES[status]})"
        raise ComponentError(f"{where}: {what} failed{at}{returned}: {detail}", status)

    def check_status(self, what, status):
        """For the batched calls of ``values``: raise for anything worse than a warning."""
        if status > WARNING:
            self._fail(what, status)

    def instantiate(self):
        if self._key in _FATAL_FMUS:
            raise ComponentError(f"{self.name}: {self.path.name} reported fmi2Fatal earlier "
                                 "in this process; FMI 2.0 allows no further call to it",
                                 FATAL)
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
        return self._instantiated and self.status <= WARNING and self._key not in _FATAL_FMUS

    def reset(self):
        """fmi2Reset: back to the state right after fmi2Instantiate (FMI 2.0 §2.1.6),
        without unzipping and loading the FMU again."""
        self.time = None
        self._initialised = False
        self._call("reset", self._fmu.reset)

    def setup(self, start_time, stop_time):
        self._call("setupExperiment", lambda: self._fmu.setupExperiment(
            startTime=start_time, stopTime=stop_time))
        self._call("enterInitializationMode", self._fmu.enterInitializationMode)

    def exit_initialization(self):
        self._initialised = True         # (fmi2Terminate is allowed from here on)
        self._call("exitInitializationMode", self._fmu.exitInitializationMode)

    def do_step(self, t, h):
        self.time = t
        self._call("doStep", self._fmu.doStep, t, h)

    def close(self):
        """End the instance as its state allows (FMI 2.0 §2.1.3); never raises. Terminated
        and freed unless it failed: after fmi2Error only freed; after fmi2Fatal of this
        FMU (in any of its instances) nothing is called, and the library, its files and
        the callbacks it was given are kept for the rest of the process."""
        fmu, self._fmu = self._fmu, None
        callbacks, self._callbacks = getattr(self, "_callbacks", None), None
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
        _forget_callbacks(callbacks)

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

    def reader(self, names):
        """A function returning the current values of the variables ``names``, any type."""
        return values.reader(self._fmu.dll, self._fmu.component,
                             [self.variable(n) for n in names], self.check_status)

    def writer(self, names):
        """A function setting the variables ``names`` from a sequence of values."""
        return values.writer(self._fmu.dll, self._fmu.component,
                             [self.variable(n) for n in names], self.check_status)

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


# pythonfmu 0.7 logs a Python exception as "Fatal py exception encountered: [doStep]
# PyObject_CallMethod" and the exception's repr on the next line.
_PYTHONFMU_PREFIX = re.compile(r"^Fatal py exception encountered:\s*\[\w+\]\s*\w+\s*")
_EXCEPTION_REPR = re.compile(r"^(\w+)\((['\"])(.*)\2,?\)$", re.S)


def fmu_message(text):
    """An FMU's log message on one line, without pythonfmu's internal prefix: its
    ``ValueError('x is bad')`` becomes ``x is bad`` (another exception keeps its type)."""
    text = _PYTHONFMU_PREFIX.sub("", str(text).strip())
    match = _EXCEPTION_REPR.match(text)
    if match:
        kind, quote, body = match.groups()
        body = body.replace("\\" + quote, quote).replace("\\\\", "\\")
        text = body if kind == "ValueError" else f"{kind}: {body}"
    return " ".join(text.split())

