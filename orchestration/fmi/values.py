"""Batched value access of every type, FMI 2.0 and 3.0, on arrays made once.

The master reads all outputs of a component and writes all its connected inputs at each
communication point. Calling the FMU's own fmi2Get/Set<Type> (fmi3Get/Set<Type>) on
preallocated ctypes arrays saves fmpy's per-call array building (about 40 % of a call's
cost); a component whose variables are all Real (ours) gets one call and a plain list
copy. Values come back as Python numbers: Real as float, Integer and Enumeration as int,
Boolean as 0 or 1 (as FMI 2.0's fmi2Boolean is), String as str.

The two standards are one set of *kinds* to the rest of the master: FMI 3.0's Float64 is
FMI 2.0's Real, Int32 is Integer, an Enumeration (Int64 based in FMI 3.0) is an
Enumeration; Boolean and String are themselves. Other FMI 3.0 types (Float32, the other
integers, Binary, Clock) and arrays (``<Dimension>``) are not connectors of ours:
``unsupported`` says why, and the system check refuses them by name. FMI 3.0's getters
and setters take the number of values as well (nValues); for scalars it equals nvr.
"""
from ctypes import c_bool, c_char_p, c_double, c_int, c_int32, c_int64, c_uint

# modelDescription type -> kind (FMI 2.0 names, which the recorders and SSP files use)
KIND = {"Real": "Real", "Float64": "Real", "Integer": "Integer", "Int32": "Integer",
        "Enumeration": "Enumeration", "Boolean": "Boolean", "String": "String"}
# (FMI major version, kind) -> (the FMI function suffix, its C value type)
ACCESS = {(2, "Real"): ("Real", c_double), (2, "Integer"): ("Integer", c_int),
          (2, "Enumeration"): ("Integer", c_int), (2, "Boolean"): ("Boolean", c_int),
          (2, "String"): ("String", c_char_p),
          (3, "Real"): ("Float64", c_double), (3, "Integer"): ("Int32", c_int32),
          (3, "Enumeration"): ("Int64", c_int64), (3, "Boolean"): ("Boolean", c_bool),
          (3, "String"): ("String", c_char_p)}
CONNECTOR_TYPES = "Float64, Int32, Enumeration, Boolean or String"

# What a value of a kind becomes on its way in (to C) and out (to Python).
_TO_C = {"Real": float, "Integer": int, "Enumeration": int,
         "Boolean": lambda v: 1 if v else 0, "String": lambda v: str(v).encode()}
_FROM_C = {"Real": None, "Integer": None, "Enumeration": None,
           "Boolean": lambda v: 1 if v else 0,
           "String": lambda v: (v or b"").decode(errors="replace")}


def major(model_description):
    """2 or 3, from the model description's fmiVersion."""
    return int(str(model_description.fmiVersion).split(".")[0])


def kind(var):
    """The variable's kind (Real, Integer, Enumeration, Boolean, String), None if the
    master does not connect its type."""
    return KIND.get(var.type)


def unsupported(var):
    """Why the variable cannot be a connector of the master (None if it can)."""
    if getattr(var, "dimensions", None):
        return f"an array ({len(var.dimensions)} <Dimension>); connectors are scalars"
    if kind(var) is None:
        return f"of type {var.type}; connectors are {CONNECTOR_TYPES}"
    return None


def compatible(a, b):
    """Whether an output of type a may feed an input of type b (either standard's type
    names): same kind, and an Enumeration may feed an Integer and back."""
    ka, kb = KIND.get(a), KIND.get(b)
    integers = ("Integer", "Enumeration")
    return ka is not None and (ka == kb or (ka in integers and kb in integers))


def narrowing(out_var, out_version, in_var, in_version):
    """Why an output of one standard cannot feed an input of the other without losing
    values (None if it can): an FMI 3.0 Enumeration is 64 bits wide, an Integer or Int32
    32; it may feed one only if every item it declares fits."""
    source = ACCESS[out_version, kind(out_var)][1]
    target = ACCESS[in_version, kind(in_var)][1]
    if source is not c_int64 or target in (c_int64, c_double, c_bool, c_char_p):
        return None
    items = getattr(getattr(out_var, "declaredType", None), "items", None) or []
    wide = [item.name for item in items if not -2**31 <= int(item.value) < 2**31]
    if items and not wide:
        return None
    what = (f"its items {', '.join(wide)} do not fit" if wide
            else "it declares no items to show that its values fit")
    return f"a 64-bit Enumeration into a 32-bit {in_var.type}: {what}"


def function_name(version, direction, var_kind):
    """fmi2GetReal, fmi3SetFloat64, ...: the FMI function of a kind in a standard."""
    return f"fmi{version}{direction}{ACCESS[version, var_kind][0]}"


def _function(dll, version, direction, var_kind):
    """The FMU's C function, called as FMI 2.0's (instance, vr, nvr, values)."""
    call = getattr(dll, function_name(version, direction, var_kind))
    if version == 2:
        return call
    return lambda instance, vr, n, values: call(instance, vr, n, values, n)


def _groups(dll, variables, direction, version):
    """Per C function: (name, function, count, value references, buffer, positions,
    conversion)."""
    by_function = {}
    for position, var in enumerate(variables):
        name = function_name(version, direction, kind(var))
        by_function.setdefault(name, (kind(var), []))[1].append((position, var.valueReference))
    groups = []
    for name, (var_kind, members) in by_function.items():
        n = len(members)
        c_type = ACCESS[version, var_kind][1]
        groups.append((name, _function(dll, version, direction, var_kind), n,
                       (c_uint * n)(*(vr for _, vr in members)), (c_type * n)(),
                       [p for p, _ in members],
                       (_TO_C if direction == "Set" else _FROM_C)[var_kind]))
    return groups


def reader(dll, instance, variables, check, version=2):
    """A function returning the current values of ``variables`` (in their order);
    ``check(function, status)`` raises for a failed call."""
    groups = _groups(dll, variables, "Get", version)
    if len(groups) == 1 and groups[0][6] is None:         # all Real or all Integer
        name, call, n, vr, buf, _, _ = groups[0]

        def read_one_type():
            status = call(instance, vr, n, buf)
            if status:
                check(name, status)
            return buf[:]
        return read_one_type
    count = len(variables)

    def read():
        values = [None] * count
        for name, call, n, vr, buf, positions, convert in groups:
            status = call(instance, vr, n, buf)
            if status:
                check(name, status)
            for position, value in zip(positions, buf):
                values[position] = convert(value) if convert else value
        return values
    return read


def writer(dll, instance, variables, check, version=2):
    """A function setting ``variables`` from a sequence of values (in their order)."""
    groups = _groups(dll, variables, "Set", version)
    if len(groups) == 1 and groups[0][6] is float:        # all Real
        name, call, n, vr, buf, _, _ = groups[0]

        def write_reals(values):
            buf[:] = values
            status = call(instance, vr, n, buf)
            if status:
                check(name, status)
        return write_reals

    def write(values):
        for name, call, n, vr, buf, positions, convert in groups:
            for i, position in enumerate(positions):
                buf[i] = convert(values[position])
            status = call(instance, vr, n, buf)
            if status:
                check(name, status)
    return write
