"""Our clocked FMI 3.0 controllers driven straight through fmpy's low-level classes (co-
simulation with event mode, model exchange, scheduled execution) and the unclocked FMU
beside them: for the tests of the clocked controllers and of their sanitized builds (which
run them in a process of their own)."""
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Model, FMU3ScheduledExecution, FMU3Slave, fmi3Float64, fmi3ValueReference

from heli_cosim.blocks.native_description import CLOCK_NAME
from heli_cosim.validation.references import SCENARIOS

STEP = 0.01
TICKS = 300
INTERFACES = ("cs", "cs-early", "me", "se")     # cs-early: outputs read before the update


class Instance:
    """One instance of an FMI 3.0 FMU through fmpy's class for ``interface`` ("cs",
    "me", "se"; "plain": co-simulation without event mode, for the unclocked FMU); the
    log kept as (status, message) in ``messages``."""

    CLASSES = {"cs": FMU3Slave, "me": FMU3Model, "se": FMU3ScheduledExecution,
               "plain": FMU3Slave}

    def __init__(self, path, folder, interface, name="ctrl", event_mode_used=True):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.interface = interface
        self.messages = []
        self.fmu = self.CLASSES[interface](
            guid=self.md.guid, unzipDirectory=extract(str(path), str(folder)),
            modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        if interface == "cs":
            self.fmu.instantiate(loggingOn=True, eventModeUsed=event_mode_used,
                                 logMessage=self._log)
        else:
            self.fmu.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, env, status, category, message):
        self.messages.append((status, message.decode()))

    def free(self):
        self.fmu.freeInstance()

    def set(self, values):
        self.fmu.setFloat64([self.vr[n] for n in values], list(values.values()))

    def get(self, names):
        return self.fmu.getFloat64([self.vr[n] for n in names])

    def initialise(self, start=0.0):
        self.fmu.enterInitializationMode(startTime=start)
        self.fmu.exitInitializationMode()

    def refused(self, call, *args):
        """The call fails with fmi3Error; its message."""
        with pytest.raises(Exception):
            call(*args)
        status, message = self.messages[-1]
        assert status == 3, message                            # fmi3Error, not fmi3Fatal
        return message


def outputs_of(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


def unclocked_rows(path, folder, inputs, step=STEP, ticks=TICKS):
    """The unclocked FMU stepped at ``step``: at each communication point t = k step the
    inputs set, the outputs read, doStep(t, step)."""
    c = Instance(path, folder, "plain")
    outputs = outputs_of(c.md)
    c.initialise()
    c.fmu.enterStepMode()
    rows = []
    for k in range(ticks):
        t = k * step
        c.set(inputs(k, t))
        rows.append(c.get(outputs))
        c.fmu.doStep(t, step)
    c.free()
    return rows


def clocked_rows(path, folder, interface, inputs, step=STEP, ticks=TICKS, interval=None):
    """The clocked FMU driven through ``interface`` (INTERFACES), one activation of the
    clock at each t = k step with the inputs set, the outputs read after it (cs-early:
    before fmi3UpdateDiscreteStates, with the clock active)."""
    c = Instance(path, folder, "cs" if interface.startswith("cs") else interface)
    clock = c.vr[CLOCK_NAME]
    outputs = outputs_of(c.md)
    c.fmu.enterInitializationMode(startTime=0.0)
    if interval is not None:
        c.fmu.setIntervalDecimal((fmi3ValueReference * 1)(clock), (fmi3Float64 * 1)(interval))
    c.fmu.exitInitializationMode()
    rows = []
    for k in range(ticks):
        t = k * step
        if interface == "se":
            c.set(inputs(k, t))
            c.fmu.activateModelPartition(clock, t)
            rows.append(c.get(outputs))
            continue
        if k and interface == "me":                        # continuous time up to t
            c.fmu.enterContinuousTimeMode()
            c.fmu.setTime(t)
            assert c.fmu.completedIntegratorStep() == (False, False)
            c.fmu.enterEventMode()
        c.fmu.setClock([clock], [True])
        c.set(inputs(k, t))
        if interface == "cs-early":
            rows.append(c.get(outputs))
        update = c.fmu.updateDiscreteStates()
        assert update[:5] == (False, False, False, False, False)
        if interface != "cs-early":
            rows.append(c.get(outputs))
        if interface.startswith("cs"):
            c.fmu.enterStepMode()
            assert c.fmu.doStep(t, step)[:3] == (False, False, False)
            c.fmu.enterEventMode()
    c.free()
    return rows


def scenario_inputs(block):
    inputs = SCENARIOS[block][2]
    return lambda k, t: inputs(t)
