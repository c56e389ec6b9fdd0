"""A plant stand-in that fails at a chosen time: its doStep returns fmi2Discard from
``fail_at`` on, or raises KeyboardInterrupt from ``interrupt_at`` on (as Python's own
SIGINT handler does when Ctrl-C arrives while the FMU's code runs). Built with plain
pythonfmu (no dependencies declared), for the tests."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status


class FailingPlant(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Vf = self.Vb = 0.0
        self.elevation = self.pitch = self.travel = 0.0
        self.fail_at = 1.0
        self.interrupt_at = 1e9
        for name in ("Vf", "Vb"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in ("elevation", "pitch", "travel"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        for name in ("fail_at", "interrupt_at"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        if current_time >= self.interrupt_at - 1e-9:
            raise KeyboardInterrupt
        if current_time >= self.fail_at - 1e-9:
            self.log(f"failing on purpose at t = {current_time}", status=Fmi2Status.discard)
            return False
        self.elevation += 1e-4 * (self.Vf + self.Vb) * step_size
        return True
