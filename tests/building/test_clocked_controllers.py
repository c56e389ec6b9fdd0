"""The two controllers as clocked FMI 3.0 FMUs (build --native --fmi-version 3 --clocked):
the same model.c, fmi3Functions.c and instance.c as the unclocked native FMI 3.0 FMU, one
input clock `sample` of 10 ms clocking every input and output, and all three interfaces
on the same binary. Driven here straight through fmpy's low-level classes (FMU3Slave with
event mode, FMU3Model, FMU3ScheduledExecution), each activation's outputs equal the
unclocked FMU's at that communication point bit for bit, and a closed-loop run of today's
master is reproduced from its recorded inputs; the modes refuse what is out of them with
fmi3Error and a message naming the call and the mode."""
import math
import xml.etree.ElementTree as ET
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import (FMU3Slave, fmi3Float64, fmi3IntervalChanged, fmi3IntervalQualifier,
                       fmi3IntervalUnchanged, fmi3ValueReference)
from fmpy.validation import validate_fmu

from heli_cosim.blocks.native import (CLOCKED_BLOCKS, build_native, native_identifier)
from heli_cosim.blocks.native_description import CLOCK_NAME
from heli_cosim.blocks.python_fmus import BLOCKS
from heli_cosim.cli.main import main
from support.clocked import (INTERFACES, STEP, Instance, clocked_rows, outputs_of,
                             scenario_inputs, unclocked_rows)


@pytest.fixture(scope="module")
def built(fmus, tmp_path_factory):
    """block -> (clocked FMU, unclocked native FMI 3.0 FMU)."""
    folder = tmp_path_factory.mktemp("clocked")
    return {block: (build_native(block, folder, fmus[block], fmi_version=3, platforms=None,
                                 clocked=True),
                    build_native(block, folder, fmus[block], fmi_version=3, platforms=None))
            for block in CLOCKED_BLOCKS}


def test_descriptions(built):
    for block, (clocked, plain) in built.items():
        assert validate_fmu(str(clocked)) == [], block
        md, md0 = read_model_description(str(clocked)), read_model_description(str(plain))
        identifier = native_identifier(block, clocked=True)
        assert identifier == f"{BLOCKS[block]}NativeClocked" and clocked.name == f"{identifier}.fmu"
        assert md.fmiVersion == "3.0"
        for interface in (md.coSimulation, md.modelExchange, md.scheduledExecution):
            assert interface.modelIdentifier == identifier
        assert md.coSimulation.hasEventMode and not md0.coSimulation.hasEventMode
        assert md.numberOfEventIndicators == 0 and not md.derivatives
        (clock,) = [v for v in md.modelVariables if v.type == "Clock"]
        time_vr = next(v.valueReference for v in md.modelVariables if v.name == "time")
        assert (clock.name, clock.causality, clock.intervalVariability, clock.valueReference) \
            == (CLOCK_NAME, "input", "fixed", time_vr + 1)
        # fmpy 0.3.32 reads intervalVariability but not intervalDecimal: from the XML
        assert clock.intervalDecimal in (None, 0.01)
        root = ET.fromstring(zipfile.ZipFile(clocked).read("modelDescription.xml"))
        assert root.find("ModelVariables/Clock").get("intervalDecimal") == "0.01"
        for v in md.modelVariables:
            clocked_by = [c.name for c in v.clocks or []]
            assert clocked_by == ([CLOCK_NAME] if v.causality in ("input", "output")
                                 and v.type != "Clock" else []), v.name
        # the same variables as the unclocked description (variability aside), the clock added
        same = lambda m: {v.name: (v.valueReference, v.type, v.causality, v.unit, v.start)
                          for v in m.modelVariables if v.type != "Clock"}
        assert same(md) == same(md0)
        # the same C files, byte for byte, but the generated variables.h
        z, z0 = zipfile.ZipFile(clocked), zipfile.ZipFile(plain)
        sources = sorted(n for n in z.namelist() if n.startswith("sources/"))
        assert sources == sorted(n for n in z0.namelist() if n.startswith("sources/"))
        for name in sources:
            if name.endswith(".c") or name.endswith(".h") and "variables" not in name:
                assert z.read(name) == z0.read(name), name
        assert b"#define HELI_CLOCKED 1" in z.read("sources/variables.h")
        assert b"HELI_CLOCKED" not in z0.read("sources/variables.h")


