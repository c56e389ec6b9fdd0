"""A vendor-style plant stand-in (plain pythonfmu, no dependencies declared) that
misbehaves only for some parameter values, as a user's plant meets a campaign's draws:
from ``at`` seconds on, ``mode`` 1 crashes its process (SIGSEGV), 2 hangs in doStep,
3 exits the process (status 3), 4 aborts it (SIGABRT); 0 behaves."""
import os
import signal
import time

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class MisbehavingPlant(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Vf = self.Vb = 0.0
        self.elevation = self.pitch = self.travel = 0.0
        self.mode = 0
        self.at = 0.5
        for name in ("Vf", "Vb"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in ("elevation", "pitch", "travel"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self.register_variable(Integer("mode", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed))
        self.register_variable(Real("at", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        if current_time >= self.at - 1e-9:
            if self.mode == 1:
                os.kill(os.getpid(), signal.SIGSEGV)
            elif self.mode == 2:
                time.sleep(3600)
            elif self.mode == 3:
                os._exit(3)
            elif self.mode == 4:
                os.abort()
        self.elevation += 1e-4 * (self.Vf + self.Vb) * step_size
        return True
