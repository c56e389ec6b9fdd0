"""Batched FMI 2.0 value access of every type, on arrays made once.

The master reads all outputs of a component and writes all its connected inputs at each
communication point. Calling the FMU's own fmi2Get/Set<Type> on preallocated ctypes
arrays saves fmpy's per-call array building (about 40 % of a call's cost); a component
whose variables are all Real (ours) gets one call and a plain list copy. Values come back
as Python numbers: Real as float, Integer and Enumeration as int, Boolean as 0 or 1 (as
FMI's fmi2Boolean is), String as str.
"""
from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2String, fmi2ValueReference

# modelDescription type -> (the FMI function suffix, its C value type)
FMI_TYPES = {"Real": ("Real", fmi2Real), "Integer": ("Integer", fmi2Integer),
             "Enumeration": ("Integer", fmi2Integer), "Boolean": ("Boolean", fmi2Boolean),
             "String": ("String", fmi2String)}

# What a value of a type becomes on its way in (to C) and out (to Python).
_TO_C = {"Real": float, "Integer": int, "Boolean": lambda v: 1 if v else 0,
         "String": lambda v: str(v).encode()}
_FROM_C = {"Real": None, "Integer": None, "Boolean": lambda v: 1 if v else 0,
           "String": lambda v: (v or b"").decode(errors="replace")}


def compatible(a, b):
    """Whether an output of type a may feed an input of type b (FMI 2.0 types)."""
    return FMI_TYPES[a][0] == FMI_TYPES[b][0]


def _groups(dll, variables, direction):
    """Per FMI type: (function, count, value references, buffer, positions, conversion)."""
    by_type = {}
    for position, var in enumerate(variables):
        by_type.setdefault(FMI_TYPES[var.type][0], []).append((position, var.valueReference))
    groups = []
    for kind, members in by_type.items():
        n = len(members)
        c_type = FMI_TYPES[kind][1]
        groups.append((f"fmi2{direction}{kind}", getattr(dll, f"fmi2{direction}{kind}"), n,
                       (fmi2ValueReference * n)(*(vr for _, vr in members)), (c_type * n)(),
                       [p for p, _ in members], (_TO_C if direction == "Set" else _FROM_C)[kind]))
    return groups


def reader(dll, instance, variables, check):
    """A function returning the current values of ``variables`` (in their order);
    ``check(function, status)`` raises for a failed call."""
    groups = _groups(dll, variables, "Get")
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


def writer(dll, instance, variables, check):
    """A function setting ``variables`` from a sequence of values (in their order)."""
    groups = _groups(dll, variables, "Set")
    if len(groups) == 1 and groups[0][0] == "fmi2SetReal":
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
