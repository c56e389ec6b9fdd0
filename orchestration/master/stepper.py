"""The master's compiled hot path (stepper.c): the same communication points as
``Master``'s Python loop, without a Python call between two FMI calls.

Used where it gives the same results by construction: every output read, every
connection and every other variable recorded (--record) a scalar Real (FMI 2.0 Real, FMI 3.0 Float64: the doubles it keeps; a Float32,
an integer beyond 2^53 or an array would not be exact there), no algebraic loop, each FMU's functions reachable as C pointers (fmpy's
FMU2Slave or FMU3Slave: FMI 2.0 and 3.0 components alike, mixed in one system). Anything
else runs in the Python loop, which remains the reference (the tests compare the two bit
for bit). The library is compiled once per source version into
the cache; without a C compiler the Python loop runs.
"""
import ctypes
import hashlib
from pathlib import Path

import numpy as np

from ..building.toolchain import BuildError, compiler
from ..fmi.values import kind, shape

SOURCE = Path(__file__).with_name("stepper.c")
CHUNK_ROWS = 500          # rows a chunk: what a crash of the process could lose
# stepper.c's call codes (its enum), which the Watch and a chunk's outcome carry
CALL_GET, CALL_SET, CALL_STEP = 1, 2, 3
CALL_END = 4             # the FMU's doStep asked to end the simulation (FMI 3.0)


def fmi_function(version, call):
    """The FMI function (e.g. fmi2DoStep) of a call code in FMI ``version`` (2 or 3)."""
    real = "Float64" if version == 3 else "Real"
    return {CALL_GET: f"fmi{version}Get{real}", CALL_SET: f"fmi{version}Set{real}",
            CALL_STEP: f"fmi{version}DoStep"}[call]


def call_name(component, call):
    """A stepper call code as Component names the call in its messages ("doStep" for the
    step, the FMI function otherwise)."""
    if call == CALL_STEP:
        return "doStep"
    return fmi_function(component.standard.version, call)

_ValueRefs = ctypes.POINTER(ctypes.c_uint)
_Doubles = ctypes.POINTER(ctypes.c_double)


class _Component(ctypes.Structure):
    _fields_ = [("instance", ctypes.c_void_p), ("get_real", ctypes.c_void_p),
                ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("fmi3", ctypes.c_int), ("feedthrough", ctypes.c_int),
                ("n_outputs", ctypes.c_int), ("output_vr", _ValueRefs), ("outputs", _Doubles),
                ("n_inputs", ctypes.c_int), ("input_vr", _ValueRefs),
                ("input_source", ctypes.POINTER(_Doubles)), ("inputs", _Doubles),
                ("n_extras", ctypes.c_int), ("extra_vr", _ValueRefs), ("extras", _Doubles),
                ("n_record", ctypes.c_int), ("record", ctypes.POINTER(_Doubles))]


class Watch(ctypes.Structure):
    """stepper.c's Watch: the point, the component (index in the master's order) and the
    call (CALL_*) under way; a Master given one keeps it current in both loops."""
    _fields_ = [("k", ctypes.c_long), ("component", ctypes.c_int), ("call", ctypes.c_int)]


class _Outcome(ctypes.Structure):
    _fields_ = [("k", ctypes.c_long), ("rows", ctypes.c_long), ("done", ctypes.c_int),
                ("component", ctypes.c_int),
                ("call", ctypes.c_int), ("status", ctypes.c_int),
                ("seconds", ctypes.c_double * 3), ("last_time", ctypes.c_double)]


class Pace(ctypes.Structure):
    """stepper.c's Pace: a paced run's clock (its origin kept across chunks) and the
    arrays, one slot per point, that the C loop fills (pacing.Pacer owns them): each
    point's lateness, computation, slowest doStep, the longest gap in its spin, and when
    the loop came to its wait and its sleep returned (lateness.py's causes)."""
    _fields_ = [("period_ns", ctypes.c_double), ("origin_ns", ctypes.c_longlong),
                ("miss_limit", ctypes.c_double), ("lateness", _Doubles),
                ("compute", _Doubles), ("slowest", ctypes.POINTER(ctypes.c_int)),
                ("slowest_s", _Doubles), ("missed", ctypes.c_long),
                ("spin_ns", ctypes.c_double), ("stall", _Doubles),
                ("arrive", _Doubles), ("woke", _Doubles), ("until", ctypes.c_long)]


