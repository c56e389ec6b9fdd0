"""Controller building blocks, written once and shared by both controllers.

All continuous-time blocks advance over a communication step with their inputs held
(zero-order hold) by their *exact* discretisation (docs/model.md §4), so the result does not depend
on how the master chooses its step, and no sub-stepping error enters the controllers.
"""
import math


def _phi1(a, h):
    """(1 - exp(-a h)) / a, the integral of exp(-a s) over [0, h]; equals h for a = 0."""
    if a == 0.0:
        return h
    return -math.expm1(-a * h) / a


class RobustCompensator:
    """Robust compensator of the paper, eq. (10), for one channel.

        z1' = -g z1 - g^2 e1 + bN u
        z2' = -f z2 + (f + g) e1 + z1
        uRC = f g (z2 - e1) / bN

    It realises uRC(s) = -F(s) q^(s) / bN (eq. 7) with F(s) = f g / ((s + f)(s + g)) and
    q^ = e1'' - bN u (eq. 9) without needing e1''. ``u`` is the channel's *applied* input,
    so a clipped actuator does not wind the compensator up (docs/model.md §3).
    """

    def __init__(self, b_nom, f, g):
        self.b_nom = b_nom
        self.f = f
        self.g = g
        self.z1 = 0.0
        self.z2 = 0.0
        self.started = False

    def start(self, e1):
        """Initial state z1 = -g e1, z2 = e1, so that uRC(0) = 0 (docs/model.md §4)."""
        self.z1 = -self.g * e1
        self.z2 = e1
        self.started = True

    def output(self, e1):
        """uRC for tracking error e1 at the current sample (eq. 10, third line)."""
        z2 = self.z2 if self.started else e1
        return self.f * self.g * (z2 - e1) / self.b_nom

    def advance(self, e1, u, h):
        """Advance z1, z2 exactly over h with e1 and u held.

        The system matrix [[-g, 0], [1, -f]] is triangular: z1 relaxes to z1s = c1 / g,
        z2 is driven by z1's exponential, which gives the closed form below (valid for
        f = g too, through _phi1's limit).
        """
        if not self.started:
            self.start(e1)
        f, g = self.f, self.g
        c1 = -g * g * e1 + self.b_nom * u
        c2 = (f + g) * e1
        z1s = c1 / g
        dz1 = self.z1 - z1s
        ef = math.exp(-f * h)
        self.z1 = z1s + dz1 * math.exp(-g * h)
        self.z2 = self.z2 * ef + (c2 + z1s) * _phi1(f, h) + dz1 * ef * _phi1(g - f, h)


class FilteredDerivative:
    """Rate estimate s / (tau s + 1) of a sampled signal, backward Euler (docs/model.md §4).

        d_k = (tau d_{k-1} + y_k - y_{k-1}) / (tau + h),   d_{-1} = 0, y_{-1} = y_0

    A zero-order-hold discretisation would be wrong here: for tau < h it scales the rate
    by h / tau. ``tau = 0`` gives the plain backward difference.
    """

    def __init__(self, tau):
        self.tau = tau
        self.y_prev = None
        self.d_prev = 0.0

    def peek(self, y, h):
        """The estimate for sample y, h after the previous one, without taking it."""
        if self.y_prev is None:
            return 0.0
        return (self.tau * self.d_prev + y - self.y_prev) / (self.tau + h)

    def take(self, y, h):
        """Take sample y (h after the previous one) and return the estimate."""
        d = self.peek(y, h)
        self.y_prev = y
        self.d_prev = d
        return d


class SecondOrderLag:
    """Two equal first-order lags, 1 / (tau s + 1)^2, with output and output rate.

    Used as the pitch-reference prefilter (paper, Section 5: 1/(0.01 s + 1)^2) and as the
    mission reference filter 1/(3 s + 1)^2. States x1 (first lag) and x2 (output):

        x1' = (u - x1) / tau,   x2' = (x1 - x2) / tau,   y = x2,   y' = (x1 - x2) / tau
    """

    def __init__(self, tau, x0=0.0):
        self.tau = tau
        self.x1 = x0
        self.x2 = x0

    @property
    def y(self):
        return self.x2

    @property
    def y_dot(self):
        return (self.x1 - self.x2) / self.tau

    def advance(self, u, h):
        """Exact step over h with u held (repeated pole: a t e^(-t/tau) term)."""
        a = h / self.tau
        decay = math.exp(-a)
        d1 = self.x1 - u
        d2 = self.x2 - u
        self.x1 = u + d1 * decay
        self.x2 = u + (d2 + d1 * a) * decay
