"""keeper.py for FMI 3.0 (plain pythonfmu3): the same parameter, output and quirks; FMI 3.0
has no fmi3SetupExperiment, so ``reset`` resets the parameters to their start values in
fmi3EnterInitializationMode (a value set before it is lost; FMI allows it to be set again
in initialisation mode). ``QUIRK`` is replaced by the test that builds it."""
from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64

QUIRK = "none"
START = {"mt0_init": 0.0, "gain": 1.0}


class Keeper3(Fmi3Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.mt0_init, self.gain = START["mt0_init"], START["gain"]
        self.u = self.mt0 = self.y = 0.0
        setter = (lambda value: None) if QUIRK == "ignore" else \
            (lambda value: setattr(self, "mt0_init", value))
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        self.register_variable(Float64("mt0_init", causality=Fmi3Causality.parameter,
                                       variability=Fmi3Variability.fixed,
                                       getter=lambda: self.mt0_init, setter=setter))
        self.register_variable(Float64("gain", causality=Fmi3Causality.parameter,
                                       variability=Fmi3Variability.fixed))
        self.register_variable(Float64("u", causality=Fmi3Causality.input))
        self.register_variable(Float64("mt0", causality=Fmi3Causality.output))
        self.register_variable(Float64("y", causality=Fmi3Causality.output))

    def enter_initialization_mode(self):
        if QUIRK == "reset":
            self.mt0_init, self.gain = START["mt0_init"], START["gain"]

    def exit_initialization_mode(self):
        if QUIRK == "recompute":
            self.mt0_init = min(self.mt0_init, 50.0)
        self.mt0, self.y = self.mt0_init, self.gain * self.u

    def do_step(self, current_time, step_size):
        self.mt0, self.y = self.mt0_init, self.gain * self.u
        return True