_LIBRARY = []


def library():
    """The compiled stepper (cached), or None without a C compiler."""
    if _LIBRARY:
        return _LIBRARY[0]
    if compiler() is None or not SOURCE.is_file():
        return None
    from ..building.toolchain import cached_library
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:12]
    try:
        path = cached_library(f"stepper-{digest}", [SOURCE])
    except (BuildError, OSError):
        return None
    lib = ctypes.CDLL(str(path))
    lib.stepper_run.restype = ctypes.c_int
    lib.stepper_run.argtypes = [ctypes.POINTER(_Component), ctypes.c_int,
                                ctypes.POINTER(ctypes.c_int), ctypes.c_double, ctypes.c_double,
                                ctypes.c_long, ctypes.c_long, ctypes.c_long, _Doubles,
                                ctypes.c_long, ctypes.POINTER(_Outcome),
                                ctypes.POINTER(Watch), ctypes.POINTER(Pace),
                                ctypes.c_double, ctypes.c_double]
    lib.stepper_pacing.restype = ctypes.c_int
    lib.stepper_pacing.argtypes = []
    lib.stepper_probe.restype = ctypes.c_long
    lib.stepper_probe.argtypes = [ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                  ctypes.c_double, _Doubles, _Doubles, _Doubles, ctypes.c_long]
    _LIBRARY.append(lib)
    return lib


def pacing():
    """How the compiled loop paces where it runs: "clock_nanosleep" (an absolute deadline
    on the monotonic clock, Linux), "nanosleep" (a relative sleep re-aimed at the deadline
    where there is no absolute one), or None without the compiled loop."""
    lib = library()
    return None if lib is None else {1: "clock_nanosleep", 2: "nanosleep"}[lib.stepper_pacing()]


def _address(function):
    return ctypes.cast(function, ctypes.c_void_p).value


