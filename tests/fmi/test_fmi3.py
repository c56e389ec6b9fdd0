"""FMI 3.0 co-simulation FMUs in the master, alone and mixed with FMI 2.0 ones: a
hand-written C FMU (tests/fmus/fmi3_reference) swapped in for the mission reference runs
end to end, in the compiled loop and in the Python loop, and gives the all-FMI-2.0 run's
results bit for bit; FMI 3.0's error states and terminateSimulation; bad FMI 3.0 input
(model exchange or scheduled execution only, arrays and other types on a connector) is one
line and exit 2; archives and ``validate`` take FMI 3.0 FMUs."""
import json
import shutil
import subprocess
import sys
import zipfile

import fmpy
import pytest

import heli_cosim
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.helicopter.runner import make_system
from heli_cosim.ssp.archive import Experiment, export_ssp

from support.fmi3_fmus import STOP, build_c_reference, fake_fmu, model_description
from support.helpers import spy_on_close
from support.cli import cli

@pytest.fixture(scope="module")
def c_reference(tmp_path_factory):
    return build_c_reference(tmp_path_factory.mktemp("fmi3_c"))


@pytest.fixture(scope="module")
def failing_reference(tmp_path_factory):
    return build_c_reference(tmp_path_factory.mktemp("fmi3_c_failing"), failures=True,
                             name="FailingReference3")


def rows(system, compiled=True, stop=float(STOP)):
    master = Master(system, compiled=compiled)
    recorder = MemoryRecorder()
    result = master.run(stop, [recorder])
    return master, result, recorder


def test_the_c_fmu_is_fmi3_co_simulation(c_reference):
    from heli_cosim.fmi.model_description import load_model_description
    md = load_model_description(c_reference)
    assert md.fmiVersion == "3.0" and md.coSimulation.modelIdentifier == "MissionReference3"
    time = next(v for v in md.modelVariables if v.name == "time")
    assert time.causality == "independent" and time.valueReference == 0


def test_the_c_fmi3_reference_gives_the_fmi2_run_bit_for_bit(c_reference, fmi2_run, tmp_path,
                                                             capsys):
    """``run --replace reference=MissionReference3.fmu``: results.csv is the same text as
    the all-FMI-2.0 run's (the C code follows the Python model operation by operation)."""
    code, out, err = cli(capsys, "run", "--mission", "square", "--stop-time", STOP,
                         "--replace", f"reference={c_reference}", "--out", tmp_path)
    assert code == 0, err
    ours = (tmp_path / "results.csv").read_text()
    theirs = (fmi2_run / "results.csv").read_text()
    assert ours.splitlines()[0] == theirs.splitlines()[0]
    assert len(ours.splitlines()) == 6002
    assert ours == theirs
    # the references did move: the square wave's edge at 50 s is in the run
    header = ours.splitlines()[0].split(",")
    column = header.index("reference.travel_ref")
    values = [float(line.split(",")[column]) for line in ours.splitlines()[1:]]
    assert max(values) > 0.3 and values[-1] < max(values)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_mixed_system_runs_in_both_loops_with_the_same_rows(c_reference, compiled):
    fmi2 = rows(make_system("square"), compiled)[2].rows
    system = make_system("square", replaces=[f"reference={c_reference}"])
    master, result, recorder = rows(system, compiled)
    assert result.completed, result.error
    assert master.loop_used == ("compiled" if compiled else "python")
    assert system.description("reference").fmiVersion == "3.0"
    assert system.description("plant").fmiVersion == "2.0"
    assert recorder.rows == fmi2


def test_kept_fmi3_instances_are_reset_for_the_next_run(c_reference):
    """keep_instances (campaigns): the second run resets the FMI 3.0 instance (fmi3Reset)
    instead of loading it again, and gives the same rows."""
    system = make_system("square", replaces=[f"reference={c_reference}"])
    master = Master(system, keep_instances=True)
    try:
        first, second = MemoryRecorder(), MemoryRecorder()
        assert master.run(60.0, [first]).completed
        instance = master.components["reference"].instance
        assert master.run(60.0, [second]).completed
        assert master.components["reference"].instance is instance
        assert second.rows == first.rows
    finally:
        master.close()


