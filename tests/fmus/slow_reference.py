"""A reference block stand-in (plain pythonfmu, no inputs: the compiled loop runs it) whose
doStep sleeps ``pause`` seconds from ``at`` to ``until`` seconds: a step that overruns a
paced run's period, for the deadline figures and --deadline-miss. Its references are
zero (hover); ``mission`` is taken and ignored, as the runner sets it."""
import time

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class SlowReference(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.elevation_ref = self.elevation_ref_dot = 0.0
        self.travel_ref = self.travel_ref_dot = 0.0
        self.mission, self.pause, self.at, self.until = 0.0, 0.03, 0.2, 0.25
        for name in ("elevation_ref", "elevation_ref_dot", "travel_ref", "travel_ref_dot"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        for name in ("mission", "pause", "at", "until"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))

    def do_step(self, current_time, step_size):
        if self.at - 1e-9 <= current_time < self.until - 1e-9:
            time.sleep(self.pause)
        return True