class CompiledLoop:
    """The stepper set up for one wired Master: arrays made once per run."""

    def __init__(self, master):
        self.lib = library()
        self.watch = master.watch
        names = list(master.components)
        index = {name: i for i, name in enumerate(names)}
        self._keep = []
        self.comps = (_Component * len(names))()
        self.outputs = {}
        for i, name in enumerate(names):
            c = master.components[name]
            outputs = master._outputs[name]
            buffer = (ctypes.c_double * max(1, len(outputs)))()
            self.outputs[name] = buffer
            self._fill(self.comps[i], c, outputs, buffer, master._feedthrough[name])
        for i, name in enumerate(names):
            c = master.components[name]
            inputs = master._inputs[name]              # (input, source, position)
            n = len(inputs)
            vr = (ctypes.c_uint * max(1, n))(*(c.variable(i_).valueReference
                                               for i_, _, _ in inputs))
            sources = (_Doubles * max(1, n))()
            for m, (_, source, position) in enumerate(inputs):
                sources[m] = ctypes.cast(ctypes.byref(self.outputs[source], 8 * position),
                                         _Doubles)
            scratch = (ctypes.c_double * max(1, n))()
            self._keep += [vr, sources, scratch]
            self.comps[i].n_inputs = n
            self.comps[i].input_vr = ctypes.cast(vr, _ValueRefs)
            self.comps[i].input_source = sources
            self.comps[i].inputs = ctypes.cast(scratch, _Doubles)
        for i, name in enumerate(names):
            self._fill_record(self.comps[i], master, name)
        order = [index[group[0]] for group, _ in master._plan]
        self.order = (ctypes.c_int * len(order))(*order)
        self.names = names
        self.row_length = 1 + sum(self.comps[i].n_record for i in range(len(names)))
        self.rows = np.zeros((CHUNK_ROWS, self.row_length))

    def _fill(self, slot, component, outputs, buffer, feedthrough):
        dll = component.instance.dll
        vr = (ctypes.c_uint * max(1, len(outputs)))(*(component.variable(o).valueReference
                                                      for o in outputs))
        self._keep.append(vr)
        version = component.standard.version
        slot.instance = component.instance.component
        slot.get_real = _address(getattr(dll, fmi_function(version, CALL_GET)))
        slot.set_real = _address(getattr(dll, fmi_function(version, CALL_SET)))
        slot.do_step = _address(getattr(dll, fmi_function(version, CALL_STEP)))
        slot.fmi3 = int(version == 3)
        slot.feedthrough = int(feedthrough)
        slot.n_outputs = len(outputs)
        slot.output_vr = ctypes.cast(vr, _ValueRefs)
        slot.outputs = ctypes.cast(buffer, _Doubles)

    def _fill_record(self, slot, master, name):
        """A component's columns of a row: a pointer per column to its value, in the
        outputs' buffer or (a recorded variable that is no output: --record) in the
        buffer of the others, which the loop reads at each recorded point; the picks of
        selection.Rows, a scalar Real each (applicable)."""
        c, outputs = master.components[name], self.outputs[name]
        extra = master._rows.extra.get(name, [])
        vr = (ctypes.c_uint * max(1, len(extra)))(*(c.variable(e).valueReference
                                                    for e in extra))
        values = (ctypes.c_double * max(1, len(extra)))()
        flat = len(master._outputs[name])
        pick = master._rows.pick.get(name, range(flat))
        record = (_Doubles * max(1, len(pick)))()
        for m, i in enumerate(pick):
            buffer, at = (outputs, i) if i < flat else (values, i - flat)
            record[m] = ctypes.cast(ctypes.byref(buffer, 8 * at), _Doubles)
        self._keep += [vr, values, record]
        slot.n_extras, slot.n_record = len(extra), len(pick)
        slot.extra_vr = ctypes.cast(vr, _ValueRefs)
        slot.extras = ctypes.cast(values, _Doubles)
        slot.record = record

    def run(self, start, h, k, n, record_every, pace=None, max_rows=CHUNK_ROWS, stop=None,
            last_h=None):
        """Points k.. until a chunk (``max_rows``, at most CHUNK_ROWS) is full, the end, a
        failure or (``pace``, a Pace) a missed deadline: (outcome, rows). The last step
        is ``last_h``, to ``stop`` (None: h, to start + n h)."""
        stop = start + n * h if stop is None else stop
        last_h = h if last_h is None else last_h
        outcome = _Outcome()
        self.lib.stepper_run(self.comps, len(self.names), self.order, start, h, k, n,
                             record_every, self.rows.ctypes.data_as(_Doubles),
                             min(max_rows, CHUNK_ROWS),
                             ctypes.byref(outcome),
                             ctypes.byref(self.watch) if self.watch is not None else None,
                             ctypes.byref(pace) if pace is not None else None,
                             stop, last_h)
        return outcome, self.rows[:outcome.rows]


def applicable(master):
    """Whether the compiled loop gives the Python loop's results for this wired master."""
    if library() is None or any(is_loop for _, is_loop in master._plan) \
            or not master.coupling.compiled or any(any(t) for t in master._changes.values()) \
            or master._clocked or master.rates.multirate:
        return False                # (clocks and multi-rate: the Python loop)
    for name, c in master.components.items():
        if not hasattr(c.instance, "dll") or c.integrated:
            return False
        variables = [c.variable(o) for o in master._outputs[name]] + \
            [c.variable(i) for i, _, _ in master._inputs[name]] + \
            [c.variable(e) for e in master._rows.extra.get(name, ())]     # (--record)
        if any(kind(v) != "Real" or shape(v) for v in variables):
            return False            # (a Float32 or an integer is not a double; an array
    return True                     # is nValues > nvr)
