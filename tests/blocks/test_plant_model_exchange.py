"""The plant's model-exchange interface (docs/model-exchange.md, "Our plant as model
exchange"): the native FMUs, FMI 2.0 and 3.0, the Python FMI 3.0 FMU (pythonfmu3's
ModelExchange) and the Python FMI 2.0 FMU (our launcher in front of pythonfmu 0.7, which
has no model exchange), integrated by the importer's solver.

* its derivatives and event indicators are the Python model's, to the bit, at any state,
  input and time; a stop is a state event whose reset is the CS plant's (angle on the
  stop, velocity into it zeroed) and the axis rests there while pushed into it;
* fmpy's own simulate_fmu (CVODE) against the CS plant (RK4 at 10 ms) on the same held
  inputs, into a stop and out of it: the deviation is the RK4's and shrinks with its step;
* our master's model-exchange path (--replace plant=... --implementation
  plant=ModelExchange) against the CS plant on the square mission (closed loop).
"""
import csv
import ctypes
import json
import random
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Model, FMU3Slave

from heli_cosim.blocks.native import ensure_native
from heli_cosim.blocks.python_fmus import build_fmu, ensure_built
from heli_cosim.cli.main import main
from heli_cosim.fmus.plant.model import HelicopterPlantModel

BUILDS = {
    "native FMI 2.0": lambda: ensure_native(["plant"], "2.0")["plant"],
    "native FMI 3.0": lambda: ensure_native(["plant"], "3.0")["plant"],
    "Python FMI 3.0": lambda: ensure_built(["plant"], 3)["plant"],
    "Python FMI 2.0": lambda: ensure_built(["plant"], 2)["plant"],
}


@pytest.fixture(scope="module", params=list(BUILDS))
def plant_fmu(request):
    return BUILDS[request.param]()


def instantiate(fmu, messages):
    """fmpy's instantiate, the FMU's log messages appended to ``messages`` (FMI 2.0:
    through fmpy's logger proxy, which serves the last callbacks registered)."""
    def log(*args):
        messages.append(args[-1].decode(errors="replace"))
    if isinstance(fmu, (FMU3Model, FMU3Slave)):
        fmu.instantiate(logMessage=log)
        return
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    from fmpy.logging import addLoggerProxy
    addLoggerProxy(ctypes.byref(callbacks))
    fmu.instantiate(callbacks=callbacks)


