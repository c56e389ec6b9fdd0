"""typed_counter.py for FMI 3.0, built by pythonfmu3: Int32, Boolean, String, Float64 and
Enumeration connectors. At each doStep, if ``enabled``: count += increment; odd = count is
odd; label = prefix + str(count); y = 2 u; last_mode = mode (an Enumeration). No
dependencies declared: pythonfmu3 writes none.

pythonfmu3 0.3.4's Enumeration is not one of its array-capable variables, yet its own
Int64 getter reads ``dimensions`` (the build fails with AttributeError) and its setter
calls ``size`` (fmi3SetInt64 fails): ``_enumeration`` gives it both, as for a scalar."""
from enum import Enum

from pythonfmu3 import (Boolean, Enumeration, EnumerationType, Fmi3Causality, Fmi3Slave,
                        Fmi3Variability, Float64, Int32, String)


class Phase(Enum):
    rising = 1
    holding = 2
    falling = 3


def _enumeration(name, causality):
    var = Enumeration(name, causality=causality, variability=Fmi3Variability.discrete)
    var.dimensions = []
    var.size = lambda variables: 1
    return var


class TypedCounter3(Fmi3Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.increment, self.enabled, self.prefix, self.u, self.mode = 1, True, "n", 0.0, 1
        self.count, self.odd, self.label, self.y, self.last_mode = 0, False, "n0", 0.0, 1
        phase = EnumerationType("Phase", values=Phase)
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        for causality, names in ((Fmi3Causality.input, ("increment", "enabled", "prefix", "u",
                                                        "mode")),
                                 (Fmi3Causality.output, ("count", "odd", "label", "y",
                                                         "last_mode"))):
            for name, kind in zip(names, (Int32, Boolean, String, Float64, Enumeration)):
                if kind is Enumeration:
                    self.register_variable(_enumeration(name, causality), var_type=phase)
                elif kind is Float64:
                    self.register_variable(Float64(name, causality=causality))
                else:
                    self.register_variable(kind(name, causality=causality,
                                                variability=Fmi3Variability.discrete))

    def do_step(self, current_time, step_size):
        if self.enabled:
            self.count += self.increment
        self.odd = self.count % 2 == 1
        self.label = f"{self.prefix}{self.count}"
        self.y = 2.0 * self.u
        self.last_mode = self.mode
        return True
