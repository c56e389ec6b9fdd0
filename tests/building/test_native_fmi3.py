"""The same native model.c files behind FMI 3.0 (fmus/common/native/fmi3Functions.c):
each block as an FMI 3.0 co-simulation FMU, its description made from the FMI 2.0 one,
its outputs bit for bit those of the Python block, its errors the same."""
import math
import shutil
import zipfile

import fmpy
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from heli_cosim.blocks.python_fmus import BLOCKS
from heli_cosim.blocks.native import build_native, native_identifier
from heli_cosim.validation.references import SCENARIOS, STEP, drive, run_scenario

from support.helpers import FmpyInstance
from support.symbols import MATH, RUNTIME, undefined_symbols


@pytest.fixture(scope="module")
def fmi3_fmus(fmus, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmi3")
    return {block: build_native(block, folder, fmus[block], fmi_version="3.0")
            for block in BLOCKS}


def test_descriptions_pass_fmpy_validation_and_match_fmi2(fmi3_fmus, native_fmus):
    names = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    for block, path in fmi3_fmus.items():
        assert validate_fmu(str(path)) == [], block
        md3, md2 = (read_model_description(str(p)) for p in (path, native_fmus[block]))
        assert md3.fmiVersion == "3.0"
        assert md3.coSimulation.modelIdentifier == native_identifier(block)
        (time,) = [v for v in md3.modelVariables if v.causality == "independent"]
        assert time.name == "time"
        three = {v.name: (v.valueReference, v.type, v.causality, v.unit, v.start)
                 for v in md3.modelVariables if v is not time}
        two = {v.name: (v.valueReference, names[v.type], v.causality, v.unit, v.start)
               for v in md2.modelVariables}
        assert three == two
        assert [(u.variable.name, sorted(d.name for d in u.dependencies or []))
                for u in md3.outputs] == [
            (u.variable.name, sorted(d.name for d in u.dependencies or []))
            for u in md2.outputs]
        files = zipfile.ZipFile(path).namelist()
        assert "sources/fmi3Functions.c" in files and "sources/fmi2Functions.c" not in files
        assert "sources/buildDescription.xml" in files


@pytest.mark.parametrize("block", BLOCKS)
def test_reference_scenario_bit_identical_through_fmi3(fmi3_fmus, fmus, block, tmp_path):
    stop, every, inputs = SCENARIOS[block]
    python = run_scenario(block, fmus[block])
    outputs = python[0][1:]
    with FmpyInstance(fmi3_fmus[block], tmp_path, "bad") as c:
        c.fmu.enterInitializationMode(startTime=0.0, stopTime=stop)
        c.fmu.exitInitializationMode()
        c.fmu.enterStepMode()
        rows = drive(c, stop, inputs, outputs, every)          # the scenario's own loop
        assert math.isclose(c.get("time"), stop)             # the independent variable
    assert rows == python[1:]


def test_state_and_errors_through_fmi3(fmi3_fmus, tmp_path):
    with FmpyInstance(fmi3_fmus["position_ctrl"], tmp_path, "bad") as c:
        c.set("g_t", 0.0)
        c.fmu.enterInitializationMode()
        with pytest.raises(Exception):
            c.fmu.exitInitializationMode()
        assert c.messages[-1] == (3, "bad (PositionController): parameter 'g_t' = 0.0 is "
                                     "invalid: must be > 0")
        c.fmu.reset()
        c.fmu.enterInitializationMode()
        c.fmu.exitInitializationMode()
        with pytest.raises(Exception):
            c.set("travel", math.nan)
        assert c.messages[-1][1] == "bad (PositionController): input 'travel' = nan is not finite"
        with pytest.raises(Exception):
            c.set("rcita", False)
        assert "parameter 'rcita' is fixed" in c.messages[-1][1]
        c.set("travel", 0.2)
        for k in range(50):
            c.fmu.doStep(k * STEP, STEP)
        state = c.fmu.getFMUState()
        blob = c.fmu.serializeFMUState(state)
        for k in range(50, 100):
            c.fmu.doStep(k * STEP, STEP)
        ahead = c.get("pitch_ref")
        restored = c.fmu.deserializeFMUState(blob)
        c.fmu.setFMUState(restored)
        for k in range(50, 100):
            c.fmu.doStep(k * STEP, STEP)
        assert c.get("pitch_ref") == ahead
        c.fmu.freeFMUState(state)
        c.fmu.freeFMUState(restored)


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's build needs cmake")
def test_fmpy_builds_the_fmi3_binary_from_the_sources(fmi3_fmus, fmus, tmp_path):
    """sources/buildDescription.xml lists the files; the binary imports only libm."""
    from fmpy.build import build_platform_binary
    block = "attitude_ctrl"
    folder = tmp_path / "fmu"
    with zipfile.ZipFile(fmi3_fmus[block]) as z:
        z.extractall(folder)
    shutil.rmtree(folder / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(folder, tmp_path / "build")
    binary = folder / "binaries" / fmpy.platform_tuple / f"{native_identifier(block)}.so"
    assert undefined_symbols(binary) - RUNTIME <= MATH
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for item in sorted(folder.rglob("*")):
            if item.is_file():
                z.write(item, item.relative_to(folder).as_posix())
    with FmpyInstance(rebuilt, tmp_path / "run", "bad") as c:
        c.fmu.enterInitializationMode()
        c.fmu.exitInitializationMode()
        c.set("pitch", 0.1)
        assert c.get("Vf") < 0 < c.get("Vb")         # pitch above its reference: tilt back
