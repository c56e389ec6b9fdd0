"""The native C FMUs (fmus/*/native) against the Python FMUs, the reference, and FMI.

The Python models are the reference: every output of every native block must equal its
Python block's bit for bit, on each block's standalone scenarios and in the closed loop.
"""
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from heli_cosim.blocks.python_fmus import BLOCKS
from heli_cosim.cli.main import main, make_system
from heli_cosim.master.master import Master
from heli_cosim.blocks.native import native_identifier
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.validation.references import read_reference, run_scenario

from support.helpers import default_experiment, open_block, run

IDEAL = {"counts_e": 0, "counts_p": 0, "counts_t": 0}


@pytest.mark.parametrize("block", BLOCKS)
def test_passes_fmpy_validation_and_needs_no_python(native_fmus, fmus, block):
    native = native_fmus[block]
    assert validate_fmu(str(native)) == []
    md = read_model_description(str(native))
    assert md.coSimulation.needsExecutionTool is False
    assert md.coSimulation.modelIdentifier == native_identifier(block) == f"{BLOCKS[block]}Native"
    assert default_experiment(native) == default_experiment(fmus[block]) == (0, 0.01, 200)


def contract(path):
    """Every variable's name, value reference, type, causality, variability, unit, start
    and description, the ModelStructure's output and initial-unknown dependencies."""
    md = read_model_description(str(path))
    variables = {v.name: (v.valueReference, v.type, v.causality, v.variability, v.unit,
                          v.start, v.description) for v in md.modelVariables}
    structure = [(u.variable.name, [d.name for d in u.dependencies or []])
                 for u in md.outputs + md.initialUnknowns]
    units = [u.name for u in md.unitDefinitions]
    return variables, structure, units


@pytest.mark.parametrize("block", BLOCKS)
def test_same_connectors_parameters_units_defaults_and_structure(native_fmus, fmus, block):
    assert contract(native_fmus[block]) == contract(fmus[block])


def exactly_equal(a, b):
    """Equal to the bit, as arrays of rows (NaN would fail: there is none)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.parametrize("block", BLOCKS)
def test_reference_scenario_bit_identical(native_fmus, fmus, block):
    """Each block's fixed scenario (heli_cosim.validation.references): the native FMU gives the
    Python FMU's doubles and the committed reference.csv, to the bit."""
    native = run_scenario(block, native_fmus[block])
    python = run_scenario(block, fmus[block])
    reference = read_reference(block)
    assert native[0] == python[0] == reference[0]
    assert exactly_equal(native[1:], python[1:])
    assert exactly_equal(native[1:], reference[1:])


def both(fmus, native_fmus, block, stop, inputs, parameters=None, outputs=None):
    """The block's outputs at every point, Python and native, with inputs(t)."""
    results = []
    for paths in (fmus, native_fmus):
        with open_block(paths, block, **(parameters or {})) as c:
            results.append(run(c, stop, inputs, outputs or c.names("output"))[1])
    return results


def assert_identical(python, native):
    for name in python:
        assert exactly_equal(python[name], native[name]), name


def test_plant_open_loop_with_encoders_stops_and_substeps(fmus, native_fmus):
    """Strong voltages drive pitch and elevation into the stops; encoders on; then four
    RK4 substeps, ideal sensors, and voltages beyond the amplifier's range."""
    def inputs(t):
        return {"Vf": 12.0 if t < 3 else -8.0, "Vb": 2.0}
    python, native = both(fmus, native_fmus, "plant", 8.0, inputs)
    assert_identical(python, native)
    assert np.isclose(native["pitch_true"].max(), np.radians(85))     # the stop was hit
    python, native = both(fmus, native_fmus, "plant", 5.0,
                          lambda t: {"Vf": 40.0 * np.sin(t), "Vb": -30.0},
                          dict(IDEAL, substeps=4))
    assert_identical(python, native)


def test_position_controller_without_rcita_and_with_steps(fmus, native_fmus):
    def inputs(t):
        return {"travel": 0.3 if t > 1 else 0.0, "travel_ref": 0.1 * t,
                "travel_ref_dot": 0.1}
    for parameters in ({"rcita": False}, {"f_t": 0.2, "g_t": 0.2, "tau_rate": 0.0}):
        python, native = both(fmus, native_fmus, "position_ctrl", 5.0, inputs, parameters)
        assert_identical(python, native)
        assert np.ptp(native["pitch_ref"]) > 0.1


def test_attitude_controller_into_saturation(fmus, native_fmus):
    """References far away: Vf and Vb clip at v_min/v_max, the compensators see the
    applied voltages; f = g exercises phi1's limit."""
    def inputs(t):
        return {"elevation": 0.01 * t, "pitch": -0.2, "elevation_ref": 0.6,
                "elevation_ref_dot": 0.0, "pitch_ref": 0.8 * np.sin(t),
                "pitch_ref_dot": 0.8 * np.cos(t)}
    python, native = both(fmus, native_fmus, "attitude_ctrl", 5.0, inputs,
                          {"f_p": 5.0, "g_p": 5.0})
    assert_identical(python, native)
    assert native["Vf"].max() == 16.55 or native["Vb"].min() == -16.55


