"""What a run records (--record, selection.py) with our FMUs: inputs, parameters and
outputs chosen by pattern or causality, read from the FMUs at each recorded point, the
same in the compiled loop and the Python loop, in a fixed column order; a pattern that
selects nothing is bad input; without --record nothing changes."""
import csv
import json

import numpy as np
import pytest

from heli_cosim import simulate
from heli_cosim.cli.main import main, make_system
from heli_cosim.errors import HeliCosimError, UsageError
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder


def recorded(system, record, compiled=True, stop=3.0, every=1):
    master = Master(system, compiled=compiled, record=record)
    memory = MemoryRecorder()
    result = master.run(stop, [memory], record_every=every)
    assert result.completed, result.error
    return master, memory.columns, memory.arrays()


def test_recorded_inputs_and_parameters_are_what_the_fmus_hold_in_both_loops():
    """Inputs are the outputs that feed them (ordered coupling: set at the point), a set
    parameter is its value at every row; the compiled loop reads them too (one more
    batched get of Reals) and gives the Python loop's rows bit for bit, decimated too."""
    system = make_system("square")
    system.set_parameter("plant", "a1_e", 1.25)
    record = ["input", "plant.a1_e", "*.u_rc_*", "attitude_ctrl.V?", "plant.elevation"]
    runs = {}
    for compiled in (True, False):
        master, columns, data = recorded(system, record, compiled, every=3)
        assert master.loop_used == ("compiled" if compiled else "python")
        runs[compiled] = columns, data
    assert runs[True][0] == runs[False][0]
    columns, data = runs[False]
    for name in columns:
        assert np.array_equal(runs[True][1][name], data[name]), name
    assert columns == [
        "time", "position_ctrl.travel", "position_ctrl.travel_ref",
        "position_ctrl.travel_ref_dot", "attitude_ctrl.elevation", "attitude_ctrl.pitch",
        "attitude_ctrl.elevation_ref", "attitude_ctrl.elevation_ref_dot",
        "attitude_ctrl.pitch_ref", "attitude_ctrl.pitch_ref_dot", "attitude_ctrl.Vf",
        "attitude_ctrl.Vb", "attitude_ctrl.u_rc_e", "attitude_ctrl.u_rc_p", "plant.a1_e",
        "plant.Vf", "plant.Vb", "plant.elevation"]
    assert len(data["time"]) == 101
    assert np.all(data["plant.a1_e"] == 1.25)
    assert np.array_equal(data["attitude_ctrl.elevation"], data["plant.elevation"])
    assert np.array_equal(data["plant.Vf"], data["attitude_ctrl.Vf"])
    assert np.abs(data["plant.Vf"]).max() > 1.0            # (not a column of zeros)
    # recording more changes nothing of the run: the outputs as without --record
    _, _, plain = recorded(system, None, every=3)
    for name in ("plant.elevation", "attitude_ctrl.Vf", "attitude_ctrl.u_rc_p"):
        assert np.array_equal(plain[name], data[name]), name


def test_integer_and_boolean_parameters_are_recorded_in_the_python_loop():
    """A Boolean (rcita) and Integers (the encoder counts, the mission code) are not
    doubles: the run falls back to the Python loop, which records them as it records
    such outputs (0/1, exact integers)."""
    system = make_system("hover")
    system.set_parameter("plant", "counts_e", 2048)
    master, columns, data = recorded(system, ["position_ctrl.rcita", "plant.counts_?",
                                              "reference.mission"], compiled=True, stop=0.5)
    assert master.loop_used == "python"
    assert columns == ["time", "reference.mission", "position_ctrl.rcita", "plant.counts_e",
                       "plant.counts_p", "plant.counts_t"]
    assert data["position_ctrl.rcita"].tolist() == [1] * 51
    assert set(data["plant.counts_e"]) == {2048} and set(data["plant.counts_t"]) == {8192}


