"""The raw FMI 2.0 and 3.0 calls of tests/support/fuzz_driver.py, through ctypes on the binary
fmpy's FMU2Slave/FMU3Slave loaded, with our own argument types: no fmpy wrapper checks or
raises on a status, so every status the FMU returns is seen as it is."""
from ctypes import (CFUNCTYPE, POINTER, byref, c_bool, c_char_p, c_double, c_int, c_size_t,
                    c_uint, c_void_p, cast, create_string_buffer)

from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Slave

import fuzz_model as fm

LOGGING_ON = 0

def _signatures(dll, table):
    for name, (restype, *argtypes) in table.items():
        function = getattr(dll, name)
        function.restype, function.argtypes = restype, argtypes


class _Calls:
    """What both versions share: loading, the message counter, the ops on a slot."""

    VERSION = None
    OK, WARNING, DISCARD, ERROR, FATAL = range(5)
    STATUSES = range(6)
    C_TYPES = {"real": c_double, "int": c_int, "bool": c_int}

    def __init__(self, path, folder):
        self.description = read_model_description(path)
        self.folder = extract(path, unzipdir=folder)
        self.slave = self.SLAVE(guid=self.description.guid, unzipDirectory=self.folder,
                                modelIdentifier=self.description.coSimulation.modelIdentifier,
                                instanceName="fuzz")
        self.dll = self.slave.dll
        _signatures(self.dll, self.TABLE)

    # One count for every FMU loaded: fmpy's logger proxy (the FMI 2.0 message formatter)
    # keeps one Python logger for the process, the last one given.
    messages = [0]

    @staticmethod
    def _log(*args):
        _Calls.messages[0] += 1

    def logged(self, function, *args):
        before = self.messages[0]
        result = function(*args)
        return result, self.messages[0] > before

    def perform(self, slot, call, variables):
        """(status, the value a get read or None, whether a message was logged); status
        None, nothing called, for an op this version lacks or a state the slot lacks."""
        op, c = call[0], slot.handle
        before = self.messages[0]
        status, result = self._perform(op, c, slot, call, variables)
        return status, result, self.messages[0] > before

    def _perform(self, op, c, slot, call, variables):
        if op in ("set", "get"):
            vr, _ = fm.target(call, variables)
            kind = call[2]
            refs = (c_uint * 1)(vr)
            if op == "set":
                value = call[4] if kind == "real" else int(call[4])
                return self.set(c, kind, refs, self.C_TYPES[kind] * 1, value), None
            values = (self.C_TYPES[kind] * 1)()
            status = self.get(c, kind, refs, values)
            return status, (values[0] if kind == "real" else int(values[0]))
        if op == "step":
            return self.step(c, slot.step_time(call), call[3]), None
        if op in ("save", "restore", "ser"):
            return self._state(op, c, slot, call[2]), None
        return getattr(self, op)(c, call), None

    def _state(self, op, c, slot, j):
        if op == "save":
            state = c_void_p(slot.states[j])
            status = getattr(self.dll, self.NAMES["get_state"])(c, byref(state))
            if status == self.OK:
                slot.states[j] = state.value
            return status
        if slot.states[j] is None:
            return None                              # (nothing saved: nothing to call)
        if op == "restore":
            return getattr(self.dll, self.NAMES["set_state"])(c, c_void_p(slot.states[j]))
        size = c_size_t()
        status = getattr(self.dll, self.NAMES["size"])(c, c_void_p(slot.states[j]), byref(size))
        if status != self.OK:
            return status
        data = create_string_buffer(size.value)
        status = getattr(self.dll, self.NAMES["serialize"])(c, c_void_p(slot.states[j]), data,
                                                  size.value)
        if status != self.OK:
            return status
        fresh = c_void_p()
        status = getattr(self.dll, self.NAMES["deserialize"])(c, data, size.value, byref(fresh))
        if status == self.OK:
            self.free_state(c, slot.states[j])
            slot.states[j] = fresh.value
        return status

    def free_state(self, c, state):
        getattr(self.dll, self.NAMES["free_state"])(c, byref(c_void_p(state)))

    def free(self, c):
        getattr(self.dll, self.NAMES["free"])(c)

    def reset(self, c, call):
        return getattr(self.dll, self.NAMES["reset"])(c)

    def term(self, c, call):
        return getattr(self.dll, self.NAMES["term"])(c)

    def exit(self, c, call):
        return getattr(self.dll, self.NAMES["exit"])(c)


