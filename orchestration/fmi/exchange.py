"""A model-exchange FMU as a component of the co-simulation: integrated over each
communication step by the master, with its events.

Many tools (OpenModelica among them) export model exchange only: the FMU gives its
derivatives and event indicators, and the importer integrates. ``ExchangeComponent`` is a
``Component`` whose ``do_step(t, h)`` does that, so the master steps it like any other.
An FMU that offers co-simulation too is run through it where its component asks for
model exchange (an SSP component's implementation="ModelExchange"), through its
co-simulation interface otherwise (standards.interface).

* Integrator: CVODE (SUNDIALS, as fmpy ships and drives it in its own simulate_fmu), BDF
  of variable order and step, dense linear solver; relative tolerance the FMU's
  DefaultExperiment tolerance, else RELATIVE_TOLERANCE; each state's absolute tolerance
  its nominal value times the relative one (fmpy's choice). A well-kept stiff solver
  rather than a fixed-step one of ours: model-exchange FMUs of Modelica tools are often
  stiff, and their states' scales differ by orders of magnitude.
* Inputs are held over the step (the master sets them at t_k). Inputs that change at t_k
  are set in event mode (discrete inputs may change there only, FMI 2.0 §3.2.3), the
  event iteration follows and the integrator restarts at t_k: its history belongs to the
  inputs before.
* Time events (nextEventTime), state events (a root of an event indicator, found by
  CVODE's root finding) and step events (completedIntegratorStep's enterEventMode) stop
  the integration where they are, run the event iteration (FMI 2.0 newDiscreteStates,
  FMI 3.0 updateDiscreteStates, until no further update is needed) and restart the
  integrator; terminateSimulation ends the run as a co-simulation FMU's does.

``integration()`` is what the run's summary says of it.
"""
import math

from .component import Component
from .failures import ComponentError
from .standards import ERROR

RELATIVE_TOLERANCE = 1e-6      # where the FMU's DefaultExperiment gives none


class _HeldInputs:
    """fmpy's solvers ask an input object to apply signals; the master holds its own."""

    def apply(self, time, continuous=True, discrete=True, after_event=False):
        pass

    def nextEvent(self, time):
        return math.inf


def _same(a, b):
    """The same point in time, to the last bits of the larger (never for inf)."""
    return math.isfinite(b) and abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


