"""The main job through the command line: docs/model.md §6 figures, swapping blocks, bad input."""
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from heli_cosim.analysis import tracking as analysis

from heli_cosim.blocks import python_fmus as build
from heli_cosim.cli.main import main
from support.cli import cli
from support.summaries import assert_same_summary


def summary(folder):
    return json.loads((Path(folder) / "summary.json").read_text())


@pytest.fixture(scope="module")
def missions(tmp_path_factory):
    """The four runs of the paper (two missions, with and without RCITA), once."""
    out = tmp_path_factory.mktemp("missions")
    results = {}
    for mission in ("hover", "square"):
        for rcita in (True, False):
            folder = out / f"{mission}_{'rcita' if rcita else 'plain'}"
            args = ["run", "--mission", mission, "--out", folder] + ([] if rcita else ["--no-rcita"])
            assert main([str(a) for a in args]) == 0
            results[mission, rcita] = folder
    return results


def test_hover_steady_state_with_rcita(missions):
    s = summary(missions["hover", True])
    e = s["errors_deg"]
    print("hover with RCITA:", e)
    assert e["elevation"]["steady_max"] <= 0.1
    assert e["travel"]["steady_max"] <= 0.05


@pytest.mark.parametrize("mission", ["hover", "square"])
def test_rcita_at_least_halves_the_steady_travel_error(missions, mission):
    with_rc = summary(missions[mission, True])["errors_deg"]["travel"]["steady_max"]
    without = summary(missions[mission, False])["errors_deg"]["travel"]["steady_max"]
    print(f"{mission}: steady travel error {with_rc:.4f} with, {without:.4f} without RCITA")
    assert with_rc <= without / 2


def test_square_peak_errors_within_the_papers_envelope(missions):
    for rcita in (True, False):
        e = summary(missions["square", rcita])["errors_deg"]
        assert e["elevation"]["peak"] < 6.0
        assert e["travel"]["peak"] < 8.0
    assert 15.0 < summary(missions["square", True])["pitch_deg"]["max"] < 30.0


def test_outputs_of_a_run(missions):
    folder = missions["square", True]
    with open(folder / "results.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == "time" and "plant.elevation" in rows[0] and "attitude_ctrl.Vf" in rows[0]
    assert len(rows) == 1 + 20001
    assert float(rows[-1][0]) == pytest.approx(200.0)
    assert (folder / "responses.png").stat().st_size > 10000


@pytest.mark.parametrize("mission", ["hover", "square"])
def test_streamed_summary_equals_the_summary_of_results_csv(missions, mission):
    """The run summarises as it records (LoopRecorder); the same figures as the summary of
    the whole results.csv (the rms within 1e-12 relative: squares added chunk by chunk)."""
    folder = missions[mission, True]
    with open(folder / "results.csv") as f:
        columns = next(csv.reader(f))
    table = np.loadtxt(folder / "results.csv", delimiter=",", skiprows=1)
    stops = {"elevation": (-np.radians(45), np.radians(45)),
             "pitch": (-np.radians(85), np.radians(85))}
    expected = analysis.summary(dict(zip(columns, table.T)), mission, (-16.55, 16.55), stops)
    streamed = summary(folder)
    assert streamed["completed"] and streamed["steps"] == len(table) - 1
    assert streamed["coupling"] == "ordered"
    assert streamed["values_set"]["ignored"] == [] and streamed["values_set"]["count"] == 2
    assert set(streamed["interfaces"].values()) == {"co-simulation"}
    assert streamed["how_run"] == {}                 # every FMU in process, as built
    assert streamed["recorded"] == {"patterns": ["output"], "columns": columns}
    assert streamed["spec"]["mission"] == mission and streamed["spec"]["rcita"] is None
    for key in ("completed", "error", "steps", "wall_time_s", "coupling", "values_set",
                "interfaces", "how_run", "recorded", "spec"):
        del streamed[key]
    assert_same_summary(streamed, expected)
    assert json.loads(json.dumps(expected["tracking"])) == streamed["tracking"]


def test_plain_pythonfmu_plant_gives_the_same_result(missions, tmp_path, capsys):
    """A plant with pythonfmu's own modelDescription (no dependencies: all outputs depend
    on all inputs) makes an algebraic loop that the master iterates; same numbers."""
    plain = build.build_fmu("plant", tmp_path / "plain", complete_description=False)
    code, out, err = cli(capsys, "run", "--mission", "hover", "--replace", f"plant={plain}",
                         "--out", tmp_path / "run")
    assert code == 0, err
    ours = np.loadtxt(missions["hover", True] / "results.csv", delimiter=",", skiprows=1)
    theirs = np.loadtxt(tmp_path / "run" / "results.csv", delimiter=",", skiprows=1)
    assert np.array_equal(ours, theirs)


def test_compare_draws_fig8(tmp_path, capsys):
    code, out, err = cli(capsys, "compare", "--mission", "hover", "--stop-time", 40,
                         "--out", tmp_path)
    assert code == 0, err
    assert "travel steady_max" in out
    assert (tmp_path / "tracking_errors.png").exists()
    report = json.loads((tmp_path / "comparison.json").read_text())
    assert set(report) == {"with RCITA", "without RCITA"}


def test_failure_part_way_keeps_results_and_names_component_and_time(failing_plant, tmp_path,
                                                                     capsys):
    code, out, err = cli(capsys, "run", "--mission", "hover", "--replace",
                         f"plant={failing_plant}", "--out", tmp_path)
    assert code == 1
    assert "plant" in err and "t = 0.5" in err and "doStep" in err
    times = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)[:, 0]
    assert times[-1] == pytest.approx(0.5) and len(times) == 51


