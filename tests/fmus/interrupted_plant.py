"""A plant stand-in whose doStep raises KeyboardInterrupt at ``interrupt_at``, as Python's
own SIGINT handler does when Ctrl-C arrives while the FMU's code runs. Built with plain
pythonfmu, for the tests."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class InterruptedPlant(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Vf = self.Vb = 0.0
        self.elevation = self.pitch = self.travel = 0.0
        self.interrupt_at = 1.0
        for name in ("Vf", "Vb"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in ("elevation", "pitch", "travel"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self.register_variable(Real("interrupt_at", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        if current_time >= self.interrupt_at - 1e-9:
            raise KeyboardInterrupt
        self.elevation += 1e-4 * (self.Vf + self.Vb) * step_size
        return True
