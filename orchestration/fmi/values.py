"""Batched value access of every type, FMI 2.0 and 3.0, scalars and arrays, on arrays
made once.

The master reads all outputs of a component and writes all its connected inputs at each
communication point. Calling the FMU's own fmi2Get/Set<Type> (fmi3Get/Set<Type>) on
preallocated ctypes arrays saves fmpy's per-call array building (about 40 % of a call's
cost); a component whose variables are all Real (ours) gets one call and a plain list
copy. Values come back as Python numbers: Real and Float32 as float (a Float32 is the
single-precision value, exactly, as a double), every integer type and Enumeration as an
exact int (a UInt64 beyond 2^53 too), Boolean as 0 or 1 (as FMI 2.0's fmi2Boolean is),
String as str, Binary as bytes.

The two standards are one set of *kinds* to the rest of the master: FMI 3.0's Float64 is
FMI 2.0's Real, Int32 is Integer, an Enumeration (Int64 based in FMI 3.0) is an
Enumeration; Boolean and String are themselves; FMI 3.0's other types (Float32, Int8,
UInt8, Int16, UInt16, UInt32, Int64, UInt64, Binary) are kinds of their own name.

An array (a variable with ``<Dimension>``, of fixed size or sized by a structural
parameter's start value) is its elements, row-major (the order FMI 3.0 §2.2.6.3 gives
them in a getter's values), named ``name[i]`` or ``name[i,j]`` counting from 1: a batch's
values are flat, one per element, and an FMI 3.0 getter or setter is called with nvr
value references and nValues elements. A Clock is not a value: clock connections join
clocks (master.clocking); a clocked variable is a value like another, read and set by
the master only while its clock is active.
"""
import ctypes
from ctypes import (c_bool, c_char_p, c_double, c_float, c_int, c_int8, c_int16, c_int32,
                    c_int64, c_size_t, c_uint, c_uint8, c_uint16, c_uint32, c_uint64,
                    c_void_p)
from itertools import product
from math import prod

# modelDescription type -> kind (FMI 2.0 names where FMI 2.0 has the type, which the
# recorders and SSP files use; FMI 3.0's own names otherwise)
KIND = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int32": "Integer",
        "Enumeration": "Enumeration", "Boolean": "Boolean", "String": "String",
        **{t: t for t in ("Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64",
                          "UInt64", "Binary")}}
_FMI3_ONLY = {"Float32": c_float, "Int8": c_int8, "UInt8": c_uint8, "Int16": c_int16,
              "UInt16": c_uint16, "UInt32": c_uint32, "Int64": c_int64, "UInt64": c_uint64,
              "Binary": c_void_p}
# (FMI major version, kind) -> (the FMI function suffix, its C value type)
ACCESS = {(2, "Real"): ("Real", c_double), (2, "Integer"): ("Integer", c_int),
          (2, "Enumeration"): ("Integer", c_int), (2, "Boolean"): ("Boolean", c_int),
          (2, "String"): ("String", c_char_p),
          (3, "Real"): ("Float64", c_double), (3, "Integer"): ("Int32", c_int32),
          (3, "Enumeration"): ("Int64", c_int64), (3, "Boolean"): ("Boolean", c_bool),
          (3, "String"): ("String", c_char_p),
          **{(3, k): (k, c_type) for k, c_type in _FMI3_ONLY.items()}}
CONNECTOR_TYPES = ("Float64, Float32, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, "
                   "UInt64, Boolean, String, Binary or Enumeration (FMI 2.0: Real, Integer, "
                   "Boolean, String, Enumeration)")
# the values an integer kind holds (an FMI 3.0 Enumeration is Int64 based, FMI 2.0's int)
RANGES = {"Integer": (-2**31, 2**31 - 1), "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1),
          "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1), "UInt32": (0, 2**32 - 1),
          "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1),
          "Enumeration": (-2**63, 2**63 - 1)}
FLOATS = ("Real", "Float32")