@pytest.mark.parametrize("interface", INTERFACES)
@pytest.mark.parametrize("block", CLOCKED_BLOCKS)
def test_activations_equal_the_unclocked_fmu_bit_for_bit(built, block, interface, tmp_path):
    clocked, plain = built[block]
    inputs = scenario_inputs(block)
    expected = unclocked_rows(plain, tmp_path / "plain", inputs)
    assert clocked_rows(clocked, tmp_path / "clocked", interface, inputs) == expected


def test_another_interval_set_in_initialisation(built, tmp_path):
    """An interval of 20 ms set in initialisation mode: doStep(t, 0.02)'s advance."""
    clocked, plain = built["position_ctrl"]
    inputs = scenario_inputs("position_ctrl")
    expected = unclocked_rows(plain, tmp_path / "plain", inputs, step=0.02, ticks=150)
    assert clocked_rows(clocked, tmp_path / "clocked", "se", inputs, step=0.02, ticks=150,
                        interval=0.02) == expected


@pytest.fixture(scope="module")
def closed_loop():
    """Today's master on the native FMI 3.0 FMUs (the square mission, 3 s): every output
    at every communication point, and the connections."""
    import heli_cosim
    from heli_cosim.helicopter.runner import make_system
    result = heli_cosim.simulate("square", stop_time=3.0, native=True, fmi_version=3)
    assert result.completed
    return result, make_system("square").connections


@pytest.mark.parametrize("interface", INTERFACES)
def test_closed_loop_run_reproduced_from_its_recorded_inputs(built, closed_loop, interface,
                                                            tmp_path):
    result, connections = closed_loop
    ticks = len(result.time)
    assert [k * STEP for k in range(ticks)] == list(result.time)
    for block, (clocked, _) in built.items():
        feeds = {c.input: f"{c.source}.{c.output}" for c in connections if c.target == block}
        inputs = lambda k, t: {name: float(result[column][k]) for name, column in feeds.items()}
        rows = clocked_rows(clocked, tmp_path / block, interface, inputs, ticks=ticks)
        outputs = outputs_of(read_model_description(str(clocked)))
        for i, name in enumerate(outputs):
            assert [row[i] for row in rows] == list(result[f"{block}.{name}"]), (block, name)


def test_outputs_held_between_activations(built, tmp_path):
    clocked, _ = built["attitude_ctrl"]
    c = Instance(clocked, tmp_path / "cs", "cs")
    names = outputs_of(c.md)
    c.initialise()
    c.fmu.setClock([c.vr[CLOCK_NAME]], [True])
    c.set({"pitch": 0.1})
    c.fmu.updateDiscreteStates()
    held = c.get(names)
    assert held[0] < 0 < held[1]                    # pitch above its reference: tilt back
    c.fmu.enterStepMode()
    for k in range(5):
        c.fmu.doStep(k * STEP, STEP)
        assert c.get(names) == held
    c.fmu.enterEventMode()
    c.set({"pitch": -0.1})                          # set, the clock inactive: no activation
    c.fmu.updateDiscreteStates()
    assert c.get(names) == held
    assert c.fmu.getFloat64([c.vr["time"]]) == [5 * STEP]
    c.free()
    m = Instance(clocked, tmp_path / "me", "me")
    m.initialise()
    m.fmu.setClock([m.vr[CLOCK_NAME]], [True])
    m.set({"pitch": 0.1})
    m.fmu.updateDiscreteStates()
    held = m.get(names)
    m.fmu.enterContinuousTimeMode()
    for t in (0.003, 0.007):
        m.fmu.setTime(t)
        m.fmu.completedIntegratorStep()
        assert m.get(names) == held
    assert m.fmu.getNumberOfContinuousStates() == 0 == m.fmu.getNumberOfEventIndicators()
    m.free()


