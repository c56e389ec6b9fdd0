"""FMI 3.0 clocks as the master carries them: what an FMU declares (its Clock variables and
the variables they clock) and the clock calls on an instance (fmi3SetClock, fmi3GetClock,
the intervals and shifts). When each clock ticks is the master's (master.clocking);
the interfaces' ways of activating one are in component.py (event mode, model partitions).
docs/clocks.md says what each interface does and what is refused.
"""
import xml.etree.ElementTree as ET
import zipfile
from ctypes import c_double, c_int
from dataclasses import dataclass
from pathlib import Path

from fmpy.fmi3 import fmi3Clock, fmi3ValueReference

from . import bounded

# fmi3IntervalQualifier
NOT_YET_KNOWN, UNCHANGED, CHANGED = 0, 1, 2
TIME_BASED = ("constant", "fixed", "calculated", "tunable", "changing", "countdown")
PERIODIC = ("constant", "fixed", "calculated", "tunable")


@dataclass(frozen=True)
class Clock:
    """One Clock variable of an FMU."""
    name: str
    vr: int
    causality: str               # input, output (local clocks are not the master's)
    variability: str             # intervalVariability: constant, fixed, ..., triggered
    interval: float = None       # intervalDecimal, where the model description gives it
    shift: float = 0.0           # shiftDecimal
    priority: int = 0            # the lower, the earlier among clocks ticking together
    depends_on: tuple = ()       # an output clock's clocks attribute: the clocks it follows

    @property
    def time_based(self):
        return self.variability in TIME_BASED

    @property
    def periodic(self):
        return self.variability in PERIODIC


def _number(value):
    return None if value in (None, "") else float(value)


_ATTRIBUTES = {}             # FMU file version -> attributes(): read once per file version


def attributes(path):
    """{clock name: its XML attributes} of an FMU file's Clock variables: fmpy 0.3.32 does
    not read intervalDecimal, shiftDecimal or priority, so they are read here (once per
    file version: every instance of a run, every run of a campaign, the system check)."""
    st = Path(path).stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    if key not in _ATTRIBUTES:
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(bounded.read_member(z, "modelDescription.xml",
                                                     Path(path).name))
        variables = root.find("ModelVariables")
        _ATTRIBUTES[key] = {el.get("name"): dict(el.attrib) for el in
                            (variables if variables is not None else []) if el.tag == "Clock"}
    return _ATTRIBUTES[key]


def declared(md, path):
    """The FMU's input and output Clock variables, in their model description's order."""
    out = []
    xml = None
    for var in md.modelVariables:
        if var.type != "Clock" or var.causality not in ("input", "output"):
            continue
        if xml is None:
            xml = attributes(path)
        a = xml.get(var.name, {})
        out.append(Clock(
            var.name, var.valueReference, var.causality,
            a.get("intervalVariability") or "triggered",
            _number(a.get("intervalDecimal")), _number(a.get("shiftDecimal")) or 0.0,
            int(a.get("priority") or 0),
            tuple(c.name for c in (getattr(var, "clocks", None) or ()))))
    return out


def variability(var):
    """A Clock variable's intervalVariability (triggered where it gives none)."""
    return getattr(var, "intervalVariability", None) or "triggered"


def has_clocks(md):
    """Whether the FMU declares a Clock or a clocked variable (it then needs event mode in
    co-simulation, FMI 3.0 §4.2.1)."""
    return any(v.type == "Clock" or getattr(v, "clocks", None) for v in md.modelVariables)


def without_event_mode(md, fmu):
    """The refusal of an FMU (named ``fmu``) with clocks whose co-simulation has no event
    mode, which FMI 3.0 §4.2.1 requires of it; None for any other."""
    if has_clocks(md) and not getattr(md.coSimulation, "hasEventMode", False):
        return (f"the FMU {fmu} has clocks but its co-simulation has no event mode "
                "(hasEventMode), which FMI 3.0 requires of an FMU with clocks")
    return None


def clocks_of(var):
    """The names of the clocks a variable is clocked by (() for an unclocked one)."""
    return tuple(c.name for c in (getattr(var, "clocks", None) or ()))


def _refs(clocks):
    return (fmi3ValueReference * len(clocks))(*[c.vr for c in clocks])


def set_clocks(fmu, clocks):
    """fmi3SetClock: the clocks active (event mode: co-simulation, model exchange)."""
    values = (fmi3Clock * len(clocks))(*([True] * len(clocks)))
    return fmu.dll.fmi3SetClock(fmu.component, _refs(clocks), len(clocks), values)


def get_clocks(fmu, clocks):
    """(status, [active?]) of output clocks (fmi3GetClock)."""
    values = (fmi3Clock * len(clocks))()
    status = fmu.dll.fmi3GetClock(fmu.component, _refs(clocks), len(clocks), values)
    return status, [bool(v) for v in values]


def get_intervals(fmu, clocks):
    """(status, intervals, qualifiers) of time-based clocks (fmi3GetIntervalDecimal)."""
    intervals, qualifiers = (c_double * len(clocks))(), (c_int * len(clocks))()
    status = fmu.dll.fmi3GetIntervalDecimal(fmu.component, _refs(clocks), len(clocks),
                                            intervals, qualifiers)
    return status, list(intervals), list(qualifiers)


def set_intervals(fmu, clocks, intervals):
    """fmi3SetIntervalDecimal (fixed and tunable clocks, in initialisation mode)."""
    values = (c_double * len(clocks))(*intervals)
    return fmu.dll.fmi3SetIntervalDecimal(fmu.component, _refs(clocks), len(clocks), values)


def get_shifts(fmu, clocks):
    """(status, shifts) of periodic clocks (fmi3GetShiftDecimal)."""
    shifts = (c_double * len(clocks))()
    status = fmu.dll.fmi3GetShiftDecimal(fmu.component, _refs(clocks), len(clocks), shifts)
    return status, list(shifts)