def _integer(var_kind):
    """The conversion of a value to an exact int of the kind's range: ctypes would wrap
    300 into an Int8 without a word, and a float only where it is a whole number (a
    UInt64 must not pass through a double)."""
    low, high = RANGES[var_kind]

    def to_int(value):
        if isinstance(value, (str, bytes)) or not float(value).is_integer():
            raise ValueError(f"{value!r} is not an integer")
        value = int(value)
        if not low <= value <= high:
            raise ValueError(f"{value} is outside the {var_kind} range {low} .. {high}")
        return value
    return to_int


def _to_binary(value):
    """bytes of a Binary value: bytes as they are, text as hex (FMI 3.0's start syntax)."""
    return bytes(value) if isinstance(value, (bytes, bytearray)) else bytes.fromhex(value)


# What a value of a kind becomes on its way in (to C) and out (to Python).
_TO_C = {"Real": float, "Float32": float, "Boolean": lambda v: 1 if v else 0,
         "String": lambda v: str(v).encode(), "Binary": _to_binary,
         **{k: _integer(k) for k in RANGES}}
_FROM_C = {"Real": None, "Float32": None, "Boolean": lambda v: 1 if v else 0,
           "String": lambda v: (v or b"").decode(errors="replace"), "Binary": None,
           **dict.fromkeys(RANGES, None)}


def major(model_description):
    """2 or 3, from the model description's fmiVersion."""
    return int(str(model_description.fmiVersion).split(".")[0])


def kind(var):
    """The variable's kind (Real, Integer, Enumeration, Boolean, String, or an FMI 3.0
    type's own name), None if the master does not exchange its type (Clock)."""
    return KIND.get(var.type)


def unsupported(var):
    """Why the variable cannot be a connector of the master (None if it can)."""
    if var.type == "Clock":
        return "a Clock (it connects to clocks only, and is recorded as its ticks)"
    if kind(var) is None:
        return f"of type {var.type}; connectors are {CONNECTOR_TYPES}"
    if getattr(var, "dimensions", None) and None in (shape(var) or (None,)):
        return "an array whose size is not known from the model description"
    return None


def shape(var):
    """The array's dimensions (fixed ones, or a structural parameter's start value, as
    fmpy resolves them); () for a scalar."""
    if not getattr(var, "dimensions", None):
        return ()
    return tuple(getattr(var, "shape", None) or ())


def size(var):
    """How many values the variable is: 1 for a scalar, its elements for an array."""
    return prod(shape(var)) if shape(var) else 1


def element_names(var):
    """The names of the variable's values: ``name`` for a scalar, ``name[i]`` (1-D) or
    ``name[i,j]`` (2-D, ...) counting from 1, row-major, for an array."""
    dims = shape(var)
    if not dims:
        return [var.name]
    return [f"{var.name}[{','.join(str(i + 1) for i in index)}]"
            for index in product(*(range(d) for d in dims))]


def compatible(a, b):
    """Whether an output of type a may feed an input of type b (either standard's type
    names): the same kind, as FMI and SSP connect variables of one type (SSP 2.0 gives no
    conversion between its types), and, as before FMI 3.0, an Enumeration and an
    Integer/Int32 either way (both are integers; ``narrowing`` checks the width)."""
    ka, kb = KIND.get(a), KIND.get(b)
    integers = ("Integer", "Enumeration")
    return ka is not None and (ka == kb or (ka in integers and kb in integers))


def mismatch(out_var, in_var):
    """Why an output cannot feed an input for their types or shapes (None if it can)."""
    if not compatible(out_var.type, in_var.type):
        return (f"types do not match: {out_var.type} output, {in_var.type} input (a "
                "connection joins one type; only Enumeration and Integer/Int32 mix)")
    if shape(out_var) != shape(in_var):
        def dims(var):
            return "x".join(map(str, shape(var))) or "a scalar"
        return (f"shapes do not match: {dims(out_var)} output, {dims(in_var)} input "
                "(arrays are connected whole, element by element)")
    return None


