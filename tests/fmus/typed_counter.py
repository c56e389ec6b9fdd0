"""A test FMU built by plain pythonfmu with Integer, Boolean, String and Real connectors.
At each doStep, if ``enabled``: count += increment; odd = count is odd;
label = prefix + str(count); y = 2 u. (No dependencies declared: pythonfmu writes none.)"""
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Integer, Real, String


class TypedCounter(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.increment, self.enabled, self.prefix, self.u = 1, True, "n", 0.0
        self.count, self.odd, self.label, self.y = 0, False, "n0", 0.0
        self.register_variable(Integer("increment", causality=Fmi2Causality.input))
        self.register_variable(Boolean("enabled", causality=Fmi2Causality.input))
        self.register_variable(String("prefix", causality=Fmi2Causality.input))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Integer("count", causality=Fmi2Causality.output))
        self.register_variable(Boolean("odd", causality=Fmi2Causality.output))
        self.register_variable(String("label", causality=Fmi2Causality.output))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        if self.enabled:
            self.count += self.increment
        self.odd = self.count % 2 == 1
        self.label = f"{self.prefix}{self.count}"
        self.y = 2.0 * self.u
        return True
