"""A plant of another make for the identification tests, built with plain pythonfmu (no
dependencies declared): eq. (1) of the paper with coefficients of its own, each motor's
voltage reaching the rotor through a first-order lag (time constant ``tau_motor``), its
own disturbances and coarser encoders (2048 counts for elevation and pitch, 4096 for
travel). Only the connector contract's inputs and angle outputs; its input gains at low
frequency, the gains an identification should find, are its parameters ``a1_e``,
``a1_p`` and ``b_t``."""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

PARAMETERS = {"a1_e": 0.12, "a2_e": -0.08, "a3_e": -0.3,
              "a1_p": 0.42, "a2_p": -0.05, "a3_p": -4.5,
              "b_t": 0.07, "a2_t": -0.01, "Vop": 12.0, "tau_motor": 0.03,
              "d_e": -0.03, "d_p": 0.04, "d_t": -0.004}
COUNTS = {"elevation": 2048, "pitch": 2048, "travel": 4096}
SUBSTEPS = 5


class LaggedPlant(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Vf = self.Vb = 0.0
        self.elevation = self.pitch = self.travel = 0.0
        self.x = [0.0] * 8          # xi, xi', p, p', psi, psi', front and back rotor volts
        for name, value in PARAMETERS.items():
            setattr(self, name, value)
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        for name in ("Vf", "Vb"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in COUNTS:
            self.register_variable(Real(name, causality=Fmi2Causality.output))

    def derivatives(self, x, t):
        xi, dxi, p, dp, _, dpsi, vf, vb = x
        u_e, u_p = vf + vb, vf - vb
        a1_t = self.b_t / self.Vop
        return [dxi,
                self.a1_e * u_e * math.cos(p) + self.a2_e * dxi + self.a3_e * math.sin(xi)
                + self.d_e + 0.01 * math.sin(0.7 * t),
                dp,
                self.a1_p * u_p + self.a2_p * dp + self.a3_p * math.sin(p)
                + self.d_p + 0.03 * math.sin(1.1 * t),
                dpsi,
                a1_t * u_e * math.sin(p) + self.b_t * math.sin(p) + self.a2_t * dpsi
                + self.d_t,
                (self.Vf - vf) / self.tau_motor,
                (self.Vb - vb) / self.tau_motor]

    def do_step(self, current_time, step_size):
        h = step_size / SUBSTEPS
        x, t = self.x, current_time
        for _ in range(SUBSTEPS):                  # classical RK4, inputs held
            k1 = self.derivatives(x, t)
            k2 = self.derivatives([a + h / 2 * b for a, b in zip(x, k1)], t + h / 2)
            k3 = self.derivatives([a + h / 2 * b for a, b in zip(x, k2)], t + h / 2)
            k4 = self.derivatives([a + h * b for a, b in zip(x, k3)], t + h)
            x = [a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
            t += h
        self.x = x
        for name, angle in zip(COUNTS, (x[0], x[2], x[4])):
            q = 2 * math.pi / COUNTS[name]
            setattr(self, name, math.floor(angle / q + 0.5) * q)
        return True