def test_fmu_state_in_event_mode(built, tmp_path):
    clocked, _ = built["position_ctrl"]
    c = Instance(clocked, tmp_path, "cs")
    clock, names = c.vr[CLOCK_NAME], outputs_of(c.md)
    c.initialise()

    def ticks(first, last):
        for k in range(first, last):
            c.fmu.setClock([clock], [True])
            c.set({"travel": 0.2})
            c.fmu.updateDiscreteStates()
            c.fmu.enterStepMode()
            c.fmu.doStep(k * STEP, STEP)
            c.fmu.enterEventMode()
        return c.get(names)

    ticks(0, 50)
    state = c.fmu.getFMUState()
    blob = c.fmu.serializeFMUState(state)
    ahead = ticks(50, 100)
    restored = c.fmu.deserializeFMUState(blob)
    c.fmu.setFMUState(restored)
    assert ticks(50, 100) == ahead
    c.fmu.freeFMUState(state)
    c.fmu.freeFMUState(restored)
    c.free()


def test_clock_calls(built, tmp_path):
    clocked, _ = built["position_ctrl"]
    c = Instance(clocked, tmp_path, "cs", name="p")
    clock = c.vr[CLOCK_NAME]
    vrs = (fmi3ValueReference * 1)(clock)
    intervals, qualifiers = (fmi3Float64 * 1)(), (fmi3IntervalQualifier * 1)()
    c.fmu.enterInitializationMode()
    c.fmu.getIntervalDecimal(vrs, intervals, qualifiers)
    assert (intervals[0], qualifiers[0]) == (0.01, fmi3IntervalChanged)
    c.fmu.getIntervalDecimal(vrs, intervals, qualifiers)
    assert (intervals[0], qualifiers[0]) == (0.01, fmi3IntervalUnchanged)
    shifts = (fmi3Float64 * 1)(7.0)
    c.fmu.getShiftDecimal(vrs, shifts)
    assert shifts[0] == 0.0
    for bad in (0.0, -0.01, math.inf, math.nan):
        message = c.refused(c.fmu.setIntervalDecimal, vrs, (fmi3Float64 * 1)(bad))
        assert message == (f"p (PositionController): fmi3SetIntervalDecimal: the interval of "
                           f"clock 'sample' = {bad!r} must be finite and > 0")
    c.set({"travel": 0.1})                               # clocked inputs: initialisation
    c.fmu.exitInitializationMode()
    assert c.refused(c.fmu.setIntervalDecimal, vrs, (fmi3Float64 * 1)(0.02)) == (
        "p (PositionController): fmi3SetIntervalDecimal is not allowed in event mode (the "
        "interval of clock 'sample' is fixed: set it in initialisation mode)")
    assert "fmi3GetClock: 'sample' is an input clock" in c.refused(c.fmu.getClock, [clock])
    assert c.refused(c.fmu.setClock, [clock + 1], [True]) == (
        f"p (PositionController): fmi3SetClock: no Clock variable with value reference "
        f"{clock + 1} (the input clock 'sample' is {clock})")
    assert c.refused(c.fmu.doStep, 0.0, STEP) == (
        "p (PositionController): fmi3DoStep is not allowed in event mode (enter step mode "
        "first: fmi3EnterStepMode)")
    c.set({"travel": 0.2})                               # event mode
    c.fmu.enterStepMode()
    assert c.refused(c.set, {"travel": 0.3}) == (
        "p (PositionController): setting the clocked input 'travel' is not allowed in step "
        "mode (clocked variables change only when their clock 'sample' is active: set it in "
        "event mode)")
    assert c.get(["travel"]) == [0.2]
    assert "fmi3SetClock is not allowed in step mode" in c.refused(c.fmu.setClock, [clock],
                                                                   [True])
    assert "fmi3UpdateDiscreteStates is not allowed in step mode" in c.refused(
        c.fmu.updateDiscreteStates)
    assert "fmi3SetTime is for model-exchange instances; this is a co-simulation instance" \
        in c.refused(c.fmu.fmi3SetTime, c.fmu.component, 0.0)
    c.fmu.terminate()
    c.free()