class ExchangeComponent(Component):
    integrated = True              # stepped by our integrator: the master's Python loop
    interface = "model exchange"

    def __init__(self, name, path, model_description=None):
        super().__init__(name, path, model_description)
        experiment = self.md.defaultExperiment
        tolerance = getattr(experiment, "tolerance", None) if experiment else None
        self.relative_tolerance = float(tolerance) if tolerance else RELATIVE_TOLERANCE
        self.states = int(self.md.numberOfContinuousStates or 0)
        self.indicators = int(self.md.numberOfEventIndicators or 0)
        self.events = dict.fromkeys(("time", "state", "step", "input"), 0)
        self._solver, self._start, self._next_event = None, 0.0, math.inf

    def integration(self):
        """What integrates it and what it met, for the run's summary."""
        return {"interface": "model exchange",
                "integrator": "CVODE (SUNDIALS, via fmpy): BDF, dense linear solver",
                "relative_tolerance": self.relative_tolerance,
                "absolute_tolerance": "each state's nominal value x the relative tolerance",
                "continuous_states": self.states, "event_indicators": self.indicators,
                "events": dict(self.events)}

    # -- its life -------------------------------------------------------------------------
    def _interface(self):
        std = self.standard
        return std.model, self.md.modelExchange.modelIdentifier, std.instantiate_model

    def start(self, start_time, stop_time, set_values=None):
        self._start = start_time
        super().start(start_time, stop_time, set_values)

    @property
    def event_mode(self):
        """An FMU with clocks stays in event mode after initialisation: the master
        activates its clocks ticking at the start there (end_event leaves it)."""
        return self.has_clocks

    def exit_initialization(self):
        super().exit_initialization()
        self.events = dict.fromkeys(self.events, 0)
        if not self.in_event_mode:
            self._event_iteration(self._start)
            self._call("enterContinuousTimeMode", self._fmu.enterContinuousTimeMode)
        from fmpy.sundials import CVodeSolver          # (SUNDIALS only where it is used)
        fmu, fmi3 = self._fmu, self.standard.version == 3
        self._solver = CVodeSolver(
            nx=self.states, nz=self.indicators, get_x=fmu.getContinuousStates,
            set_x=fmu.setContinuousStates,
            get_dx=fmu.getContinuousStateDerivatives if fmi3 else fmu.getDerivatives,
            get_z=fmu.getEventIndicators, get_nominals=fmu.getNominalsOfContinuousStates,
            set_time=fmu.setTime, input=_HeldInputs(), startTime=self._start,
            relativeTolerance=self.relative_tolerance, maxNumSteps=100_000)

    def reset(self):
        self._solver = None
        super().reset()

    def close(self):
        self._solver = None
        super().close()

    def _event_iteration(self, t):
        """Update the discrete states until the FMU needs no further update (FMI 2.0
        §3.2.2, FMI 3.0 §3.2.3); keep its next time event."""
        what = self.standard.update_discrete_states
        update = getattr(self._fmu, what)
        needed, terminate, defined, when = True, False, False, math.inf
        while needed and not terminate:
            needed, terminate, _, _, defined, when = self._call(what, update)
        self._next_event = when if defined else math.inf
        if terminate:
            self.ended(t)

    def _event(self, t):
        self._call("enterEventMode", self._fmu.enterEventMode)
        self.in_event_mode = True
        self._after_event(t)

    def _after_event(self, t):
        self._event_iteration(t)
        self._call("enterContinuousTimeMode", self._fmu.enterContinuousTimeMode)
        self.in_event_mode = False
        self._solver.reset(t)

    def activate(self, clock_list, t, feed):
        """A tick at the master's point t: entering event mode there, the time set to t
        exactly (the integration ends on t + h, a sum that may differ from it in the
        last bit, and a sampled controller's sample time is its difference)."""
        self.enter_event_mode()
        self._call("setTime", self._fmu.setTime, t)
        super().activate(clock_list, t, feed)

    def end_event(self, t):
        """The end of a clock's event at t (the master's): the event iteration, then
        continuous-time mode and the integrator restarted."""
        if self.in_event_mode:
            self.events["time"] += 1
            self._after_event(t)

    # -- the master's inputs ---------------------------------------------------------------
    def writer(self, names):
        """The master's writer of these inputs: values that change are set in event mode
        (discrete inputs may change there only, FMI 2.0 §3.2.3), followed by the event
        iteration and a restart of the integrator, so that outputs read after the feed
        are those of the new inputs."""
        write = super().writer(names)
        last = [None]

        def held(inputs):
            inputs = list(inputs)
            if inputs == last[0]:
                return
            last[0] = inputs
            t = self.time if self.time is not None else self._start
            self.events["input"] += 1
            self._call("enterEventMode", self._fmu.enterEventMode)
            write(inputs)
            self._after_event(t)
        return held

    # -- a communication step ----------------------------------------------------------------
    def do_step(self, t, h):
        self.time = t
        end, now = t + h, t
        while now < end and not _same(now, end):
            target = end
            if self._next_event < target and not _same(self._next_event, target):
                target = self._next_event
            try:
                state_event, _, now = self._solver.step(now, target)
            except RuntimeError as error:             # CVODE's failure, with its reason
                self.time, self.status = now, max(self.status, ERROR)
                raise ComponentError(f"{self.name}: the integration of its model exchange "
                                     f"failed at t = {now:g} s: {error}") from None
            self.time = now
            self._call("setTime", self._fmu.setTime, now)
            if counted(self.events, _same(now, self._next_event), state_event,
                       self.completed_step(now)):
                self._event(now)
        self.time = end

    def completed_step(self, now):
        """completedIntegratorStep where the FMU needs it: whether it asks for event mode
        (a step event); its terminateSimulation ends the run."""
        if not self.md.modelExchange.needsCompletedIntegratorStep:
            return False
        enter, terminate = self._call("completedIntegratorStep",
                                      self._fmu.completedIntegratorStep)
        if terminate:
            self.ended(now)
        return bool(enter)


def counted(events, time_event, state_event, step_event):
    """The events met at a point counted by kind; whether there is one."""
    events["time"] += bool(time_event)
    events["state"] += bool(state_event)
    events["step"] += bool(step_event)
    return bool(time_event or state_event or step_event)
