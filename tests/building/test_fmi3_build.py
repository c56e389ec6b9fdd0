"""The four blocks as FMI 3.0 FMUs (heli-cosim build --fmi-version 3), checked against
their FMI 2.0 builds: the same declarations, the same numbers, the same errors; driven
through fmpy's own FMI 3.0 classes, as an importing tool would."""
import math
import shutil
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from heli_cosim.blocks.python_fmus import BLOCKS, build_all
from heli_cosim.cli.main import main

from support.helpers import FmpyInstance


@pytest.fixture(scope="session")
def fmus3(tmp_path_factory):
    return build_all(tmp_path_factory.mktemp("fmus3"), fmi_version=3)


def _declared(md):
    """What the two standards must agree on, by name: causality, variability, type,
    unit, description, start; and the ModelStructure by names."""
    fmi2_types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    by_vr = {v.valueReference: v.name for v in md.modelVariables}
    variables = {v.name: (v.causality, v.variability, fmi2_types.get(v.type, v.type),
                          v.unit, v.description, v.start)
                 for v in md.modelVariables if v.causality != "independent"}
    def names(unknown):          # (None: no dependencies attribute, on every known)
        deps = unknown.dependencies
        return None if deps is None else sorted(by_vr[d.valueReference] for d in deps)
    outputs = {by_vr[u.variable.valueReference]: names(u) for u in md.outputs}
    initial = {by_vr[u.variable.valueReference]: names(u) for u in md.initialUnknowns}
    derivatives = [by_vr[u.variable.valueReference] for u in md.derivatives]
    return variables, outputs, initial, derivatives


@pytest.mark.parametrize("block", BLOCKS)
def test_fmi3_build_declares_what_the_fmi2_build_does(fmus, fmus3, block):
    md2 = read_model_description(str(fmus[block]))
    md3 = read_model_description(str(fmus3[block]))
    assert md3.fmiVersion == "3.0" and md3.coSimulation is not None
    # (the plant, with continuous states, offers model exchange too: both builds)
    assert (md3.modelExchange is not None) == (block == "plant") == \
        (md2.modelExchange is not None)
    assert md3.scheduledExecution is None
    assert _declared(md3) == _declared(md2)
    units = {u.name: [(b.rad, b.s, b.kg, b.m, b.A) for b in [u.baseUnit]] for u in
             md2.unitDefinitions}
    assert {u.name: [(b.rad, b.s, b.kg, b.m, b.A) for b in [u.baseUnit]]
            for u in md3.unitDefinitions} == {**units, "s": [(0, 1, 0, 0, 0)]}
    time = [v for v in md3.modelVariables if v.causality == "independent"]
    assert [(v.name, v.type, v.unit) for v in time] == [("time", "Float64", "s")]
    # the same value references in both builds, time after the block's own variables
    assert {v.name: v.valueReference for v in md2.modelVariables} == \
        {v.name: v.valueReference for v in md3.modelVariables if v.name != "time"}
    assert {v.type for v in md3.modelVariables} <= {"Float64", "Int32", "Boolean"}
    assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate
    assert md3.coSimulation.canHandleVariableCommunicationStepSize
    assert (md3.defaultExperiment.stopTime, md3.defaultExperiment.stepSize) == \
        (md2.defaultExperiment.stopTime, md2.defaultExperiment.stepSize)


@pytest.mark.parametrize("block", BLOCKS)
def test_fmi3_build_passes_fmpy_validation(fmus3, block):
    assert validate_fmu(str(fmus3[block])) == []


def test_fmi3_build_ships_its_launcher_and_not_the_fmi2_plumbing(fmus3):
    names = zipfile.ZipFile(fmus3["plant"]).namelist()
    assert "binaries/x86_64-linux/HelicopterPlant.pythonfmu.so" in names
    assert "binaries/x86_64-linux/HelicopterPlant.python.cfg" in names
    python = [n for n in names if n.endswith(".py") and "/common/" in n]
    assert any(n.endswith("common/slave3.py") for n in python)
    assert not any(n.endswith("common/slave.py") for n in python)


def _inputs(md, t):
    """A test input for every input: distinct small sinusoids."""
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    return {n: 0.2 * math.sin((k + 1) * 0.7 * t) for k, n in enumerate(names)}