class Exchange:
    """A model-exchange instance of the plant through fmpy's low-level API, in
    continuous-time mode after initialisation and the first event iteration; its log
    messages in ``messages``."""

    def __init__(self, path):
        self.md = read_model_description(path)
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        model = FMU3Model if self.fmi3 else FMU2Model
        self.fmu = model(guid=self.md.instantiationToken if self.fmi3 else self.md.guid,
                         unzipDirectory=extract(path), instanceName="plant",
                         modelIdentifier=self.md.modelExchange.modelIdentifier)
        self.messages = []
        instantiate(self.fmu, self.messages)
        if not self.fmi3:
            self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.update()
        self.fmu.enterContinuousTimeMode()

    def set(self, **values):
        refs, vals = [self.vr[n] for n in values], list(values.values())
        (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(refs, vals)

    def _vector(self, call, n):
        values = (ctypes.c_double * n)()
        call(values, n)
        return list(values)

    def states(self):
        return self._vector(self.fmu.getContinuousStates, 6)

    def set_states(self, x):
        self.fmu.setContinuousStates((ctypes.c_double * 6)(*x), 6)

    def derivatives(self):
        get = self.fmu.getContinuousStateDerivatives if self.fmi3 else self.fmu.getDerivatives
        return self._vector(get, 6)

    def indicators(self):
        return self._vector(self.fmu.getEventIndicators, 4)

    def nominals(self):
        return self._vector(self.fmu.getNominalsOfContinuousStates, 6)

    def update(self):
        """The event iteration; True if the continuous states changed."""
        result = self.fmu.updateDiscreteStates() if self.fmi3 else self.fmu.newDiscreteStates()
        return bool(result[3])

    def event(self):
        self.fmu.enterEventMode()
        changed = self.update()
        self.fmu.enterContinuousTimeMode()
        return changed

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def test_the_descriptions_declare_model_exchange_where_it_is_served(plant_fmu):
    md = read_model_description(plant_fmu)
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.numberOfContinuousStates == 6 and md.numberOfEventIndicators == 4
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == ["elevation_true", "elevation_rate", "pitch_true", "pitch_rate",
                      "travel_true", "travel_rate"]
    assert [d.variable.name for d in md.derivatives][1] == "der(elevation_rate)"
    # the outputs depend on the states they are computed from, on no input
    deps = {o.variable.name: [d.name for d in o.dependencies] for o in md.outputs}
    assert deps["elevation"] == ["elevation_true"] and deps["pitch_rate"] == ["pitch_rate"]


def test_without_our_launcher_the_python_fmi2_plant_is_co_simulation_only(tmp_path):
    """pythonfmu 0.7's binary exports no model-exchange function: the FMI 2.0 Python
    plant built with it alone (launcher=False) declares co-simulation only."""
    path = build_fmu("plant", tmp_path, launcher=False, fmi_version=2)
    md = read_model_description(path)
    assert md.modelExchange is None and md.coSimulation is not None


def test_derivatives_and_indicators_are_the_python_models(plant_fmu):
    """At random states (inside the stops), inputs (some beyond the amplifier's limit)
    and times, the FMU's derivatives, event indicators and nominals are those of
    HelicopterPlantModel.state_derivatives / event_indicators / nominals, bit for bit."""
    fmu, model, rng = Exchange(plant_fmu), HelicopterPlantModel(), random.Random(34)
    try:
        assert fmu.nominals() == model.nominals()
        for _ in range(50):
            x = [rng.uniform(-0.7, 0.7), rng.uniform(-2, 2), rng.uniform(-1.4, 1.4),
                 rng.uniform(-3, 3), rng.uniform(-4, 4), rng.uniform(-1, 1)]
            vf, vb, t = rng.uniform(-40, 40), rng.uniform(-40, 40), rng.uniform(0, 200)
            fmu.set(Vf=vf, Vb=vb)
            fmu.fmu.setTime(t)
            fmu.set_states(x)
            model.Vf, model.Vb, model.x, model.time = vf, vb, list(x), t
            assert fmu.states() == x
            assert fmu.derivatives() == model.state_derivatives()
            assert fmu.indicators() == model.event_indicators()
    finally:
        fmu.close()


def test_a_stop_is_a_state_event_and_its_reset(plant_fmu):
    """Past the upper elevation stop and moving into it: the event puts the angle on
    the stop and zeroes the velocity (as the CS plant does after an RK4 substep); pushed
    into it, the axis rests (its derivatives zero, its indicator the acceleration); when
    the motors pull it away, that indicator changes sign and the next event frees it."""
    fmu, model = Exchange(plant_fmu), HelicopterPlantModel()
    top = model.p.elevation_max
    try:
        fmu.set(Vf=10.0, Vb=10.0)
        fmu.fmu.setTime(1.0)
        fmu.set_states([top + 1e-3, 0.4, 0.1, 0.0, 0.0, 0.0])
        assert fmu.indicators()[0] < 0                       # crossed: the event is due
        assert fmu.event() is True
        x = fmu.states()
        assert x[:2] == [top, 0.0] and x[2:] == [0.1, 0.0, 0.0, 0.0]
        dx = fmu.derivatives()
        assert dx[0] == dx[1] == 0.0 and dx[3] != 0.0        # elevation rests, pitch moves
        assert fmu.indicators()[0] > 0                       # the push into the stop
        assert fmu.event() is False                          # nothing more to do there
        fmu.set(Vf=-5.0, Vb=-5.0)                            # the motors pull it down
        assert fmu.indicators()[0] < 0
        assert fmu.event() is False                          # freed, the state unchanged
        assert fmu.derivatives()[1] < 0                      # and it falls away
        assert fmu.indicators()[0] == 0.0                    # on the stop, free
    finally:
        fmu.close()


def _held_inputs(seed=7, seconds=20.0, hold=0.5):
    """Piecewise-constant voltages for fmpy (a repeated time is a step), changing every
    ``hold`` s; one stretch drives the elevation into its upper stop and out again."""
    rng = random.Random(seed)
    rows, t = [], 0.0
    levels = []
    while t < seconds - 1e-9:
        vf, vb = rng.uniform(-2.5, 2.7), rng.uniform(-2.5, 2.7)
        if 6.0 <= t < 9.0:
            vf = vb = 14.0                                   # up against the stop
        elif 9.0 <= t < 10.0:
            vf = vb = -5.0                                   # and pulled away
        levels.append((t, vf, vb))
        t += hold
    for k, (t0, vf, vb) in enumerate(levels):
        t1 = levels[k + 1][0] if k + 1 < len(levels) else seconds
        rows += [(t0, vf, vb), (t1, vf, vb)]
    signals = np.array(rows, dtype=[("time", np.float64), ("Vf", np.float64),
                                    ("Vb", np.float64)])
    return signals, levels


def _cs_plant(levels, seconds, step=0.01, substeps=1):
    """The CS plant's true states at every communication point, inputs held."""
    model = HelicopterPlantModel(substeps=substeps)
    n = int(round(seconds / step))
    out = [list(model.x)]
    k = 0
    for i in range(n):
        t = i * step
        while k + 1 < len(levels) and levels[k + 1][0] <= t + 1e-9:
            k += 1
        model.Vf, model.Vb = levels[k][1], levels[k][2]
        model.step(t, step)
        out.append(list(model.x))
    return np.array(out)


def test_fmpy_simulate_fmu_integrates_it_close_to_the_cs_plant(plant_fmu):
    """fmpy's simulate_fmu (ModelExchange, CVODE at a relative tolerance of 1e-8) on 20 s
    of held voltages (the elevation meets its lower stop at 3.3 s, is pressed against the
    upper one from 7 s to 9 s, then pulled away) against the CS plant (RK4 at 10 ms).
    Pitch and travel, which meet no stop, differ by 2.2e-6 and 6.1e-7 rad, the same with
    RK4 at 1 ms: the integrators' tolerances, not the model; the elevation by up to 3.3e-3 rad, because the CS plant finds an impact
    at the end of its RK4 step, the model exchange where it is: a difference of the
    order of the step, which shrinks with it (RK4 at 1 ms, substeps=10: 3.5e-4 rad), so
    the model exchange is the CS plant's limit."""
    signals, levels = _held_inputs()
    result = simulate_fmu(plant_fmu, fmi_type="ModelExchange", stop_time=20.0,
                          input=signals, output_interval=0.01, relative_tolerance=1e-8,
                          output=["elevation_true", "elevation_rate", "pitch_true",
                                  "travel_true"])
    times = np.round(np.arange(0, 2001) * 0.01, 10)
    last = {round(float(t), 10): i for i, t in enumerate(result["time"])}  # after events
    rows = result[[last[t] for t in times]]
    me = np.column_stack([rows["elevation_true"], rows["pitch_true"], rows["travel_true"]])
    assert np.max(rows["elevation_true"]) == pytest.approx(HelicopterPlantModel().p
                                                           .elevation_max, abs=1e-12)
    pressed = (times > 7.5) & (times < 9.0)                  # resting against the stop
    assert np.all(rows["elevation_rate"][pressed] == 0.0)
    pulled = (times > 9.5) & (times < 10.0)                  # away from it again
    assert np.all(rows["elevation_true"][pulled] < HelicopterPlantModel().p.elevation_max)
    deviation = {}
    for substeps in (1, 10):
        cs = _cs_plant(levels, 20.0, substeps=substeps)[:, [0, 2, 4]]
        deviation[substeps] = np.max(np.abs(me - cs), axis=0)
        assert np.all(cs[pressed, 0] == HelicopterPlantModel().p.elevation_max)
    print(f"\nME vs CS max |difference| (elevation, pitch, travel) rad: RK4 10 ms "
          f"{deviation[1]}, RK4 1 ms {deviation[10]}")
    assert np.all(deviation[1][1:] < 1e-4)                   # pitch, travel: tolerances
    assert deviation[1][0] < 5e-3                            # elevation: the impacts
    assert deviation[10][0] < deviation[1][0] / 5            # ... of the order of the step


def _results(folder):
    with open(folder / "results.csv") as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


@pytest.fixture(scope="module")
def square_cs(tmp_path_factory):
    out = tmp_path_factory.mktemp("cs")
    assert main(["run", "--mission", "square", "--stop-time", "40", "--out", str(out)]) == 0
    return _results(out)


def test_the_masters_model_exchange_path_flies_the_square_mission(plant_fmu, square_cs,
                                                                  tmp_path):
    """--replace plant=<ME FMU> --implementation plant=ModelExchange: the master
    integrates the plant with CVODE (an input event at every 10 ms step) in the closed
    loop of the square mission's first 40 s. Against the CS plant: not bit-identical (the
    integrators differ, and a count of the encoders more or less feeds back through the
    controllers), measured at most 4.4e-4 rad in elevation, 2.2e-2 rad in pitch (its fast
    transients) and 2.2e-4 rad in travel over the full 200 s with the native FMI 2.0
    plant."""
    assert main(["run", "--mission", "square", "--stop-time", "40", "--replace",
                 f"plant={plant_fmu}", "--implementation", "plant=ModelExchange",
                 "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    how = summary["model_exchange"]["plant"]
    assert how["continuous_states"] == 6 and how["event_indicators"] == 4
    assert how["events"]["input"] >= 3000
    me = _results(tmp_path)
    assert me["time"].tolist() == square_cs["time"].tolist()
    deviation = {axis: float(np.max(np.abs(me[f"plant.{axis}_true"]
                                           - square_cs[f"plant.{axis}_true"])))
                 for axis in ("elevation", "pitch", "travel")}
    print(f"\nsquare mission 40 s, ME vs CS plant, max |difference| rad: {deviation}")
    assert deviation["elevation"] < 2e-3 and deviation["travel"] < 2e-3
    assert deviation["pitch"] < 5e-2
    assert summary["tracking"]["verdict"] == "ok" and summary["completed"]


def test_a_co_simulation_only_block_refuses_model_exchange(tmp_path):
    """The controllers have no states: their FMUs, native and Python, offer no model
    exchange, and an importer asking for it is told so."""
    for path in (ensure_native(["attitude_ctrl"], "3.0")["attitude_ctrl"],
                 ensure_built(["attitude_ctrl"], 3)["attitude_ctrl"]):
        with zipfile.ZipFile(path) as z:
            assert b"<ModelExchange" not in z.read("modelDescription.xml")
        with pytest.raises(Exception, match="not supported"):
            simulate_fmu(path, fmi_type="ModelExchange", stop_time=0.1)


def _refused(call, *args):
    """The FMI call fails with an error status (fmpy raises FMICallException)."""
    with pytest.raises(FMICallException) as failed:
        call(*args)
    assert failed.value.status == 3                          # Error, not Fatal


def _status(fmu, name, *args):
    """The status of an FMI call made on the binary directly (fmpy's classes have the
    calls of one interface only)."""
    prefix = "fmi3" if isinstance(fmu, (FMU3Model, FMU3Slave)) else "fmi2"
    return getattr(fmu.dll, prefix + name)(ctypes.c_void_p(fmu.component), *args)


def test_calls_of_the_wrong_interface_or_mode_are_refused_with_a_message(plant_fmu):
    """A model-exchange instance refuses doStep, states of the wrong length or not
    finite, and the event update outside event mode; a co-simulation instance refuses
    the model-exchange calls: Error (not Fatal) with a message, the instance usable."""
    fmu = Exchange(plant_fmu)
    try:
        flags = [ctypes.c_bool() for _ in range(3)] + [ctypes.c_double()]
        step = [ctypes.c_bool(True), *map(ctypes.byref, flags)] if fmu.fmi3 else \
            [ctypes.c_int(1)]
        assert _status(fmu.fmu, "DoStep", ctypes.c_double(0.0), ctypes.c_double(0.01),
                       *step) == 3
        _refused(fmu.fmu.setContinuousStates, (ctypes.c_double * 5)(*[0.0] * 5), 5)
        _refused(fmu.set_states, [float("nan")] + [0.0] * 5)
        _refused(fmu.update)                                 # (in continuous-time mode)
        assert fmu.derivatives() == HelicopterPlantModel().state_derivatives()   # usable
    finally:
        fmu.close()
    text = "\n".join(fmu.messages)
    assert "is for co-simulation instances" in text and "finite" in text
    assert "not allowed in continuous-time mode" in text
    md = read_model_description(plant_fmu)
    fmi3 = md.fmiVersion.startswith("3")
    cs = (FMU3Slave if fmi3 else FMU2Slave)(
        guid=md.instantiationToken if fmi3 else md.guid, unzipDirectory=extract(plant_fmu),
        instanceName="plant", modelIdentifier=md.coSimulation.modelIdentifier)
    messages = []
    instantiate(cs, messages)
    try:
        assert _status(cs, "SetTime", ctypes.c_double(1.0)) == 3
        assert _status(cs, "GetContinuousStates", (ctypes.c_double * 6)(),
                       ctypes.c_size_t(6)) == 3
    finally:
        cs.freeInstance()
    assert "is for model-exchange instances" in "\n".join(messages)