@pytest.mark.parametrize("args,expected", [
    (["--mission", "orbit"], "unknown mission 'orbit'"),
    (["--set", "rotor.k=1"], "unknown component 'rotor'"),
    (["--set", "plant.a9_e=1"], "plant has no variable 'a9_e'"),
    (["--set", "plant.a1_e=fast"], "plant.a1_e=fast: not a valid Real"),
    (["--set", "plant.substeps=2.5"], "not a valid Integer"),
    (["--set", "plant.a1_e"], "expected COMPONENT.VARIABLE=VALUE"),
    (["--replace", "plant=/nonexistent/Plant.fmu"], "FMU file not found"),
    (["--replace", "autopilot=x.fmu"], "no such component"),
    (["--step-size", "0"], "--step-size must be positive"),
    (["--stop-time", "-1"], "--stop-time must be positive"),
    (["--set", "plant.substeps=0"], "'substeps'"),
    (["--record-every", "0"], "N >= 1"),
    (["--loop-iterations", "0"], "loop iteration cap must be at least 1"),
    (["--set", "plant.Vf=1"], None),
])
def test_bad_input_is_one_clear_line(tmp_path, capsys, args, expected):
    code, out, err = cli(capsys, "run", "--mission", "hover", "--stop-time", 0.1, *args,
                         "--out", tmp_path)
    if expected is None:          # setting an input's start value is allowed
        assert code == 0, err
        return
    assert code == 2, err                   # bad input, not a fault of ours (70)
    assert expected in err, err
    assert len(err.strip().splitlines()) == 1


def test_corrupt_fmu_and_wrong_connectors(tmp_path, capsys):
    corrupt = tmp_path / "Corrupt.fmu"
    corrupt.write_text("not a zip")
    code, _, err = cli(capsys, "run", "--mission", "hover", "--replace", f"plant={corrupt}",
                       "--out", tmp_path / "a")
    assert code == 2 and "not an FMU" in err and "plant" in err
    wrong = build.ensure_built(["position_ctrl"])["position_ctrl"]
    code, _, err = cli(capsys, "run", "--mission", "hover", "--replace", f"plant={wrong}",
                       "--out", tmp_path / "b")
    assert code == 2 and "plant.travel: causality is 'input', 'output' expected" in err, err
    missing = build.ensure_built(["reference"])["reference"]
    code, _, err = cli(capsys, "run", "--mission", "hover", "--replace",
                       f"attitude_ctrl={missing}", "--out", tmp_path / "c")
    assert code == 2 and "attitude_ctrl: the FMU MissionReference.fmu has no input" in err, err


def test_record_every_decimates(tmp_path, capsys):
    code, _, err = cli(capsys, "run", "--mission", "hover", "--stop-time", 1.0,
                       "--record-every", 10, "--out", tmp_path)
    assert code == 0, err
    times = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)[:, 0]
    assert np.allclose(times, np.arange(0.0, 1.0001, 0.1))


@pytest.mark.parametrize("setting, variable", [
    ("reference.period=-1", "period"), ("position_ctrl.g_t=-1", "g_t"),
    ("attitude_ctrl.g_e=-1", "g_e"), ("plant.Vop=-1", "Vop")])
def test_each_components_own_message_reaches_the_error(tmp_path, capsys, setting, variable):
    """The FMU's message names the parameter, whichever of the four instances failed (all
    four share fmpy's one logger proxy; messages are dispatched to their own component)."""
    code, _, err = cli(capsys, "run", "--mission", "hover", "--stop-time", "1",
                       "--set", setting, "--out", tmp_path)
    component = setting.split(".")[0]
    assert code == 1
    assert f"{component}: exitInitializationMode failed" in err
    assert f"parameter '{variable}' = -1.0 is invalid" in err