@pytest.mark.parametrize("block", BLOCKS)
def test_fmi3_block_equals_its_fmi2_build_bit_for_bit(fmus, fmus3, block, tmp_path):
    runs = []
    for version, path in ((2, fmus[block]), (3, fmus3[block])):
        with FmpyInstance(path, tmp_path / str(version)) as c:
            outputs = [v.name for v in c.md.modelVariables if v.causality == "output"]
            c.enter_initialization()
            c.fmu.exitInitializationMode()
            rows = []
            for _ in range(300):
                for name, value in _inputs(c.md, c.time).items():
                    c.set(name, value)
                rows.append(c.values(outputs))
                c.step()
            c.fmu.terminate()
        runs.append(rows)
    assert runs[0] == runs[1]
    assert any(v != 0 for row in runs[1] for v in row)


def test_fmi3_state_get_set_and_serialise(fmus3, tmp_path):
    with FmpyInstance(fmus3["plant"], tmp_path) as c:
        c.enter_initialization()
        c.fmu.exitInitializationMode()
        outputs = ["elevation_true", "pitch_true", "travel_true", "time"]
        for _ in range(50):
            c.set("Vf", 1.5), c.set("Vb", 1.0)
            c.step()
        state = c.fmu.getFMUState()
        saved_time = c.time

        def go_on():
            for _ in range(40):
                c.set("Vf", 2.0), c.set("Vb", 0.5)
                c.step()
            return c.values(outputs)
        first = go_on()
        c.fmu.setFMUState(state)
        c.time = saved_time
        assert go_on() == first
        blob = c.fmu.serializeFMUState(state)
        c.fmu.freeFMUState(state)
        restored = c.fmu.deserializeFMUState(blob)
        c.fmu.setFMUState(restored)
        c.time = saved_time
        assert go_on() == first
        assert first[3] == pytest.approx(0.9)        # the independent variable follows
        c.fmu.freeFMUState(restored)
        c.fmu.terminate()


def _fails(call):
    with pytest.raises(FMICallException) as failed:
        call()
    return failed.value


def test_fmi3_bad_input_is_an_error_naming_the_variable_not_fatal(fmus3, tmp_path):
    with FmpyInstance(fmus3["plant"], tmp_path, "plant") as c:
        c.enter_initialization()
        failed = _fails(lambda: c.set("Vf", float("nan")))
        assert "status 3" in str(failed)                  # fmi3Error, not fmi3Fatal (4)
        status, message = c.messages[-1]
        assert status == 3 and "input 'Vf' = nan is not finite" in message
        # after fmi3Error: fmi3Reset, and the instance works again
        c.fmu.reset()
        c.enter_initialization()
        c.set("Vf", 1.0)
        c.fmu.exitInitializationMode()
        c.step()
        assert c.get("elevation_true") != 0
        # a fixed parameter after the end of initialisation
        _fails(lambda: c.set("a1_e", 1.0))
        assert "parameter 'a1_e' is fixed" in c.messages[-1][1] and c.messages[-1][0] == 3


def test_fmi3_parameter_out_of_range_is_an_error_at_the_end_of_initialisation(fmus3, tmp_path):
    with FmpyInstance(fmus3["attitude_ctrl"], tmp_path, "att") as c:
        c.enter_initialization()
        c.set("f_e", -1.0)
        _fails(c.fmu.exitInitializationMode)
        assert c.messages[-1][0] == 3 and \
            "parameter 'f_e' = -1.0 is invalid" in c.messages[-1][1]
    with FmpyInstance(fmus3["attitude_ctrl"], tmp_path / "again", "att2") as other:
        other.enter_initialization()                 # the FMU still works
        other.fmu.exitInitializationMode()
        other.step()
        other.fmu.terminate()


def test_build_fmi_version_3_on_the_command_line(tmp_path, capsys):
    assert main(["build", "--fmi-version", "3", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in lines] == list(BLOCKS)
    for line in lines:
        path = line.split(": ", 1)[1]
        assert read_model_description(path).fmiVersion == "3.0"
    shutil.rmtree(tmp_path)


def test_build_refuses_an_unknown_fmi_version(capsys):
    with pytest.raises(SystemExit) as done:
        main(["build", "--fmi-version", "4"])
    assert done.value.code == 2
    assert "--fmi-version" in capsys.readouterr().err
