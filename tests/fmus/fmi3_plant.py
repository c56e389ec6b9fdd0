"""The helicopter plant as an FMI 3.0 co-simulation FMU made by pythonfmu3 alone.

Our plain plant model (fmus/plant/model.py, shipped beside this script as the private
package ``heli_fmi3_plant`` by tests/fmi3_fmus.py) behind pythonfmu3's Fmi3Slave, with
nothing of our build step: pythonfmu3 declares no output dependencies, so to the master
every output depends on both voltages (FMI 3.0 §2.4.8) and the plant forms an algebraic
loop with the attitude controller, which the fixed-point iteration resolves.

``fail_at`` (a test parameter, s) makes do_step raise from that time on: pythonfmu3
reports the Python exception as fmi3Fatal.
"""
from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3Variability, Float64, Int32

from heli_fmi3_plant.plant.model import HelicopterPlantModel

INPUTS = ("Vf", "Vb")
OUTPUTS = ("elevation", "pitch", "travel", "elevation_true", "pitch_true", "travel_true",
           "elevation_rate", "pitch_rate", "travel_rate")


class HelicopterPlant3(Fmi3Slave):
    """Nonlinear 3-DOF laboratory helicopter (Liu, Xi, Zhong 2014, eq. 1), FMI 3.0."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.description = "The heli-cosim plant model behind pythonfmu3 alone (a test FMU)"
        self.model = HelicopterPlantModel()
        self.time = 0.0
        self.fail_at = 1e308
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        p = self.model.p
        for name in type(p).names():
            kind = Int32 if isinstance(getattr(p, name), int) else Float64
            self.register_variable(kind(name, causality=Fmi3Causality.parameter,
                                        variability=Fmi3Variability.fixed,
                                        getter=lambda n=name: getattr(self.model.p, n),
                                        setter=lambda v, n=name: self._set_parameter(n, v)))
        self.register_variable(Float64("fail_at", causality=Fmi3Causality.parameter,
                                       variability=Fmi3Variability.fixed))
        for name in INPUTS:
            self.register_variable(Float64(name, causality=Fmi3Causality.input, start=0.0,
                                           getter=lambda n=name: getattr(self.model, n),
                                           setter=lambda v, n=name: self.model.set_input(n, v)))
        for name in OUTPUTS:
            self.register_variable(Float64(name, causality=Fmi3Causality.output,
                                           getter=lambda n=name: getattr(self.model, n)))

    def _set_parameter(self, name, value):
        setattr(self.model.p, name, type(getattr(self.model.p, name))(value))
        self.model.initialize()

    def exit_initialization_mode(self):
        self.model.validate()
        self.model.initialize()

    def do_step(self, current_time, step_size):
        if current_time >= self.fail_at:
            raise ValueError(f"{self.instance_name}: failing at t = {current_time} as asked")
        self.model.step(current_time, step_size)
        self.time = current_time + step_size
        return True            # (pythonfmu3 takes a falsy result for fmi3Discard)