def narrowing(out_var, out_version, in_var, in_version):
    """Why an output of one standard cannot feed an input of the other without losing
    values (None if it can): an FMI 3.0 Enumeration is 64 bits wide, an Integer or Int32
    32; it may feed one only if every item it declares fits."""
    source = ACCESS[out_version, kind(out_var)][1]
    target = ACCESS[in_version, kind(in_var)][1]
    if source is not c_int64 or target not in (c_int, c_int32):
        return None
    items = getattr(getattr(out_var, "declaredType", None), "items", None) or []
    wide = [item.name for item in items if not -2**31 <= int(item.value) < 2**31]
    if items and not wide:
        return None
    what = (f"its items {', '.join(wide)} do not fit" if wide
            else "it declares no items to show that its values fit")
    return f"a 64-bit Enumeration into a 32-bit {in_var.type}: {what}"


def from_text(var, text):
    """A value of the variable's type from text (``--set``): a number, true/false, hex for
    Binary, the text itself for a String; an array's elements separated by spaces, as an
    FMI 3.0 start attribute gives them. Raises ValueError saying what is wrong."""
    var_kind = kind(var)
    if not shape(var):
        return _scalar_from_text(var_kind, text)
    items = text.split()
    if len(items) != size(var):
        raise ValueError(f"{var.name} has {size(var)} elements "
                         f"({'x'.join(map(str, shape(var)))}), the value {len(items)}")
    return [_scalar_from_text(var_kind, item) for item in items]


def _scalar_from_text(var_kind, text):
    if var_kind == "String":
        return text
    if var_kind == "Boolean":
        if text.lower() not in ("true", "false", "1", "0"):
            raise ValueError(f"{text!r} is not true, false, 1 or 0")
        return text.lower() in ("true", "1")
    if var_kind in RANGES:
        return _TO_C[var_kind](int(text))
    if var_kind == "Binary":
        return bytes.fromhex(text)
    value = float(text)
    if value != value or value in (float("inf"), float("-inf")):
        raise ValueError(f"{text!r} is not a finite number")
    return value


def unfit(var, value):
    """Why ``value`` (a Python value: a set value, an SSP parameter's) cannot be given to
    the variable (None if it can): the wrong kind of value, an integer out of its type's
    range, an array value of another length."""
    if shape(var):
        if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
            return f"{var.name} is an array of {size(var)} elements; one value given"
        if len(value) != size(var):
            return f"{var.name} has {size(var)} elements, the value {len(value)}"
        return next(filter(None, (_unfit_scalar(kind(var), v) for v in value)), None)
    return _unfit_scalar(kind(var), value)


_PYTHON_TYPES = {"Real": (int, float), "Float32": (int, float), "Boolean": (bool, int),
                 "String": (str,), "Binary": (bytes, bytearray, str),
                 **dict.fromkeys(RANGES, (int, float))}


def _unfit_scalar(var_kind, value):
    if not isinstance(value, _PYTHON_TYPES[var_kind]) or (
            var_kind in FLOATS + tuple(RANGES) and isinstance(value, str)):
        return f"not a {var_kind} value"
    try:
        _TO_C[var_kind](value)
    except (TypeError, ValueError) as error:
        return str(error)
    return None


def as_read(var, value):
    """The values a getter gives back for ``value`` set to the variable, flat (an array's
    elements row-major): what the FMU holds if it kept the value. A Float32 as its
    single-precision value, an integer or Enumeration as an int, a Boolean as 1 or 0, a
    String as str, a Binary as bytes."""
    var_kind = kind(var)
    items = list(value) if shape(var) else [value]
    to_c, from_c = _TO_C[var_kind], _FROM_C[var_kind]
    out = []
    for item in items:
        v = to_c(item)
        if var_kind == "Float32":
            v = c_float(v).value
        out.append(v if from_c is None or var_kind == "String" else from_c(v))
    return [v.decode(errors="replace") if var_kind == "String" else v for v in out]


