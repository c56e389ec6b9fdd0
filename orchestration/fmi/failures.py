"""What goes wrong with an FMU, as the rest of the package sees it: ``ComponentError``
(a failed FMI call or a failed use of an FMU, naming the component, the call and the
FMU's own message), its two kinds that are not the FMU's fault (``IgnoredValueError``:
values the FMU does not hold, bad input; ``SimulationEnded``: the FMU ended the run), and
``fmu_message``, an FMU's log line as one line. Apart from ``component``, because the
master, the system and the command line name these errors without holding an instance.
"""
import re

from ..errors import HeliCosimError
from .standards import DISCARD, ERROR, FATAL

__all__ = ["ComponentError", "IgnoredValueError", "SimulationEnded", "fmu_message"]


class ComponentError(HeliCosimError, RuntimeError):
    """An FMU or its use failed; the message names the component and what failed."""

    def __init__(self, message, status=ERROR):
        super().__init__(message)
        self.status = status

    @property
    def fatal(self):
        return self.status == FATAL


class IgnoredValueError(ComponentError):
    """FMUs do not hold values the master set (held.Ignored): bad input for the run,
    reported before any step (exit 2)."""

    def __init__(self, ignored):
        self.ignored = list(ignored)
        first, more = self.ignored[0], len(self.ignored) - 1
        also = f" (and {more} more: {'; '.join(map(str, self.ignored[1:4]))}" \
               f"{'; ...' if more > 3 else ''})" if more else ""
        super().__init__(f"{first} after initialisation{also}; no step was taken "
                         "(--allow-ignored-values runs it anyway, for an FMU known to "
                         "recompute a value)")


class SimulationEnded(ComponentError):
    """An FMU ended the simulation (FMI 2.0: fmi2Discard from doStep with fmi2Terminated
    true; FMI 3.0: terminateSimulation from fmi3DoStep or fmi3UpdateDiscreteStates): the
    end of the run, not a failure. ``reached``: the FMU got to the end of the step it was
    asked (or the point, for an event), so that point is recorded before the run ends;
    ``at``: the time it reached (fmi2LastSuccessfulTime, lastSuccessfulTime)."""

    def __init__(self, component, call, at, reached, how):
        self.component, self.call, self.at, self.reached, self.how = \
            component, call, at, reached, how
        super().__init__(f"{component}: the FMU ended the simulation in its {call} at "
                         f"t = {at:g} s ({how})", DISCARD)

    def as_dict(self):
        """For the summary: who ended the run, in which call, when, and how it said so."""
        return {"component": self.component, "call": self.call, "at_s": self.at,
                "signal": self.how}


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

