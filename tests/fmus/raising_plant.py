"""A plant stand-in built by plain pythonfmu (not our build step) that raises a Python
exception where ``fail_in`` says: 1 in doStep, 2 in exitInitializationMode, 3 in the
getter of ``elevation``; from ``fail_at`` on. pythonfmu 0.7's own binary reports every
exception as fmi2Fatal, so this is how a vendor FMU's fatal error reaches our master."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class RaisingPlant(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Vf = self.Vb = 0.0
        self.pitch = self.travel = 0.0
        self.height = 0.0
        self.time = 0.0
        self.fail_in = 0
        self.fail_at = 1.0
        for name in ("Vf", "Vb"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.register_variable(Real("elevation", causality=Fmi2Causality.output,
                                    getter=self.elevation))
        for name in ("pitch", "travel"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self.register_variable(Integer("fail_in", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed))
        self.register_variable(Real("fail_at", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))

    def elevation(self):
        if self.fail_in == 3 and self.time >= self.fail_at - 1e-9:
            raise RuntimeError(f"elevation sensor lost at t = {self.time:g}")
        return self.height

    def exit_initialization_mode(self):
        if self.fail_in == 2:
            raise RuntimeError("no calibration data")

    def do_step(self, current_time, step_size):
        if self.fail_in == 1 and current_time >= self.fail_at - 1e-9:
            raise RuntimeError(f"rotor model diverged at t = {current_time:g}")
        self.height += 1e-4 * (self.Vf + self.Vb) * step_size
        self.time = current_time + step_size
        return True
