"""Driving one built FMU through fmpy, as an importing tool would."""

import numpy as np
from fmpy import read_model_description

from heli_cosim.fmi.instances import initialised
from heli_cosim.validation.references import drive

STEP = 0.01


def open_block(fmus, block, name=None, **parameters):
    """An initialised instance of a block's FMU, loaded through fmpy; freed afterwards."""
    return initialised(name or block, fmus[block], parameters=parameters)


def default_experiment(path):
    """(start, step, stop) of an FMU's DefaultExperiment, None if it has none."""
    d = read_model_description(str(path)).defaultExperiment
    return d and tuple(float(x) for x in (d.startTime, d.stepSize, d.stopTime))


def run(c, stop, inputs=lambda t: {}, outputs=None, step=STEP):
    """Step a component to ``stop`` with inputs(t) set at each communication point.
    Returns (times, {output: values}) sampled at every point, t = 0 included."""
    outputs = outputs or c.names("output")
    rows = np.array(drive(c, stop, inputs, outputs, step=step)).reshape(-1, len(outputs) + 1)
    return rows[:, 0], {name: rows[:, i + 1] for i, name in enumerate(outputs)}


def phasor(t, signal, omega):
    """Complex amplitude of the sinusoid of frequency omega in signal (least squares,
    with a constant term), so that signal ~ Re(X exp(j omega t)) + c."""
    basis = np.column_stack([np.cos(omega * t), -np.sin(omega * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, signal, rcond=None)
    return a + 1j * b


def sampled_compensator_response(f, g, b_nom, omega, e1, u, step=STEP):
    """uRC phasor of the robust compensator eq. (10) sampled every ``step`` with its inputs
    held (zero-order hold), for input phasors e1 and u: the analytic value of the sampled
    system, C (zI - Ad)^-1 Bd + D at z = exp(j omega h), built with scipy."""
    from scipy import signal
    a = np.array([[-g, 0.0], [1.0, -f]])
    b = np.array([[-g * g, b_nom], [f + g, 0.0]])
    c = np.array([[0.0, f * g / b_nom]])
    d = np.array([[-f * g / b_nom, 0.0]])
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), step, "zoh")
    z = np.exp(1j * omega * step)
    h = cd @ np.linalg.solve(z * np.eye(2) - ad, bd) + dd
    return h[0, 0] * e1 + h[0, 1] * u


def continuous_compensator_response(f, g, b_nom, omega, e1, u):
    """uRC(s) = -F(s) q^(s) / bN, q^ = s^2 e1 - bN u (eqs. 7, 9), F = f g/((s+f)(s+g))."""
    s = 1j * omega
    return -f * g / ((s + f) * (s + g)) * (s * s * e1 - b_nom * u) / b_nom


def spy_on_close(master_class, monkeypatch):
    """The terminate and freeInstance calls a Master makes on its instances as it closes
    them, as ``component.call`` names, in a list that grows as they happen."""
    calls = []
    original_close = master_class.close

    def spy_close(self):
        for name, c in self.components.items():
            if c.instance is not None:
                for call in ("terminate", "freeInstance"):
                    method = getattr(c.instance, call)
                    setattr(c.instance, call, lambda _m=method, _n=f"{name}.{call}":
                            calls.append(_n) or _m())
        original_close(self)
    monkeypatch.setattr(master_class, "close", spy_close)
    return calls


class FmpyInstance:
    """One instance of an FMU of either standard straight through fmpy's FMU2Slave or
    FMU3Slave, as an importing tool drives it (not through our Component): variables by
    name, the FMI 3.0 log kept as (status, message) in ``messages``; instantiated on
    ``with``, freed on leaving it."""

    def __init__(self, path, folder, name="block"):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave
        self.md = read_model_description(str(path))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.messages = []
        self.time = 0.0
        self.fmu = (FMU3Slave if self.fmi3 else FMU2Slave)(
            guid=self.md.guid, unzipDirectory=extract(str(path), str(folder)),
            modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)

    def __enter__(self):
        if self.fmi3:
            self.fmu.instantiate(loggingOn=True, logMessage=self._log)
        else:
            self.fmu.instantiate(loggingOn=True)
        return self

    def __exit__(self, *exc):
        self.fmu.freeInstance()

    def _log(self, env, status, category, message):
        self.messages.append((status, message.decode()))

    def enter_initialization(self, start=0.0):
        if not self.fmi3:
            self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode(**({"startTime": start} if self.fmi3 else {}))
        self.time = start

    def set(self, name, value):
        kind = self.types[name]
        if self.fmi3:
            setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32,
                      "Boolean": self.fmu.setBoolean}[kind]
        else:
            setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger,
                      "Boolean": self.fmu.setBoolean}[kind]
        setter([self.vr[name]], [value])

    def values(self, names):
        get = self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal
        return get([self.vr[n] for n in names])

    def get(self, name):
        return self.values([name])[0]

    def do_step(self, t, h):
        self.fmu.doStep(t, h)
        self.time = t + h

    def step(self, h=STEP):
        """One communication step from the instance's own time."""
        self.do_step(self.time, h)
        self.time = round(self.time, 10)
