"""Missions flown with our FMI 3.0 builds, alone and mixed with the FMI 2.0 ones: every
recorded column equals the all-FMI-2.0 run bit for bit, with the encoders on and with
ideal sensors; the same through an SSP archive, and validate accepts every FMI 3.0 block."""
import numpy as np
import pytest
from fmpy import read_model_description

import heli_cosim
from heli_cosim.blocks.python_fmus import BLOCKS, ensure_built
from heli_cosim.cli.main import main

STOP = 60.0          # past the square wave's first edge at 50 s
IDEAL = {f"plant.counts_{axis}": 0 for axis in "ept"}


def _fly(fmi_version=2, replace=None, parameters=None, system=None):
    r = heli_cosim.simulate("square" if system is None else None, stop_time=STOP,
                            fmi_version=fmi_version, replace=replace,
                            parameters=parameters, system=system)
    assert r.completed, r.error
    return r


def _equal(a, b):
    assert a.columns == b.columns
    for column in a.columns:
        assert np.array_equal(a[column], b[column]), column


def _fmi3(blocks):
    return {b: str(p) for b, p in ensure_built(blocks, fmi_version=3).items()}


def _fmi2(blocks):
    return {b: str(p) for b, p in ensure_built(blocks).items()}


@pytest.fixture(scope="module")
def fmi2_runs():
    return {"encoders": _fly(), "ideal": _fly(parameters=IDEAL)}


@pytest.mark.parametrize("sensors", ["encoders", "ideal"])
def test_all_fmi3_equals_all_fmi2(fmi2_runs, sensors):
    run = _fly(3, parameters=IDEAL if sensors == "ideal" else None)
    _equal(run, fmi2_runs[sensors])
    assert run["plant.travel"].std() > 0.1      # the square wave was flown


@pytest.mark.parametrize("sensors", ["encoders", "ideal"])
@pytest.mark.parametrize("mix", [
    ("fmi2 system, fmi3 plant and attitude controller", 2, _fmi3, ["plant", "attitude_ctrl"]),
    ("fmi3 system, fmi2 position controller and reference", 3, _fmi2,
     ["position_ctrl", "reference"]),
], ids=lambda m: m[0])
def test_mixed_systems_equal_all_fmi2(fmi2_runs, sensors, mix):
    _, version, swapped, blocks = mix
    run = _fly(version, replace=swapped(blocks),
               parameters=IDEAL if sensors == "ideal" else None)
    _equal(run, fmi2_runs[sensors])


def test_export_ssp_fmi3_runs_as_the_fmi2_run(tmp_path, fmi2_runs, capsys):
    archive = tmp_path / "heli3.ssp"
    assert main(["export-ssp", str(archive), "--fmi-version", "3", "--stop-time",
                 str(STOP)]) == 0
    assert "4 FMUs" in capsys.readouterr().out
    import zipfile
    with zipfile.ZipFile(archive) as z:
        fmus = [n for n in z.namelist() if n.endswith(".fmu")]
        assert len(fmus) == 4
        for name in fmus:
            z.extract(name, tmp_path)
            assert read_model_description(str(tmp_path / name)).fmiVersion == "3.0"
    _equal(_fly(system=str(archive)), fmi2_runs["encoders"])


@pytest.mark.parametrize("kind", ["python", "native"])
@pytest.mark.parametrize("block", BLOCKS)
def test_validate_accepts_each_fmi3_block(block, kind):
    path = _fmi3([block])[block] if kind == "python" else _native([block], 3)[block]
    report = heli_cosim.validate(path, block)
    assert report.passed, report.text()


def _native(blocks, fmi_version):
    from heli_cosim.blocks.native import ensure_native
    return {b: str(p) for b, p in ensure_native(blocks, fmi_version=fmi_version).items()}


@pytest.mark.parametrize("sensors", ["encoders", "ideal"])
def test_all_native_fmi3_equals_all_fmi2(fmi2_runs, sensors):
    run = heli_cosim.simulate("square", stop_time=STOP, native=True, fmi_version=3,
                              parameters=IDEAL if sensors == "ideal" else None)
    assert run.completed, run.error
    _equal(run, fmi2_runs[sensors])


def test_native_fmi3_plant_and_controller_in_a_python_fmi2_system(fmi2_runs):
    _equal(_fly(2, replace=_native(["plant", "position_ctrl"], 3)), fmi2_runs["encoders"])


@pytest.mark.parametrize("block", BLOCKS)
def test_native_fmi3_block_declares_what_the_python_fmi3_block_does(block):
    """Two ways to an FMI 3.0 description (pythonfmu3's completed, the native one made
    from the FMI 2.0 one) give the same variables, value references, types, units,
    descriptions, start values and ModelStructure."""
    native = read_model_description(_native([block], 3)[block])
    python = read_model_description(_fmi3([block])[block])

    def declared(md):
        variables = {v.name: (v.valueReference, v.causality, v.variability, v.type, v.unit,
                              v.start) for v in md.modelVariables}
        descriptions = {v.name: v.description for v in md.modelVariables if v.name != "time"}
        structure = [(u.variable.valueReference, None if u.dependencies is None else
                      sorted(d.valueReference for d in u.dependencies))
                     for group in (md.outputs, md.derivatives, md.initialUnknowns)
                     for u in group]       # (None: no dependencies attribute, every known)
        structure.append([i.variable.valueReference for i in md.eventIndicators])
        units = {u.name for u in md.unitDefinitions}
        return variables, descriptions, structure, units
    assert declared(native) == declared(python)


def test_export_ssp_native_fmi3(tmp_path, fmi2_runs):
    archive = tmp_path / "native3.ssp"
    assert main(["export-ssp", str(archive), "--native", "--fmi-version", "3",
                 "--stop-time", str(STOP)]) == 0
    _equal(_fly(system=str(archive)), fmi2_runs["encoders"])


def test_fmi_version_with_an_archive_is_one_line_exit_2(tmp_path, capsys):
    archive = tmp_path / "x.ssp"
    assert main(["export-ssp", str(archive), "--stop-time", "1"]) == 0
    capsys.readouterr()
    assert main(["run", "--system", str(archive), "--fmi-version", "3", "--out",
                 str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "export-ssp --fmi-version 3" in err