_STATE = {"get_state": "GetFMUstate", "set_state": "SetFMUstate", "free_state": "FreeFMUstate",
          "size": "SerializedFMUstateSize", "serialize": "SerializeFMUstate",
          "deserialize": "DeSerializeFMUstate", "free": "FreeInstance", "reset": "Reset",
          "term": "Terminate", "exit": "ExitInitializationMode"}


class Fmi2Calls(_Calls):
    VERSION = 2
    SLAVE = FMU2Slave
    NAMES = {k: "fmi2" + v for k, v in _STATE.items()}
    V, P = c_void_p, POINTER
    TABLE = {"fmi2Instantiate": (V, c_char_p, c_int, c_char_p, c_char_p, V, c_int, c_int),
             "fmi2FreeInstance": (None, V),
             "fmi2SetupExperiment": (c_int, V, c_int, c_double, c_double, c_int, c_double),
             "fmi2EnterInitializationMode": (c_int, V), "fmi2ExitInitializationMode": (c_int, V),
             "fmi2Terminate": (c_int, V), "fmi2Reset": (c_int, V),
             "fmi2CancelStep": (c_int, V),
             "fmi2GetRealOutputDerivatives": (c_int, V, P(c_uint), c_size_t, P(c_int),
                                              P(c_double)),
             "fmi2DoStep": (c_int, V, c_double, c_double, c_int),
             "fmi2GetFMUstate": (c_int, V, P(V)), "fmi2SetFMUstate": (c_int, V, V),
             "fmi2FreeFMUstate": (c_int, V, P(V)),
             "fmi2SerializedFMUstateSize": (c_int, V, V, P(c_size_t)),
             "fmi2SerializeFMUstate": (c_int, V, V, c_char_p, c_size_t),
             "fmi2DeSerializeFMUstate": (c_int, V, c_char_p, c_size_t, P(V))}
    for _kind, _type in (("Real", c_double), ("Integer", c_int), ("Boolean", c_int)):
        TABLE[f"fmi2Get{_kind}"] = (c_int, V, P(c_uint), c_size_t, P(_type))
        TABLE[f"fmi2Set{_kind}"] = (c_int, V, P(c_uint), c_size_t, P(_type))
    KIND_NAMES = {"real": "Real", "int": "Integer", "bool": "Boolean"}

    def __init__(self, path, folder):
        super().__init__(path, folder)
        from fmpy.fmi2 import calloc, free
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(byref(self.callbacks))
        from pathlib import Path
        self.uri = (Path(self.folder) / "resources").as_uri().encode()

    def instantiate(self, name):
        return self.dll.fmi2Instantiate(name.encode(), 1, self.description.guid.encode(),
                                        self.uri, byref(self.callbacks), 0, LOGGING_ON)

    def setup(self, c, call):
        return self.dll.fmi2SetupExperiment(c, 0, 0.0, float(call[2]), 0, 0.0)

    def enter(self, c, call):
        return self.dll.fmi2EnterInitializationMode(c)

    def cancel(self, c, call):
        return self.dll.fmi2CancelStep(c)

    def deriv(self, c, call):
        refs, orders, values = (c_uint * 1)(0), (c_int * 1)(1), (c_double * 1)()
        return self.dll.fmi2GetRealOutputDerivatives(c, refs, 1, orders, values)

    def set(self, c, kind, refs, array, value):
        return getattr(self.dll, f"fmi2Set{self.KIND_NAMES[kind]}")(c, refs, 1, array(value))

    def get(self, c, kind, refs, values):
        return getattr(self.dll, f"fmi2Get{self.KIND_NAMES[kind]}")(c, refs, 1, values)

    def step(self, c, t, h):
        return self.dll.fmi2DoStep(c, t, h, 1)


