"""Whether an FMU holds the values the master set at the start: read back, compared.

FMI allows a parameter to be set in more than one state, and real FMUs differ in when they
keep it: 20-sim's reset their parameters to the start values in fmi2SetupExperiment, some
recompute a start value during initialisation, some return OK and drop the value. Each is
a run that completes with a wrong result. So the master reads every value it set back
after initialisation (one batched get per type per FMU) and compares; a value the FMU
does not hold is refused by name before any step (failures.IgnoredValueError;
docs/master-and-build.md, 'Start').
"""
from dataclasses import dataclass

from . import values


@dataclass(frozen=True)
class Ignored:
    """A value set that the FMU does not hold: ``set`` and ``read`` as the getter gives
    them (an array's elements flat)."""
    component: str
    variable: str
    set: object
    read: object

    def __str__(self):
        return f"{self.component}.{self.variable}: set {_text(self.set)}, the FMU holds " \
               f"{_text(self.read)}"

    def as_dict(self):
        return {"component": self.component, "variable": self.variable,
                "set": _json(self.set), "read": _json(self.read)}


def _scalar(v):
    return v[0] if isinstance(v, list) and len(v) == 1 else v


def _text(v):
    v = _scalar(v)
    return v.hex() if isinstance(v, bytes) else repr(v) if isinstance(v, str) else f"{v}"


def _json(v):
    v = _scalar(v)
    if isinstance(v, list):
        return [x.hex() if isinstance(x, bytes) else x for x in v]
    return v.hex() if isinstance(v, bytes) else v


def lost(component, set_values):
    """The values of ``set_values`` ({variable: value}) that the component's FMU does not
    hold now, as Ignored; one read of all of them (a batched get per type)."""
    names = list(set_values)
    if not names:
        return []
    got = component.reader(names)()
    out, position = [], 0
    for name in names:
        var = component.variable(name)
        n = values.size(var)
        read, want = list(got[position:position + n]), values.as_read(var, set_values[name])
        position += n
        if not all(map(values.same_value, read, want)):
            out.append(Ignored(component.name, name, want, read))
    return out


def settable_in_initialization(var):
    """Whether FMI allows the variable to be set in initialisation mode (FMI 2.0 §2.2.7
    table, FMI 3.0 §2.3.2): an input, or a variable that is not a constant and whose
    initial is exact (a parameter's default)."""
    initial = var.initial or ("exact" if var.causality in ("parameter", "structuralParameter")
                              else None)
    return var.causality == "input" or (var.variability != "constant" and initial == "exact")


__all__ = ["Ignored", "lost", "settable_in_initialization"]