def test_refusals_of_the_other_interfaces(built, tmp_path):
    clocked, _ = built["attitude_ctrl"]
    m = Instance(clocked, tmp_path / "me", "me", name="a")
    m.initialise()
    m.fmu.enterContinuousTimeMode()
    assert m.refused(m.set, {"pitch": 0.1}) == (
        "a (AttitudeController): setting the clocked input 'pitch' is not allowed in "
        "continuous-time mode (clocked variables change only when their clock 'sample' is "
        "active: set it in event mode)")
    assert m.refused(m.fmu.updateDiscreteStates) == (
        "a (AttitudeController): fmi3UpdateDiscreteStates is not allowed in continuous-time "
        "mode")
    assert m.refused(m.fmu.fmi3EnterStepMode, m.fmu.component) == (
        "a (AttitudeController): fmi3EnterStepMode is for co-simulation instances; this is "
        "a model-exchange instance")
    m.free()
    s = Instance(clocked, tmp_path / "se", "se", name="a")
    clock = s.vr[CLOCK_NAME]
    assert s.refused(s.fmu.activateModelPartition, clock, 0.0) == (
        "a (AttitudeController): fmi3ActivateModelPartition is not allowed after "
        "instantiation (before initialisation mode)")
    s.initialise()
    s.set({"pitch": 0.1})                                # clock activation mode
    assert s.refused(s.fmu.activateModelPartition, 3, 0.0) == (
        f"a (AttitudeController): fmi3ActivateModelPartition: no Clock variable with value "
        f"reference 3 (the input clock 'sample' is {clock})")
    assert "fmi3SetClock is not allowed in clock activation mode (scheduled execution " \
        "activates 'sample' by fmi3ActivateModelPartition)" in s.refused(
            s.fmu.setClock, [clock], [True])
    s.fmu.activateModelPartition(clock, 0.0)
    s.fmu.terminate()
    s.free()


def test_event_mode_is_required_in_co_simulation(built, tmp_path):
    clocked, _ = built["position_ctrl"]
    messages = []
    with pytest.raises(Exception, match="Failed to instantiate"):
        c = Instance.__new__(Instance)
        c.messages = messages
        md = read_model_description(str(clocked))
        c.fmu = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(clocked), str(tmp_path)),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
        c.fmu.instantiate(eventModeUsed=False, logMessage=c._log)
    assert messages == [(3, "fmi3InstantiateCoSimulation: eventModeUsed is false, but this "
                            "FMU has the input clock 'sample' and an FMU with clocks needs "
                            "event mode (FMI 3.0 §4.2.1): instantiate it with eventModeUsed "
                            "= true")]


def test_build_command(tmp_path, capsys):
    assert main(["build", "--native", "--fmi-version", "3", "--clocked", "--platforms",
                 "x86_64-linux", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"{block}: {tmp_path / (native_identifier(block, True) + '.fmu')}"
                     for block in CLOCKED_BLOCKS]
    assert main(["build", "--fmi-version", "3", "--clocked", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "pythonfmu3 cannot declare a Clock variable" in err[0] \
        and "give --native" in err[0]
    assert main(["build", "--native", "--clocked", "--out", str(tmp_path)]) == 2
    assert "clocks are FMI 3.0: give --fmi-version 3" in capsys.readouterr().err


def test_validate_takes_a_clocked_controller(built, capsys):
    """validate flies an FMU with clocks through the master (its clock ticking): the same
    behaviour lines as the unclocked controller's, passed."""
    from heli_cosim.cli.main import main
    for block, (clocked, plain) in built.items():
        lines = {}
        for which, path in (("clocked", clocked), ("plain", plain)):
            code = main(["validate", str(path), "--block", block])
            out, _ = capsys.readouterr()
            assert code == 0, out
            lines[which] = [line for line in out.splitlines() if "behaviour:" in line]
            if which == "clocked":
                assert "[ok  ] input clock 'sample': fixed, ticks by itself" in out
        assert lines["clocked"] == lines["plain"] and lines["plain"], lines