_LOG3 = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)


class Fmi3Calls(_Calls):
    VERSION = 3
    SLAVE = FMU3Slave
    NAMES = {k: "fmi3" + v.replace("FMUstate", "FMUState").replace("DeSerialize",
                                                                   "Deserialize")
             for k, v in _STATE.items()}
    V, P = c_void_p, POINTER
    C_TYPES = {"real": c_double, "int": c_int, "bool": c_bool}
    TABLE = {"fmi3InstantiateCoSimulation": (V, c_char_p, c_char_p, c_char_p, c_bool, c_bool,
                                             c_bool, c_bool, P(c_uint), c_size_t, V, V, V),
             "fmi3FreeInstance": (None, V),
             "fmi3EnterInitializationMode": (c_int, V, c_bool, c_double, c_double, c_bool,
                                             c_double),
             "fmi3ExitInitializationMode": (c_int, V), "fmi3Terminate": (c_int, V),
             "fmi3Reset": (c_int, V),
             "fmi3GetOutputDerivatives": (c_int, V, P(c_uint), c_size_t, P(c_int), P(c_double),
                                          c_size_t),
             "fmi3DoStep": (c_int, V, c_double, c_double, c_bool, P(c_bool), P(c_bool),
                            P(c_bool), P(c_double)),
             "fmi3GetFMUState": (c_int, V, P(V)), "fmi3SetFMUState": (c_int, V, V),
             "fmi3FreeFMUState": (c_int, V, P(V)),
             "fmi3SerializedFMUStateSize": (c_int, V, V, P(c_size_t)),
             "fmi3SerializeFMUState": (c_int, V, V, c_char_p, c_size_t),
             "fmi3DeserializeFMUState": (c_int, V, c_char_p, c_size_t, P(V))}
    for _kind, _type in (("Float64", c_double), ("Int32", c_int), ("Boolean", c_bool)):
        TABLE[f"fmi3Get{_kind}"] = (c_int, V, P(c_uint), c_size_t, P(_type), c_size_t)
        TABLE[f"fmi3Set{_kind}"] = (c_int, V, P(c_uint), c_size_t, P(_type), c_size_t)
    KIND_NAMES = {"real": "Float64", "int": "Int32", "bool": "Boolean"}

    def __init__(self, path, folder):
        super().__init__(path, folder)
        import os
        self._logger = _LOG3(self._log)
        self.resources = (os.path.join(self.folder, "resources") + os.path.sep).encode()

    def instantiate(self, name):
        return self.dll.fmi3InstantiateCoSimulation(
            name.encode(), self.description.instantiationToken.encode(), self.resources,
            False, bool(LOGGING_ON), False, False, None, 0, None, cast(self._logger, c_void_p),
            None)

    def setup(self, c, call):
        return None                                  # (no such call in FMI 3.0)

    def enter(self, c, call):
        return self.dll.fmi3EnterInitializationMode(c, False, 0.0, float(call[2]), False, 0.0)

    def cancel(self, c, call):
        return None

    def deriv(self, c, call):
        refs, orders, values = (c_uint * 1)(0), (c_int * 1)(1), (c_double * 1)()
        return self.dll.fmi3GetOutputDerivatives(c, refs, 1, orders, values, 1)

    def set(self, c, kind, refs, array, value):
        return getattr(self.dll, f"fmi3Set{self.KIND_NAMES[kind]}")(c, refs, 1, array(value), 1)

    def get(self, c, kind, refs, values):
        return getattr(self.dll, f"fmi3Get{self.KIND_NAMES[kind]}")(c, refs, 1, values, 1)

    def step(self, c, t, h):
        flags = [c_bool() for _ in range(3)]
        last = c_double()
        return self.dll.fmi3DoStep(c, t, h, True, *map(byref, flags), byref(last))
