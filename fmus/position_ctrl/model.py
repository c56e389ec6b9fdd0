"""Position controller: travel error -> pitch reference (paper eqs. 5, 6, 10; docs/model.md §2).

At each sample (communication point) t_k:

    e1 = psi - r_psi,   e2 = (rate estimate of psi) - r_psi'
    uN = -(k_t1 e1 + k_t2 e2) / bN_t                       (eq. 6)
    uRC = f_t g_t (z2 - e1) / bN_t, or 0 without RCITA      (eq. 10)
    p^ = uN + uRC                                          (eq. 5)

then the compensator (eq. 10) and the prefilter r_p = p^ / (tau s + 1)^2 (Section 5)
advance over the step with e1 and p^ held. The outputs are the prefilter's states, so they
depend on no input directly: the value after a doStep is the reference for the next step.
"""
from ..common.blocks import FilteredDerivative, RobustCompensator, SecondOrderLag
from ..common.model import Block, Parameters, require_non_negative, require_positive


class PositionParameters(Parameters):
    b_t_nom = 0.0825      # nominal travel gain bN_t
    k_t1 = 0.496
    k_t2 = 0.330
    f_t = 1.0
    g_t = 0.2
    rcita = True          # robust compensating input in the travel channel
    tau_prefilter = 0.01  # s
    tau_rate = 0.5        # s, travel rate filter


class PositionControllerModel(Block):
    Parameters = PositionParameters

    def __init__(self, **parameters):
        super().__init__(**parameters)
        self.travel = 0.0
        self.travel_ref = 0.0
        self.travel_ref_dot = 0.0
        self.pitch_cmd = 0.0      # p^ of the last sample
        self.u_rc = 0.0           # uRC of the last sample
        self.t_prev = None
        self.initialize()

    def validate(self):
        require_positive(self.p, "b_t_nom", "f_t", "g_t", "tau_prefilter")
        require_non_negative(self.p, "k_t1", "k_t2", "tau_rate")

    def initialize(self):
        p = self.p
        self.compensator = RobustCompensator(p.b_t_nom, p.f_t, p.g_t)
        self.rate = FilteredDerivative(p.tau_rate)
        self.prefilter = SecondOrderLag(p.tau_prefilter)

    def step(self, t, h):
        p = self.p
        dt_sample = h if self.t_prev is None else t - self.t_prev
        self.t_prev = t
        e1 = self.travel - self.travel_ref
        e2 = self.rate.take(self.travel, dt_sample) - self.travel_ref_dot
        u_nominal = -(p.k_t1 * e1 + p.k_t2 * e2) / p.b_t_nom
        if not self.compensator.started:
            self.compensator.start(e1)
        self.u_rc = self.compensator.output(e1) if p.rcita else 0.0
        self.pitch_cmd = u_nominal + self.u_rc
        self.compensator.advance(e1, self.pitch_cmd, h)
        self.prefilter.advance(self.pitch_cmd, h)

    @property
    def pitch_ref(self):
        return self.prefilter.y

    @property
    def pitch_ref_dot(self):
        return self.prefilter.y_dot