def test_fmi3_fmu_state_goes_back_to_a_saved_point(c_reference):
    """fmi3GetFMUState / SetFMUState / FreeFMUState through the Component, as for FMI 2.0:
    stepping on from a restored state repeats the outputs exactly."""
    from heli_cosim.fmi.instances import initialised
    with initialised("reference", c_reference, stop_time=60.0) as c:
        for k in range(2000):
            c.do_step(k * 0.01, 0.01)
        state = c.get_state()
        ahead = []
        for k in range(2000, 3000):
            c.do_step(k * 0.01, 0.01)
            ahead.append(c.get("travel_ref"))
        c.set_state(state)
        again = []
        for k in range(2000, 3000):
            c.do_step(k * 0.01, 0.01)
            again.append(c.get("travel_ref"))
        c.free_state(state)
    assert again == ahead and ahead[0] != ahead[-1]


def test_an_fmi3_parameter_is_set_by_name_and_type(c_reference, tmp_path, capsys):
    """--set reaches the FMI 3.0 Int32 and Float64 parameters (hover: all zero)."""
    code, _, err = cli(capsys, "run", "--mission", "hover", "--stop-time", "1",
                       "--replace", f"reference={c_reference}",
                       "--set", "reference.tau=2.5", "--out", tmp_path)
    assert code == 0, err
    code, _, err = cli(capsys, "run", "--mission", "square", "--stop-time", "1",
                       "--replace", f"reference={c_reference}",
                       "--set", "reference.mission=x", "--out", tmp_path)
    assert code == 2 and err.count("\n") == 1
    assert "--set reference.mission=x: not a valid Int32 value" in err


def test_an_fmi3_parameter_error_names_the_instance_and_standard(c_reference):
    """fmi3Error from exitInitializationMode: the FMU's message, the instance freed."""
    system = make_system("square", replaces=[f"reference={c_reference}"])
    system.set_parameter("reference", "tau", -1.0)
    _, result, _ = rows(system)
    assert not result.completed and result.last_time is None
    assert "reference: exitInitializationMode failed" in result.error
    assert "parameter 'tau' = -1: must be positive" in result.error


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("fail_with, status, terminated", [
    (2, "(fmi3Discard)", True), (3, "", False), (4, "(fmi3Fatal)", None),
    (5, "ended the simulation in its doStep at t = 0.5 s (terminateSimulation)", True)])
def test_fmi3_error_states(failing_reference, tmp_path, monkeypatch, compiled, fail_with,
                           status, terminated):
    """After fmi3Discard (or terminateSimulation) the instance is terminated and freed,
    after fmi3Error only freed, after fmi3Fatal nothing of that FMU is called (FMI 3.0
    §2.3): the run stops at t = 0.5 s with its rows, and says where and why; a
    terminateSimulation (here from a step not taken: lastSuccessfulTime 0.5) is the end
    of a completed run, not a failure."""
    fmu = tmp_path / f"Failing{fail_with}{compiled}.fmu"      # a file of its own: a fatal
    shutil.copy(failing_reference, fmu)                      # FMU stays fatal in the process
    system = make_system("hover", replaces=[f"reference={fmu}"])
    system.set_parameter("reference", "fail_at", 0.5)
    system.set_parameter("reference", "fail_with", fail_with)
    master = Master(system, compiled=compiled)
    calls = spy_on_close(Master, monkeypatch)
    recorder = MemoryRecorder()
    result = master.run(1.0, [recorder])
    assert result.completed == (fail_with == 5) and result.last_time == pytest.approx(0.5)
    assert master.loop_used == ("compiled" if compiled else "python")
    assert len(recorder.rows) == 51 and recorder.rows[-1][0] == pytest.approx(0.5)
    said = str(result.ended) if fail_with == 5 else result.error
    assert said.startswith("reference: ")
    assert status in said
    if fail_with == 5:
        assert result.error == "" and not result.ended.reached
    else:
        assert "doStep failed at t = 0.5 s" in result.error
        assert "failing at t = 0.5 as asked" in result.error
    assert result.fatal == (fail_with == 4)
    for other in ("plant", "position_ctrl", "attitude_ctrl"):
        assert f"{other}.terminate" in calls and f"{other}.freeInstance" in calls
    if terminated is None:
        assert not [c for c in calls if c.startswith("reference.")]
    else:
        assert ("reference.terminate" in calls) == terminated
        assert "reference.freeInstance" in calls


def test_terminate_simulation_is_the_end_of_the_run_on_the_command_line(failing_reference,
                                                                       tmp_path, capsys):
    code, out, err = cli(capsys, "run", "--mission", "hover", "--stop-time", "1",
                         "--replace", f"reference={failing_reference}",
                         "--set", "reference.fail_at=0.25", "--set", "reference.fail_with=5",
                         "--out", tmp_path)
    assert code == 0 and err == ""
    assert ("reference ended the simulation in its doStep at t = 0.25 s "
            "(terminateSimulation), before the stop time 1 s: the run ends there, its last "
            "point t = 0.25 s") in out
    assert len((tmp_path / "results.csv").read_text().splitlines()) == 27
    ended = json.loads((tmp_path / "summary.json").read_text())["ended_by_fmu"]
    assert ended == {"component": "reference", "call": "doStep", "at_s": 0.25,
                     "signal": "terminateSimulation", "last_point_s": 0.25}


