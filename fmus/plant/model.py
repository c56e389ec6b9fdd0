"""The nonlinear 3-DOF helicopter, paper eq. (1), with amplifier, stops and encoders.

    xi''  = a1e (Vf + Vb) cos p + a2e xi' + a3e sin xi + de(t)
    p''   = a1p (Vf - Vb)       + a2p p'  + a3p sin p  + dp(t)
    psi'' = a1t (Vf + Vb) sin p + bt sin p + a2t psi'  + dt(t),   a1t = bt / Vop

Vf, Vb are relative to the quiescent voltage; the amplifier limits each motor's absolute
voltage Vop/2 + Vi to +-v_abs_max. The inputs are held over a communication step and the
state is integrated by classical RK4 on ``substeps`` internal steps (docs/model.md §1).

Model exchange (docs/model-exchange.md, "Our plant as model exchange"): the importer's
solver integrates ``x`` through ``state_derivatives``, which is ``derivatives`` (the one
right-hand side the RK4 of ``step`` uses) with an axis resting against a stop held;
a stop is a state event (``event_indicators``) and its reset (``event_update``).
"""
import math

from ..common.model import Block, ParameterError, Parameters, require_non_negative
from ..common.model import require_ordered, require_positive

DEG = math.pi / 180.0


# A doStep runs `substeps` RK4 steps: without a bound, 2**31 - 1 of them (a fuzzed or
# mistyped value) make one call last for minutes, a host's hang. 100000 is ample: the
# steps study (campaigns/steps.py) keeps the internal step at 10 ms with far fewer.
MAX_SUBSTEPS = 100000
SUBSTEPS_RULE = "must be between 1 and 100000 (RK4 steps per communication step)"


class PlantParameters(Parameters):
    a1_e = 0.09438        # rad/(s^2 V); bN_e + 10 %
    a2_e = -0.05          # 1/s
    a3_e = -0.14          # rad/s^2
    a1_p = 0.53452        # rad/(s^2 V); bN_p - 8 %
    a2_p = -0.023
    a3_p = -6.2
    b_t = 0.09075         # rad/s^2; bN_t + 10 %, b_t = a1_t Vop
    a2_t = -0.006
    Vop = 14.9            # V, sum of the quiescent voltages
    d_e_bias = -0.02      # rad/s^2
    d_e_amp = 0.01
    d_e_freq = 0.5        # rad/s
    d_e_phase = 0.0       # rad
    d_p_bias = 0.05
    d_p_amp = 0.05
    d_p_freq = 0.8
    d_p_phase = 0.0
    d_t_bias = -0.006
    d_t_amp = 0.0005
    d_t_freq = 0.05
    d_t_phase = 0.0
    counts_e = 4096       # encoder counts per revolution; 0 = ideal sensor
    counts_p = 4096
    counts_t = 8192
    v_abs_max = 24.0      # V, amplifier limit on each motor's absolute voltage
    elevation_min = -45.0 * DEG
    elevation_max = 45.0 * DEG
    pitch_min = -85.0 * DEG
    pitch_max = 85.0 * DEG
    elevation_0 = 0.0
    pitch_0 = 0.0
    travel_0 = 0.0
    substeps = 1          # RK4 steps per communication step


# Model exchange: the axes with stops, as (index of the angle in x, lower, upper stop name).
STOP_AXES = ((0, "elevation_min", "elevation_max"), (2, "pitch_min", "pitch_max"))
# An angle this close to a stop at an event is on it (the integrator locates the crossing
# to its tolerance, on either side of it).
STOP_TOLERANCE = 1e-9     # rad
FREE, AT_UPPER, AT_LOWER = 0, 1, -1


def encoder(angle, counts):
    """Reading of an optical encoder: the angle rounded to the nearest count."""
    if counts == 0:
        return angle
    q = 2.0 * math.pi / counts
    return math.floor(angle / q + 0.5) * q