def same_value(a, b):
    """Whether a value read back is the value set: equal, or both NaN."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)


def function_name(version, direction, var_kind):
    """fmi2GetReal, fmi3SetFloat64, ...: the FMI function of a kind in a standard."""
    return f"fmi{version}{direction}{ACCESS[version, var_kind][0]}"


class _Group:
    """The variables of one batch that one FMI function reads or writes: their value
    references, a buffer of all their elements, and where each element sits in the
    batch's flat values. Its ``args`` are the call's arguments, made once: FMI 2.0's
    (instance, vr, nvr, values), FMI 3.0's (instance, vr, nvr, values, nValues), and
    for Binary (instance, vr, nvr, valueSizes, values, nValues)."""

    def __init__(self, dll, instance, version, direction, var_kind, members):
        self.name = function_name(version, direction, var_kind)
        self.call = getattr(dll, self.name)
        self.kind = var_kind
        self.positions = [p for _, positions in members for p in positions]
        n, count = len(members), len(self.positions)
        self.count = count
        vr = (c_uint * n)(*(v for v, _ in members))
        c_type = ACCESS[version, var_kind][1]
        if var_kind == "Binary" and direction == "Set":
            c_type = c_char_p              # (it keeps the bytes it points to alive)
        self.buffer = (c_type * count)()
        self.convert = (_TO_C if direction == "Set" else _FROM_C)[var_kind]
        if var_kind == "Binary":
            self.sizes = (c_size_t * count)()
            binaries = ctypes.cast(self.buffer, ctypes.POINTER(ctypes.POINTER(c_uint8)))
            self.args = (instance, vr, n, self.sizes, binaries, count)
        elif version == 2:
            self.args = (instance, vr, n, self.buffer)
        else:
            self.args = (instance, vr, n, self.buffer, count)

    def read(self, check, values):
        """Call the getter; put its values into ``values`` at their positions."""
        status = self.call(*self.args)
        if status:
            check(self.name, status)
        if self.kind == "Binary":
            got = [ctypes.string_at(p, s) if p else b""
                   for p, s in zip(self.buffer, self.sizes)]
        else:
            got = self.buffer if self.convert is None else map(self.convert, self.buffer)
        for position, value in zip(self.positions, got):
            values[position] = value

    def write(self, check, values):
        """Fill the buffer from ``values`` at their positions; call the setter."""
        convert, buffer = self.convert, self.buffer
        for i, position in enumerate(self.positions):
            buffer[i] = value = convert(values[position])
            if self.kind == "Binary":
                self.sizes[i] = len(value)
        status = self.call(*self.args)
        if status:
            check(self.name, status)


def _groups(dll, instance, variables, direction, version):
    """One _Group per FMI function the variables need, in their order of first use."""
    by_kind, position = {}, 0
    for var in variables:
        n = size(var)
        by_kind.setdefault(kind(var), []).append(
            (var.valueReference, range(position, position + n)))
        position += n
    return [_Group(dll, instance, version, direction, var_kind, members)
            for var_kind, members in by_kind.items()], position


def reader(dll, instance, variables, check, version=2):
    """A function returning the current values of ``variables`` (in their order, an
    array's elements in its place); ``check(function, status)`` raises for a failed
    call."""
    groups, count = _groups(dll, instance, variables, "Get", version)
    if len(groups) == 1 and groups[0].convert is None and groups[0].kind != "Binary":
        group = groups[0]              # one type that needs no conversion: Real, ...
        call, args, buffer, name = group.call, group.args, group.buffer, group.name
        if group.positions == list(range(count)):
            def read_one_type():
                status = call(*args)
                if status:
                    check(name, status)
                return buffer[:]
            return read_one_type

    def read():
        values = [None] * count
        for group in groups:
            group.read(check, values)
        return values
    return read


def writer(dll, instance, variables, check, version=2):
    """A function setting ``variables`` from a sequence of values (in their order, an
    array's elements in its place)."""
    groups, _ = _groups(dll, instance, variables, "Set", version)
    if len(groups) == 1 and groups[0].convert is float:        # all Real or Float32
        group = groups[0]
        call, args, buffer, name = group.call, group.args, group.buffer, group.name

        def write_floats(values):
            buffer[:] = values
            status = call(*args)
            if status:
                check(name, status)
        return write_floats

    def write(values):
        for group in groups:
            group.write(check, values)
    return write
