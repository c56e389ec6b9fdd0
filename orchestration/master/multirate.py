"""Multi-rate: a component with its own communication step, a whole multiple of the base
step, is fed, read and stepped only at its own points (every m-th), its outputs held
between; the others at every point. The master asks ``Rates`` which points are whose."""
from . import clocking
from ..errors import UsageError


class Rates:
    """How many base steps each component's communication step is (``every``: 1 at
    every point), and the outputs each slower one gave at its last own point."""

    def __init__(self, components, step_size, steps):
        """``steps``: component -> its communication step (the system's, the master's)."""
        self.every = {}
        for name, c in components.items():
            H = steps.get(name)
            if H is None:
                self.every[name] = 1
                continue
            m = clocking.whole_steps(H, step_size)
            if m is None:
                raise UsageError(f"{name}: its communication step {H:g} s is no whole "
                                 f"multiple of the base step {step_size:g} s")
            if m > 1 and c.has_clocks:
                raise UsageError(f"{name}: an FMU with clocks steps at the base step "
                                 f"(its clocks give its rate), not {H:g} s")
            self.every[name] = m
        self.multirate = any(m > 1 for m in self.every.values())
        self.held = {}                  # outputs of the last own point

    def own(self, name, k):
        """Whether point k is one of the component's own (its step's start)."""
        return k % self.every[name] == 0

    def hold(self, values, k):
        """Keep what the slower components gave at point k, if it is their own."""
        for name, m in self.every.items():
            if m > 1 and k % m == 0:
                self.held[name] = values[name]

    def due(self, components, k, t, step, clock):
        """(component, its step) of those that step from point k (at t): the base
        ``step``, a slower one its own (``clock.own_step``)."""
        if not self.multirate:
            return [(c, step) for c in components]
        return [(c, step if self.every[c.name] == 1 else
                 clock.own_step(k, self.every[c.name], t))
                for c in components if k % self.every[c.name] == 0]