# -- bad input: one line naming the FMU and what it lacks, exit 2 ------------------------

def _edit(old, new):
    def edit(text):
        assert old in text
        return text.replace(old, new)
    return edit


def _edits(*edits):
    def edit(text):
        for one in edits:
            text = one(text)
        return text
    return edit


COSIM = model_description().split("<CoSimulation")[1].split("/>")[0]
BAD = {
    "ScheduledOnly": (
        _edit(f"<CoSimulation{COSIM}/>",
              '<ScheduledExecution modelIdentifier="MissionReference3"/>'),
        "reference: the FMU ScheduledOnly.fmu runs in scheduled execution but declares no "
        "input clock, so nothing of it would ever run"),
    "ArrayOutput": (
        _edit('unit="rad" description="travel reference"/>',
              'unit="rad" description="travel reference"><Dimension start="3"/></Float64>'),
        "connection reference.travel_ref -> position_ctrl.travel_ref: shapes do not match: "
        "3 output, a scalar input (arrays are connected whole, element by element)"),
    "Float32Output": (
        _edit('<Float64 name="travel_ref_dot"', '<Float32 name="travel_ref_dot"'),
        "connection reference.travel_ref_dot -> position_ctrl.travel_ref_dot: types do not "
        "match: Float32 output, Real input"),
    "ClockInput": (
        _edit("</ModelVariables>", '<Clock name="tick" valueReference="900" causality="input" '
              'intervalVariability="triggered"/></ModelVariables>'),
        "reference: the FMU ClockInput.fmu has clocks but its co-simulation has no event "
        "mode (hasEventMode), which FMI 3.0 requires of an FMU with clocks"),
    "ClockedOutput": (
        _edits(_edit("</ModelVariables>", '<Clock name="tick" valueReference="900" '
                     'causality="local" intervalVariability="triggered"/></ModelVariables>'),
               _edit('<Float64 name="travel_ref_dot"',
                     '<Float64 clocks="900" name="travel_ref_dot"')),
        "reference: the FMU ClockedOutput.fmu has clocks but its co-simulation has no event "
        "mode"),
    "LocalClock": (
        _edits(_edit("</ModelVariables>", '<Clock name="tick" valueReference="900" '
                     'causality="local" intervalVariability="triggered"/></ModelVariables>'),
               _edit('<Float64 name="travel_ref_dot"',
                     '<Float64 clocks="900" name="travel_ref_dot"'),
               _edit('hasEventMode="false"', 'hasEventMode="true"')),
        "reference: the FMU LocalClock.fmu: output 'travel_ref_dot' is clocked by the local "
        "clock 'tick', whose ticks the master does not see"),
}