def test_reference_hover_and_short_period(fmus, native_fmus):
    for parameters in ({"mission": 0}, {"period": 0.35, "tau": 0.1}):
        python, native = both(fmus, native_fmus, "reference", 3.0, lambda t: {}, parameters)
        assert_identical(python, native)


def closed_loop(paths, rcita=True, **plant):
    system = make_system("square", rcita)
    for block, path in paths.items():
        system.replace(block, path)
    for name, value in plant.items():
        system.set_parameter("plant", name, value)
    memory = MemoryRecorder()
    result = Master(system).run(200.0, [memory])
    assert result.completed, result.error
    return memory.arrays()


@pytest.mark.parametrize("sensors", ["encoders", "ideal"])
def test_closed_loop_square_mission_bit_identical(fmus, native_fmus, sensors):
    """The 200 s square mission with all four native FMUs: every recorded output of every
    block equals the Python FMUs' run, bit for bit (encoders on, and ideal sensors)."""
    plant = IDEAL if sensors == "ideal" else {}
    python, native = closed_loop(fmus, **plant), closed_loop(native_fmus, **plant)
    assert list(python) == list(native) and len(native["time"]) == 20001
    assert len(native) == 1 + 9 + 4 + 4 + 4                 # every output of every block
    for column in python:
        assert exactly_equal(python[column], native[column]), column
    assert np.ptp(native["plant.travel_true"]) > np.radians(19)   # the 20° square was flown


def test_closed_loop_without_rcita_bit_identical(fmus, native_fmus):
    python, native = closed_loop(fmus, rcita=False), closed_loop(native_fmus, rcita=False)
    for column in python:
        assert exactly_equal(python[column], native[column]), column


@pytest.mark.parametrize("block", BLOCKS)
def test_state_get_set_and_serialise_repeat_exactly(native_fmus, block):
    output = {"plant": "pitch_true", "position_ctrl": "pitch_ref", "attitude_ctrl": "Vf",
              "reference": "travel_ref"}[block]
    inputs = {"plant": {"Vf": 3.0}, "position_ctrl": {"travel": 0.2},
              "attitude_ctrl": {"pitch": 0.1, "elevation_ref": 0.2}, "reference": {}}[block]
    with open_block(native_fmus, block) as c:
        fmu = c.instance
        for name, value in inputs.items():
            c.set(name, value)
        for k in range(50):
            c.do_step(k * 0.01, 0.01)
        state = fmu.getFMUstate()
        blob = fmu.serializeFMUstate(state)
        for k in range(50, 100):
            c.do_step(k * 0.01, 0.01)
        ahead = c.get(output)
        restored = fmu.deSerializeFMUstate(blob)
        fmu.setFMUstate(restored)
        assert c.get(output) != ahead
        for k in range(50, 100):
            c.do_step(k * 0.01, 0.01)
        assert c.get(output) == ahead
        fmu.setFMUstate(state)
        for k in range(50, 100):
            c.do_step(k * 0.01, 0.01)
        assert c.get(output) == ahead
        fmu.freeFMUstate(state)
        fmu.freeFMUstate(restored)


def test_build_native_from_the_command_line(tmp_path, capsys):
    assert main(["build", "--native", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"{block}: {tmp_path / (native_identifier(block) + '.fmu')}"
                     for block in BLOCKS]
    assert all((tmp_path / f"{native_identifier(b)}.fmu").is_file() for b in BLOCKS)


def test_run_native_equals_the_python_run(tmp_path, capsys):
    """`run --native` flies the four native FMUs: the same results.csv, to the letter."""
    assert main(["run", "--mission", "hover", "--stop-time", "5", "--native",
                 "--out", str(tmp_path / "native")]) == 0
    assert main(["run", "--mission", "hover", "--stop-time", "5",
                 "--out", str(tmp_path / "python")]) == 0
    native = (tmp_path / "native" / "results.csv").read_text()
    assert native == (tmp_path / "python" / "results.csv").read_text()
    assert len(native.splitlines()) == 502


def test_run_native_uses_native_fmus():
    system = make_system("hover", native=True)
    identifiers = {block: read_model_description(str(path)).coSimulation.modelIdentifier
                   for block, path in system.components.items()}
    assert identifiers == {block: native_identifier(block) for block in BLOCKS}


def test_swaps_in_with_replace(native_fmus, tmp_path, capsys):
    code = main(["run", "--mission", "hover", "--stop-time", "5", "--out", str(tmp_path),
                 "--replace", f"plant={native_fmus['plant']}"])
    assert code == 0, capsys.readouterr().err


def test_native_with_an_archive_is_one_line_exit_2(tmp_path, capsys):
    archive = tmp_path / "x.ssp"
    assert main(["export-ssp", str(archive), "--stop-time", "1"]) == 0
    capsys.readouterr()
    assert main(["run", "--system", str(archive), "--native", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "export-ssp --native" in err
