"""The Python API: heli_cosim.simulate runs what ``heli-cosim run`` runs."""
import csv
import json
import subprocess
import sys

import numpy as np
import pytest

import heli_cosim
from support.cli import cli

RUN = ["--mission", "square", "--stop-time", "12", "--set", "attitude_ctrl.g_e=5"]


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_arrays_equal_the_clis_results_csv(tmp_path, capsys, monkeypatch):
    code, _, err = cli(capsys, "run", *RUN, "--out", tmp_path / "cli")
    assert code == 0, err
    header, table = read_csv(tmp_path / "cli" / "results.csv")
    monkeypatch.chdir(tmp_path)
    result = heli_cosim.simulate("square", stop_time=12, parameters={"attitude_ctrl.g_e": 5})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cli"]     # nothing written
    assert result.completed and result.error == ""
    assert result.columns == header
    assert len(result.time) == 1201
    for i, name in enumerate(header):
        assert np.array_equal(result[name], table[:, i]), name
    assert result.summary["errors_deg"] == json.loads(
        (tmp_path / "cli" / "summary.json").read_text())["errors_deg"]
    figure = result.plot()
    assert len(figure.axes) == 3 and figure.axes[1].get_ylabel() == "Travel angle (deg)"


def test_output_dir_gets_the_clis_files(tmp_path):
    result = heli_cosim.simulate("hover", stop_time=2, output_dir=tmp_path)
    assert {p.name for p in tmp_path.iterdir()} == {"results.csv", "summary.json",
                                                     "responses.png"}
    header, table = read_csv(tmp_path / "results.csv")
    assert result.columns == header
    assert np.array_equal(result["plant.elevation"], table[:, header.index("plant.elevation")])
    assert json.loads((tmp_path / "summary.json").read_text())["steps"] == 200


@pytest.mark.parametrize("kwargs,cli_args", [
    ({"mission": "orbit"}, ["--mission", "orbit"]),
    ({"parameters": {"plant.a9_e": 1}}, ["--set", "plant.a9_e=1"]),
    ({"replace": {"autopilot": "x.fmu"}}, ["--replace", "autopilot=x.fmu"]),
    ({"record_every": 0}, ["--record-every", "0"]),
])
def test_bad_input_raises_our_error_with_the_clis_message(tmp_path, capsys, kwargs,
                                                          cli_args):
    kwargs = {"mission": "hover", "stop_time": 0.1, **kwargs}
    with pytest.raises(heli_cosim.HeliCosimError) as raised:
        heli_cosim.simulate(**kwargs)
    code, _, err = cli(capsys, "run", "--mission", "hover", "--stop-time", "0.1", *cli_args,
                       "--out", tmp_path)
    assert code == 2
    assert err.strip() == f"heli-cosim: error: {raised.value}"


def test_unknown_column_names_the_columns():
    result = heli_cosim.simulate("hover", stop_time=0.1)
    with pytest.raises(heli_cosim.HeliCosimError, match="no column 'plant.yaw'.*plant.travel"):
        result["plant.yaw"]


def test_a_run_failing_part_way_returns_its_rows(failing_plant):
    result = heli_cosim.simulate("hover", replace={"plant": failing_plant})
    assert not result.completed
    assert "plant: doStep failed at t = 0.5 s" in result.error
    assert result.time[-1] == pytest.approx(0.5) and len(result.time) == 51
    assert len(result["plant.elevation"]) == 51
    assert result.summary["completed"] is False


def test_import_is_cheap():
    """``import heli_cosim`` loads neither fmpy nor numpy nor matplotlib: the API is
    imported on first use."""
    loaded = subprocess.run(
        [sys.executable, "-c", "import sys, heli_cosim; print(sorted({'fmpy', 'numpy', "
         "'matplotlib', 'heli_cosim.api.runs'} & set(sys.modules)))"],
        capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]"
    assert callable(heli_cosim.simulate)



def test_validate_returns_the_report_the_command_prints(fmus, capsys):
    report = heli_cosim.validate(fmus["plant"], "plant")
    assert report.passed
    assert [c.status for c in report.checks if c.message.startswith("behaviour:")] == \
        ["ok", "ok"]
    code, out, _ = cli(capsys, "validate", fmus["plant"], "--block", "plant")
    assert code == 0 and out.strip() == report.text()
    wrong = heli_cosim.validate(fmus["reference"], "attitude_ctrl")
    assert not wrong.passed
    assert ("FAIL", "input 'elevation': missing (measured elevation angle)") in wrong.checks
    assert ("skip", "behaviour: not run, the contract does not hold") in wrong.checks


@pytest.mark.parametrize("fmu,block,message", [
    ("none.fmu", "plant", "FMU not found: none.fmu"),
    (None, "rotor", "unknown block 'rotor'; known: "),
])
def test_validate_bad_input_raises_our_error(fmus, fmu, block, message):
    with pytest.raises(heli_cosim.HeliCosimError, match=message):
        heli_cosim.validate(fmu or fmus["plant"], block)


def test_public_error_names_and_no_import_circle():
    """Every error of ours is a HeliCosimError; the campaign commands need the run's
    set-up (runner, errors), not the command line that imports them."""
    from heli_cosim.blocks.python_fmus import BuildError
    from heli_cosim.fmi.failures import ComponentError
    from heli_cosim.errors import UsageError
    from heli_cosim.system.system import SystemDescriptionError
    for error in (BuildError, ComponentError, UsageError, SystemDescriptionError):
        assert issubclass(error, heli_cosim.HeliCosimError)
    loaded = subprocess.run(
        [sys.executable, "-c", "import sys, heli_cosim.cli.campaigns; "
         "print('heli_cosim.cli.main' in sys.modules)"],
        capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "False"