class HelicopterPlantModel(Block):
    """State x = [xi, xi', p, p', psi, psi'] (elevation, pitch, travel and their rates)."""

    Parameters = PlantParameters

    def __init__(self, **parameters):
        super().__init__(**parameters)
        self.Vf = 0.0
        self.Vb = 0.0
        self.x = [0.0] * 6
        self.time = 0.0
        self.contact = [FREE, FREE]   # model exchange: each stop axis free or resting
        self.initialize()

    def validate(self):
        p = self.p
        require_positive(p, "Vop", "v_abs_max")
        require_non_negative(p, "counts_e", "counts_p", "counts_t", "d_e_freq", "d_p_freq",
                             "d_t_freq")
        if not 1 <= p.substeps <= MAX_SUBSTEPS:
            raise ParameterError("substeps", p.substeps, SUBSTEPS_RULE)
        require_ordered(p, "elevation_min", "elevation_max")
        require_ordered(p, "pitch_min", "pitch_max")
        if not p.elevation_min <= p.elevation_0 <= p.elevation_max:
            raise ParameterError("elevation_0", p.elevation_0,
                                 "must lie between elevation_min and elevation_max")
        if not p.pitch_min <= p.pitch_0 <= p.pitch_max:
            raise ParameterError("pitch_0", p.pitch_0, "must lie between pitch_min and pitch_max")
        if p.Vop / 2 >= p.v_abs_max:
            raise ParameterError("Vop", p.Vop, "the quiescent voltage Vop/2 must be below v_abs_max")

    def initialize(self):
        """Start at rest at the initial angles (called once the parameters are final)."""
        self.x = [self.p.elevation_0, 0.0, self.p.pitch_0, 0.0, self.p.travel_0, 0.0]
        self.contact = [FREE, FREE]

    def voltage_limits(self):
        """Range of the relative voltage Vi: |Vop/2 + Vi| <= v_abs_max."""
        half = self.p.Vop / 2.0
        return -self.p.v_abs_max - half, self.p.v_abs_max - half

    def applied_voltages(self):
        lo, hi = self.voltage_limits()
        return min(max(self.Vf, lo), hi), min(max(self.Vb, lo), hi)

    def disturbances(self, t):
        p = self.p
        return (p.d_e_bias + p.d_e_amp * math.sin(p.d_e_freq * t + p.d_e_phase),
                p.d_p_bias + p.d_p_amp * math.sin(p.d_p_freq * t + p.d_p_phase),
                p.d_t_bias + p.d_t_amp * math.sin(p.d_t_freq * t + p.d_t_phase))

    def derivatives(self, t, x, vf, vb):
        """Right-hand side of eq. (1)."""
        p = self.p
        de, dp, dt = self.disturbances(t)
        s_pitch = math.sin(x[2])
        v_sum = vf + vb
        return (
            x[1],
            p.a1_e * v_sum * math.cos(x[2]) + p.a2_e * x[1] + p.a3_e * math.sin(x[0]) + de,
            x[3],
            p.a1_p * (vf - vb) + p.a2_p * x[3] + p.a3_p * s_pitch + dp,
            x[5],
            (p.b_t / p.Vop) * v_sum * s_pitch + p.b_t * s_pitch + p.a2_t * x[5] + dt,
        )

    def step(self, t, h):
        """Advance over [t, t + h] with the inputs held: RK4 substeps, then the stops."""
        vf, vb = self.applied_voltages()
        n = self.p.substeps
        dt = h / n
        x = self.x
        f = self.derivatives
        for i in range(n):
            ti = t + i * dt
            k1 = f(ti, x, vf, vb)
            k2 = f(ti + dt / 2, [a + dt / 2 * b for a, b in zip(x, k1)], vf, vb)
            k3 = f(ti + dt / 2, [a + dt / 2 * b for a, b in zip(x, k2)], vf, vb)
            k4 = f(ti + dt, [a + dt * b for a, b in zip(x, k3)], vf, vb)
            x = [a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
            self._apply_stop(x, 0, self.p.elevation_min, self.p.elevation_max)
            self._apply_stop(x, 2, self.p.pitch_min, self.p.pitch_max)
        self.x = x
        self.time = t + h

    @staticmethod
    def _apply_stop(x, i, low, high):
        """Mechanical stop: hold the angle at the stop, zero the velocity into it."""
        if x[i] >= high:
            x[i] = high
            x[i + 1] = min(x[i + 1], 0.0)
        elif x[i] <= low:
            x[i] = low
            x[i + 1] = max(x[i + 1], 0.0)

    # -- model exchange: the importer's solver integrates x ------------------------------
    def state_derivatives(self, t=None):
        """dx/dt at t (default: self.time) for the state x: eq. (1) by ``derivatives``,
        except that an axis resting against a stop stays there (its angle and rate held)."""
        t = self.time if t is None else t
        dx = list(self.derivatives(t, self.x, *self.applied_voltages()))
        for axis, (i, _, _) in enumerate(STOP_AXES):
            if self.contact[axis] != FREE:
                dx[i] = dx[i + 1] = 0.0
        return dx

    def event_indicators(self, t=None):
        """The state events of the stops, two an axis (upper, lower: elevation, then
        pitch), each positive until it is due: a free axis's distance to the stop, a
        resting axis's acceleration into it (times 1 s^2, in rad as the distance; it leaves
        when that changes sign)."""
        t = self.time if t is None else t
        free = self.derivatives(t, self.x, *self.applied_voltages())
        z = []
        for axis, (i, low, high) in enumerate(STOP_AXES):
            contact, a = self.contact[axis], free[i + 1]
            z.append(a if contact == AT_UPPER else getattr(self.p, high) - self.x[i])
            z.append(-a if contact == AT_LOWER else self.x[i] - getattr(self.p, low))
        return z

    def event_update(self, t=None):
        """The event at t: an axis at a stop is put on it with its velocity into it zeroed
        (as ``_apply_stop`` after an RK4 substep) and rests there while the acceleration
        pushes into it; a resting axis is freed when it pulls away. True if x changed."""
        t = self.time if t is None else t
        free = self.derivatives(t, self.x, *self.applied_voltages())
        x, changed = self.x, False
        for axis, (i, low, high) in enumerate(STOP_AXES):
            a = free[i + 1]
            low, high = getattr(self.p, low), getattr(self.p, high)
            contact = self.contact[axis]
            if contact == AT_UPPER and not a > 0 or contact == AT_LOWER and not a < 0:
                contact = FREE
            if contact == FREE and x[i] > high - STOP_TOLERANCE and \
                    (x[i] > high or x[i + 1] >= 0):
                changed |= x[i] != high or x[i + 1] > 0
                x[i], x[i + 1] = high, min(x[i + 1], 0.0)
                contact = AT_UPPER if x[i + 1] == 0 and a > 0 else FREE
            elif contact == FREE and x[i] < low + STOP_TOLERANCE and \
                    (x[i] < low or x[i + 1] <= 0):
                changed |= x[i] != low or x[i + 1] < 0
                x[i], x[i + 1] = low, max(x[i + 1], 0.0)
                contact = AT_LOWER if x[i + 1] == 0 and a < 0 else FREE
            self.contact[axis] = contact
        return changed

    def nominals(self):
        """The scale of each state, for the solver's absolute tolerance: the stops' range
        for elevation and pitch, half a turn for travel, 1 rad/s for the rates."""
        p = self.p
        return [max(abs(p.elevation_min), abs(p.elevation_max)), 1.0,
                max(abs(p.pitch_min), abs(p.pitch_max)), 1.0, math.pi, 1.0]

    # Outputs: functions of the state alone (no direct feedthrough).
    @property
    def elevation(self):
        return encoder(self.x[0], self.p.counts_e)

    @property
    def pitch(self):
        return encoder(self.x[2], self.p.counts_p)

    @property
    def travel(self):
        return encoder(self.x[4], self.p.counts_t)

    elevation_true = property(lambda self: self.x[0])
    pitch_true = property(lambda self: self.x[2])
    travel_true = property(lambda self: self.x[4])
    elevation_rate = property(lambda self: self.x[1])
    pitch_rate = property(lambda self: self.x[3])
    travel_rate = property(lambda self: self.x[5])
