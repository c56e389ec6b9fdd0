"""Attitude controller: elevation and pitch tracking -> motor voltages (eqs. 11, 12; docs/model.md §3).

For each channel i in {e, p}, at the current sample:

    ei1 = angle - ri,   ei2 = (rate estimate of the angle) - ri'
    ui  = -(ki1 ei1 + ki2 ei2) / bN_i + uRC_i              (eqs. 11, 12)
    uRC_i realised like eq. (10) (RobustCompensator)
    Vf = (ue + up) / 2,   Vb = (ue - up) / 2,   each clipped to [v_min, v_max]

The outputs depend directly on the inputs of the current sample (direct feedthrough): they
are evaluated from the inputs as set, and the sample is taken (rate filters, compensators
advanced with the *applied* ue = Vf + Vb, up = Vf - Vb) by ``step``.
"""
from ..common.blocks import FilteredDerivative, RobustCompensator
from ..common.model import Block, Parameters, require_non_negative, require_ordered
from ..common.model import require_positive


class AttitudeParameters(Parameters):
    b_e_nom = 0.0858
    b_p_nom = 0.581
    k_e1 = 2.79
    k_e2 = 2.38
    k_p1 = 34.9
    k_p2 = 31.9
    f_e = 25.0
    g_e = 5.0
    f_p = 25.0
    g_p = 5.0
    tau_rate_e = 0.02     # s
    tau_rate_p = 0.02     # s
    v_min = -16.55        # V, relative: -24 - Vop/2
    v_max = 16.55         # V, relative: 24 - Vop/2 would be 16.55 as well


class Channel:
    """One tracking channel: nominal PD law plus robust compensator (eqs. 11, 12)."""

    def __init__(self, b_nom, k1, k2, f, g, tau_rate):
        self.b_nom, self.k1, self.k2 = b_nom, k1, k2
        self.compensator = RobustCompensator(b_nom, f, g)
        self.rate = FilteredDerivative(tau_rate)

    def control(self, angle, ref, ref_dot, dt):
        """(u, uRC, e1) for the current sample, without taking it."""
        e1 = angle - ref
        e2 = self.rate.peek(angle, dt) - ref_dot
        u_rc = self.compensator.output(e1)
        return -(self.k1 * e1 + self.k2 * e2) / self.b_nom + u_rc, u_rc, e1

    def take(self, angle, e1, u_applied, dt, h):
        self.rate.take(angle, dt)
        self.compensator.advance(e1, u_applied, h)


class AttitudeControllerModel(Block):
    Parameters = AttitudeParameters

    def __init__(self, **parameters):
        super().__init__(**parameters)
        self.elevation = 0.0
        self.pitch = 0.0
        self.elevation_ref = 0.0
        self.elevation_ref_dot = 0.0
        self.pitch_ref = 0.0
        self.pitch_ref_dot = 0.0
        self.dt_next = 0.0        # time from the last sample to the next one
        self._current = None      # outputs for the inputs as set, until they change
        self.initialize()

    def validate(self):
        require_positive(self.p, "b_e_nom", "b_p_nom", "f_e", "g_e", "f_p", "g_p")
        require_non_negative(self.p, "k_e1", "k_e2", "k_p1", "k_p2", "tau_rate_e", "tau_rate_p")
        require_ordered(self.p, "v_min", "v_max")

    def initialize(self):
        p = self.p
        self.elevation_channel = Channel(p.b_e_nom, p.k_e1, p.k_e2, p.f_e, p.g_e, p.tau_rate_e)
        self.pitch_channel = Channel(p.b_p_nom, p.k_p1, p.k_p2, p.f_p, p.g_p, p.tau_rate_p)
        self._current = None

    def set_input(self, name, value):
        setattr(self, name, value)
        self._current = None

    def evaluate(self):
        """Vf, Vb (clipped), uRC_e, uRC_p and the errors for the inputs as set."""
        if self._current is None:
            u_e, rc_e, e_e = self.elevation_channel.control(
                self.elevation, self.elevation_ref, self.elevation_ref_dot, self.dt_next)
            u_p, rc_p, e_p = self.pitch_channel.control(
                self.pitch, self.pitch_ref, self.pitch_ref_dot, self.dt_next)
            lo, hi = self.p.v_min, self.p.v_max
            vf = min(max((u_e + u_p) / 2.0, lo), hi)
            vb = min(max((u_e - u_p) / 2.0, lo), hi)
            self._current = (vf, vb, rc_e, rc_p, e_e, e_p)
        return self._current

    def step(self, t, h):
        """Take the sample at t, then advance the compensators over h with the applied
        ue = Vf + Vb and up = Vf - Vb held (no wind-up while clipped)."""
        vf, vb, _, _, e_e, e_p = self.evaluate()
        self.elevation_channel.take(self.elevation, e_e, vf + vb, self.dt_next, h)
        self.pitch_channel.take(self.pitch, e_p, vf - vb, self.dt_next, h)
        self.dt_next = h
        self._current = None

    Vf = property(lambda self: self.evaluate()[0])
    Vb = property(lambda self: self.evaluate()[1])
    u_rc_e = property(lambda self: self.evaluate()[2])
    u_rc_p = property(lambda self: self.evaluate()[3])