def test_the_command_records_what_is_asked_in_a_fixed_order(tmp_path):
    """--record twice, in either order: the same header (component order, then the
    FMU's); an Integer as its digits in results.csv; the summary names the patterns and
    the columns."""
    headers = []
    for order in (["plant.counts_e", "input"], ["input", "plant.counts_e"]):
        out = tmp_path / "_".join(order).replace("*", "x")
        args = ["run", "--mission", "hover", "--stop-time", "0.2", "--out", str(out)]
        for pattern in order:
            args += ["--record", pattern]
        assert main(args) == 0
        with open(out / "results.csv") as f:
            rows = list(csv.reader(f))
        headers.append(rows[0])
        summary = json.loads((out / "summary.json").read_text())
        assert summary["recorded"] == {"patterns": order, "columns": rows[0]}
    assert headers[0] == headers[1]
    assert headers[0][:2] == ["time", "position_ctrl.travel"] and \
        headers[0][-3:] == ["plant.counts_e", "plant.Vf", "plant.Vb"]
    assert {row[headers[0].index("plant.counts_e")] for row in rows[1:]} == {"4096"}
    assert "errors_deg" not in summary                  # (the loop's columns left out)


def test_without_record_the_outputs_are_recorded_and_named_in_the_summary(tmp_path):
    assert main(["run", "--mission", "hover", "--stop-time", "0.2", "--out",
                 str(tmp_path)]) == 0
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    system = make_system("hover")
    outputs = ["time"] + [f"{n}.{v.name}" for n in system.components
                          for v in system.description(n).modelVariables
                          if v.causality == "output"]
    assert header == outputs
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["recorded"] == {"patterns": ["output"], "columns": outputs}
    assert "errors_deg" in summary


@pytest.mark.parametrize("pattern, said", [
    ("plant.elevaton", "did you mean plant.elevation"),
    ("plnt.*", "did you mean plant.*?"),
    ("locals", "did you mean local?"),
    ("*.no_such_thing", "the system's components are reference, position_ctrl"),
    ("independent", "the time column"),
    # (our plant has locals since it has a model-exchange interface: its derivatives)
    ("calculatedParameter",
     "no FMU of the system has a variable of causality calculatedParameter")])
def test_a_pattern_that_selects_nothing_is_bad_input(tmp_path, capsys, pattern, said):
    """Exit 2 and one line naming the pattern, before any FMU is loaded or file written."""
    out = tmp_path / "out"
    assert main(["run", "--mission", "hover", "--stop-time", "0.2", "--record", "output",
                 "--record", pattern, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"--record {pattern}: " in err and said in err
    assert not (out / "results.csv").exists()


def test_the_api_records_as_the_command_does():
    result = simulate("hover", stop_time=0.3, record=["plant.Vf", "parameter", "output"])
    assert result.columns[:3] == ["time", "reference.mission", "reference.amplitude_e"]
    assert "plant.Vf" in result.columns and "plant.Vb" not in result.columns
    assert np.array_equal(result["plant.Vf"], result["attitude_ctrl.Vf"])
    assert np.all(result["plant.Vop"] == 14.9) and "plant.travel_0" in result.columns
    assert result.summary["recorded"]["patterns"] == ["plant.Vf", "parameter", "output"]
    with pytest.raises(HeliCosimError, match="--record plant.vf: selects no variable"):
        simulate("hover", stop_time=0.3, record="plant.vf")


def test_compare_records_each_run_and_refuses_to_leave_the_loop_out(tmp_path, capsys):
    assert main(["compare", "--stop-time", "0.3", "--record", "output", "--record",
                 "plant.V?", "--out", str(tmp_path / "ok")]) == 0
    for run in ("rcita", "no_rcita"):
        header = (tmp_path / "ok" / run / "results.csv").read_text().splitlines()[0]
        assert "plant.Vf,plant.Vb,plant.elevation" in header
    capsys.readouterr()
    assert main(["compare", "--stop-time", "0.3", "--record", "plant.*",
                 "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert "leave out reference.elevation_ref" in err and not (tmp_path / "bad").exists()


def test_a_bad_pattern_is_a_usage_error():
    with pytest.raises(UsageError, match="a pattern is COMPONENT.VARIABLE"):
        Master(make_system("hover"), record=[""])


def test_the_api_compare_refuses_a_record_without_the_loop(tmp_path):
    import heli_cosim
    with pytest.raises(HeliCosimError, match="--record plant.\\*: compare is made of"):
        heli_cosim.compare("hover", stop_time=0.3, record=["plant.*"],
                           output_dir=tmp_path / "c")
    assert not (tmp_path / "c" / "rcita").exists()
