"""The native C plant (fmus/plant/native) against the Python plant and the FMI standard."""
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from heli_cosim.cli import main, make_system
from heli_cosim.component import Component, ComponentError
from heli_cosim.master import Master
from heli_cosim.native import build_native_plant
from heli_cosim.recorders import MemoryRecorder

from helpers import default_experiment, open_block, run

IDEAL = {"counts_e": 0, "counts_p": 0, "counts_t": 0}


@pytest.fixture(scope="session")
def native(fmus, tmp_path_factory):
    return build_native_plant(tmp_path_factory.mktemp("native"), fmus["plant"])


def test_passes_fmpy_validation_and_needs_no_python(native, fmus):
    assert validate_fmu(str(native)) == []
    md = read_model_description(str(native))
    assert md.coSimulation.needsExecutionTool is False
    assert md.coSimulation.modelIdentifier == "HelicopterPlantNative"
    assert default_experiment(native) == default_experiment(fmus["plant"]) == (0, 0.01, 200)


def test_same_connectors_parameters_units_and_defaults(native, fmus):
    def contract(path):
        md = read_model_description(str(path))
        return {v.name: (v.valueReference, v.type, v.causality, v.variability, v.unit, v.start)
                for v in md.modelVariables}
    assert contract(native) == contract(fmus["plant"])


def square_mission(plant_fmu, **plant):
    system = make_system("square")
    system.replace("plant", plant_fmu)
    for name, value in plant.items():
        system.set_parameter("plant", name, value)
    memory = MemoryRecorder()
    result = Master(system).run(200.0, [memory])
    assert result.completed, result.error
    return memory.arrays()


def test_agrees_with_the_python_plant_over_the_square_mission(native, fmus):
    """Closed loop, 200 s, ideal sensors: the same trajectory to 1e-9 rad."""
    python, c = square_mission(fmus["plant"], **IDEAL), square_mission(native, **IDEAL)
    worst = {axis: float(np.max(np.abs(python[f"plant.{axis}_true"] - c[f"plant.{axis}_true"])))
             for axis in ("elevation", "pitch", "travel")}
    print("native vs Python plant, largest angle deviation [rad]:", worst)
    assert len(python["time"]) == len(c["time"]) == 20001
    assert max(worst.values()) <= 1e-9
    assert np.ptp(c["plant.travel_true"]) > np.radians(19)   # the 20° square was flown


def test_open_loop_with_encoders_and_stops(native, fmus):
    """Strong voltages drive pitch and elevation into the stops; encoders on."""
    def inputs(t):
        return {"Vf": 12.0 if t < 3 else -8.0, "Vb": 2.0}
    outputs = ["elevation", "pitch", "travel", "pitch_true", "elevation_true"]
    with open_block(fmus, "plant") as a, open_block({"plant": native}, "plant") as b:
        _, ya = run(a, 8.0, inputs, outputs)
        _, yb = run(b, 8.0, inputs, outputs)
    for name in outputs:
        assert np.max(np.abs(ya[name] - yb[name])) <= 1e-9, name
    assert np.isclose(yb["pitch_true"].max(), np.radians(85))     # the stop was hit


def test_errors_are_fmi2Error_and_name_the_variable(native):
    with Component("plant", native) as c:
        c.instantiate()
        c.set("Vop", -1.0)
        c.setup(0.0, None)
        with pytest.raises(ComponentError, match="Vop"):
            c.exit_initialization()
        assert "must be > 0" in c.last_message()
    with Component("plant", native) as c:
        c.instantiate()
        c.setup(0.0, None)
        c.exit_initialization()
        with pytest.raises(ComponentError, match="input 'Vf'"):
            c.set("Vf", float("nan"))
        with pytest.raises(ComponentError, match="parameter 'a1_e' is fixed"):
            c.set("a1_e", 1.0)
        # fmi2Error, not fmi2Fatal: the instance goes on
        c.set("Vf", 1.0)
        c.do_step(0.0, 0.01)
        assert c.get("elevation_true") > 0


def test_state_get_set_and_serialise_repeat_exactly(native):
    with open_block({"plant": native}, "plant") as c:
        fmu = c.instance
        c.set("Vf", 3.0)
        for k in range(50):
            c.do_step(k * 0.01, 0.01)
        state = fmu.getFMUstate()
        blob = fmu.serializeFMUstate(state)
        for k in range(50, 100):
            c.do_step(k * 0.01, 0.01)
        ahead = c.get("pitch_true")
        fmu.setFMUstate(fmu.deSerializeFMUstate(blob))
        assert c.get("pitch_true") != ahead
        for k in range(50, 100):
            c.do_step(k * 0.01, 0.01)
        assert c.get("pitch_true") == ahead
        fmu.freeFMUstate(state)


def test_build_native_from_the_command_line(tmp_path, capsys):
    assert main(["build", "--native", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "HelicopterPlantNative.fmu").is_file()
    assert "HelicopterPlantNative.fmu" in capsys.readouterr().out


def test_swaps_in_with_replace(native, tmp_path, capsys):
    code = main(["run", "--mission", "hover", "--stop-time", "5", "--out", str(tmp_path),
                 "--replace", f"plant={native}"])
    assert code == 0, capsys.readouterr().err
