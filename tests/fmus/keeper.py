"""A vendor-style FMU (plain pythonfmu, FMI 2.0) that keeps a parameter the way some real
exporters do, or fails to: the 20-sim crane's ``mt0_init`` followed by an output, as in
the case that showed the master's old order losing it. ``QUIRK`` is replaced by the test
that builds it (tests/start_values.py):

* ``none``: keeps every value set (the reference);
* ``reset``: resets its parameters to their start values in fmi2SetupExperiment, as
  20-sim's FMUs do (a value set before it is lost);
* ``ignore``: returns OK when ``mt0_init`` is set and keeps its old value;
* ``recompute``: clamps ``mt0_init`` to 50 in initialisation (a start value recomputed).

At each doStep: ``mt0 = mt0_init``, ``y = gain * u``."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

QUIRK = "none"
START = {"mt0_init": 0.0, "gain": 1.0}


class Keeper(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mt0_init, self.gain = START["mt0_init"], START["gain"]
        self.u = self.mt0 = self.y = 0.0
        setter = (lambda value: None) if QUIRK == "ignore" else \
            (lambda value: setattr(self, "mt0_init", value))
        self.register_variable(Real("mt0_init", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed,
                                    getter=lambda: self.mt0_init, setter=setter))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("mt0", causality=Fmi2Causality.output))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if QUIRK == "reset":
            self.mt0_init, self.gain = START["mt0_init"], START["gain"]

    def exit_initialization_mode(self):
        if QUIRK == "recompute":
            self.mt0_init = min(self.mt0_init, 50.0)
        self.mt0, self.y = self.mt0_init, self.gain * self.u

    def do_step(self, current_time, step_size):
        self.mt0, self.y = self.mt0_init, self.gain * self.u
        return True
