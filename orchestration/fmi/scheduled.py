"""An FMI 3.0 scheduled-execution FMU as a component: the master is its scheduler.

The FMU has no doStep: each of its input clocks is a model partition, which the master
runs at the clock's ticks with fmi3ActivateModelPartition (FMI 3.0 §5), partitions that
tick together in the order of their clocks' priorities (the lower first). The inputs are
set before and the outputs read after the activations of a point; a countdown clock the
FMU sets in a partition is asked for (fmi3GetIntervalDecimal) after each activation, as
the clockUpdate callback would tell, and one of 0 s runs at the same point
(master.clocking). There is no event mode: between ticks nothing is called.
"""
from .component import Component


class ScheduledComponent(Component):
    interface = "scheduled execution"

    def _interface(self):
        std = self.standard
        return (std.scheduled, self.md.scheduledExecution.modelIdentifier,
                std.instantiate_scheduled)

    @property
    def event_mode(self):
        return False                  # (clock activation mode instead)

    def activate(self, clock_list, t, feed):
        """The inputs, then each ticking clock's partition, in priority order."""
        self.time = t
        feed()
        for clock in sorted(clock_list, key=lambda c: c.priority):
            self._call("fmi3ActivateModelPartition", self._fmu.activateModelPartition,
                       clock.vr, t, variable=clock.name)

    def end_event(self, t):
        pass

    def do_step(self, t, h):
        self.time = t + h             # (no doStep: only the activations compute)