@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_fmi3_input_is_one_line_exit_2(name, tmp_path, capsys):
    edit, message = BAD[name]
    fmu = fake_fmu(tmp_path, name, model_description(edit=edit))
    code, out, err = cli(capsys, "run", "--mission", "square", "--stop-time", "1",
                         "--replace", f"reference={fmu}", "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1, err
    assert message.format(path=fmu) in err
    with pytest.raises(heli_cosim.HeliCosimError, match=r"reference(: |\.travel_ref)"):
        heli_cosim.simulate("square", replace={"reference": str(fmu)}, stop_time=1,
                            output_dir=None)


def test_an_fmu_without_this_platform_s_binary_is_bad_input(tmp_path, capsys):
    fmu = fake_fmu(tmp_path, "NoBinary", model_description())
    code, _, err = cli(capsys, "run", "--mission", "hover", "--stop-time", "1",
                       "--replace", f"reference={fmu}", "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1
    assert ("reference: the FMU NoBinary.fmu has no binary for this platform "
            f"(binaries/{fmpy.platform_tuple}/MissionReference3.so)") in err


def test_a_wrong_instantiation_token_fails_instantiation_with_the_fmu_s_message(tmp_path):
    fmu = build_c_reference(tmp_path, edit=_edit("{3c1a6f5e", "{00000000"), name="BadToken")
    result = Master(make_system("hover", replaces=[f"reference={fmu}"])).run(1.0)
    assert not result.completed and result.last_time is None
    assert result.error == ("reference: instantiate failed: reference: wrong instantiation "
                            "token {00000000-2b7d-4e0a-9f3b-7d2e8a4c6b10}")


def test_an_fmi3_array_input_fed_by_a_scalar_is_refused(c_reference, tmp_path, capsys):
    """A connected input with a <Dimension> (here: the attitude controller's place taken
    by a description with an array input) fed by a scalar is refused, naming both ends,
    before anything is loaded."""
    text = model_description(edit=_edit(
        '<Float64 name="elevation_ref" valueReference="6" causality="output"',
        '<Float64 name="elevation" valueReference="12" causality="input" start="0">'
        '<Dimension start="2"/></Float64>\n    '
        '<Float64 name="elevation_ref" valueReference="6" causality="output"'))
    fmu = fake_fmu(tmp_path, "ArrayInput", text)
    system = make_system("square")
    system.components["reference"] = fmu
    from heli_cosim.system.system import Connection, SystemDescriptionError
    system.connections.append(Connection("plant", "elevation", "reference", "elevation"))
    with pytest.raises(SystemDescriptionError, match=r"connection plant.elevation -> "
                       r"reference.elevation: shapes do not match: a scalar output, 2 input"):
        system.check()


# -- archives and validate ----------------------------------------------------------------

def test_an_archive_with_the_c_fmi3_fmu_runs_as_the_fmi2_system(c_reference, fmi2_run,
                                                                 tmp_path, capsys):
    system = make_system("square", replaces=[f"reference={c_reference}"])
    archive = export_ssp(system, tmp_path / "mixed.ssp", Experiment(0.0, float(STOP), 0.01))
    with zipfile.ZipFile(archive) as z:
        ssd = z.read("SystemStructure.ssd").decode()
        assert "resources/MissionReference3.fmu" in z.namelist()
    assert "Float64" not in ssd and "Int32" not in ssd        # SSP's own type names
    code, out, err = cli(capsys, "run", "--system", archive, "--out", tmp_path / "out")
    assert code == 0, err
    assert (tmp_path / "out" / "results.csv").read_text() == \
        (fmi2_run / "results.csv").read_text()


def test_validate_passes_the_c_fmi3_fmu(c_reference, capsys):
    code, out, err = cli(capsys, "validate", c_reference, "--block", "reference")
    assert code == 0, out + err
    assert "[ok  ] FMI 3.0 co-simulation, model identifier MissionReference3" in out
    assert "[ok  ] output 'travel_ref': Float64, rad" in out
    assert "[ok  ] parameter 'mission': Int32" in out
    assert "behaviour: square: the travel reference rises towards 20°" in out
    assert "result: PASS" in out


@pytest.mark.parametrize("edit, line", [
    (_edit('unit="rad" description="travel reference"', 'unit="deg" description="travel '
           'reference"'), "[FAIL] output 'travel_ref': unit is 'deg', 'rad' expected"),
    (_edit('unit="rad" description="travel reference"/>',
           'unit="rad" description="travel reference"><Dimension start="2"/></Float64>'),
     "[FAIL] output 'travel_ref': an array of 2 elements; a scalar Real expected"),
    (_edit('<Int32 name="mission"', '<Float64 name="mission"'),
     "[FAIL] parameter 'mission': of type Float64; a scalar Integer expected"),
])
def test_validate_fails_a_broken_fmi3_fmu_with_a_clear_line(edit, line, tmp_path, capsys):
    fmu = build_c_reference(tmp_path, edit=edit, name="BrokenReference3")
    code, out, err = cli(capsys, "validate", fmu, "--block", "reference")
    assert code == 1, out + err
    assert line in out
    assert "result: FAIL" in out


def test_validate_names_a_model_exchange_only_fmi3_fmu_s_interface(tmp_path, capsys):
    """(Model exchange runs in the master: test_model_exchange.py.)"""
    edit = _edit(f"<CoSimulation{COSIM}/>", '<ModelExchange modelIdentifier="MissionReference3"/>')
    fmu = fake_fmu(tmp_path, "MeOnly", model_description(edit=edit))
    code, out, err = cli(capsys, "validate", fmu, "--block", "reference")
    assert "FMI 3.0 model exchange, model identifier MissionReference3" in out, out + err


def test_an_fmi3_run_in_a_fresh_process_exits_cleanly(c_reference, tmp_path):
    """The C FMU's library loaded, stepped, freed and the interpreter finalised: exit 0."""
    done = subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", "run", "--mission",
                           "hover", "--stop-time", "2", "--replace",
                           f"reference={c_reference}", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
