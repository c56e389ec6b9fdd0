"""An FMU that ends the simulation is the end of the run, not a failure (master.py,
Component.ended): FMI 2.0's fmi2Discard from doStep with fmi2GetBooleanStatus
(fmi2Terminated) true, FMI 3.0's terminateSimulation. The run is completed (exit 0), has
every row up to the point the FMU reached, and the summary and the terminal say who ended
it and when; a Discard that is no end stays a failure (exit 1). Our plant recompiled so
(tests/support/ending.py) and the Reference FMUs' Stair, against fmpy's own run of it."""
import json

import fmpy
import numpy as np
import pytest

from heli_cosim.blocks.native import ensure_native
from heli_cosim.blocks.python_fmus import ensure_built
from heli_cosim.campaigns.worker import Case, Evaluator, Runs
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.helicopter.runner import make_system

from support.ending import END, ending_plant
from support.helpers import spy_on_close
from support.cli import cli


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    """(quirk, FMI version) -> our native plant with it; (None, version): as built."""
    out = tmp_path_factory.mktemp("ending")
    plain = {v: ensure_native(["plant"], fmi_version=v)["plant"] for v in (2, 3)}
    made = {(None, v): plain[v] for v in (2, 3)}
    for quirk, v in [("ends", 2), ("ends", 3), ("ends_discard", 3), ("ends_inside", 2),
                     ("discards", 2)]:
        made[quirk, v] = ending_plant(quirk, v, plain[v], out)
    return made


def fly(plant, compiled=True, coupling="ordered", stop=1.0):
    system = make_system("hover", replaces=[f"plant={plant}"], native=True)
    master = Master(system, 0.01, compiled=compiled, coupling=coupling)
    memory = MemoryRecorder()
    return master, master.run(stop, [memory]), np.array(memory.rows)


@pytest.fixture(scope="module")
def plain_rows(plants):
    return {v: fly(plants[None, v])[2] for v in (2, 3)}


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("quirk, version", [("ends", 2), ("ends", 3), ("ends_discard", 3)])
def test_an_fmu_that_ends_after_its_step_ends_a_completed_run_there(
        plants, plain_rows, monkeypatch, compiled, quirk, version):
    """The plant ends the simulation on the step that reaches 0.5 s (done): the run is
    completed, its rows those of a plain run up to 0.5 s, bit for bit (the point 0.5 s
    recorded), every instance terminated and freed. (FMI 3.0: with fmi3OK or with
    fmi3Discard, terminateSimulation set.)"""
    calls = spy_on_close(Master, monkeypatch)
    master, result, rows = fly(plants[quirk, version], compiled)
    assert master.loop_used == ("compiled" if compiled else "python")
    assert result.completed and result.error == "" and not result.fatal
    end = result.ended
    assert (end.component, end.call, end.at, end.reached) == ("plant", "doStep", END, True)
    assert end.how == ("fmi2Discard, fmi2Terminated" if version == 2
                       else "terminateSimulation")
    assert result.last_time == END and result.steps == 50
    assert len(rows) == 51 and np.array_equal(rows, plain_rows[version][:51])
    for name in ("reference", "position_ctrl", "attitude_ctrl", "plant"):
        assert f"{name}.terminate" in calls and f"{name}.freeInstance" in calls


@pytest.mark.parametrize("coupling", ["jacobi", "jacobi-ns"])
def test_the_jacobi_couplings_end_there_too(plants, coupling):
    """(jacobi's clock is a sum of steps: 50 of 10 ms are 0.5000000000000002)"""
    _, result, rows = fly(plants["ends", 2], coupling=coupling)
    assert result.completed and len(rows) == 51
    assert result.ended.at == pytest.approx(END, abs=1e-12) == rows[-1, 0]


@pytest.mark.parametrize("compiled", [True, False])
def test_an_fmu_that_ends_inside_a_step_ends_the_run_at_the_last_point(
        plants, plain_rows, compiled):
    """The plant refuses the step from 0.5 s with fmi2Discard, fmi2Terminated true and
    fmi2LastSuccessfulTime 0.5 s: the run ends completed at 0.5 s, no row after."""
    _, result, rows = fly(plants["ends_inside", 2], compiled)
    assert result.completed and result.ended.at == END and not result.ended.reached
    assert result.last_time == END and result.steps == 50
    assert len(rows) == 51 and np.array_equal(rows, plain_rows[2][:51])


@pytest.mark.parametrize("compiled", [True, False])
def test_a_discard_that_is_no_end_stays_a_failure(plants, compiled):
    _, result, rows = fly(plants["discards", 2], compiled)
    assert not result.completed and result.ended is None
    assert result.error.startswith("plant: doStep failed at t = 0.5 s (fmi2Discard)")
    assert len(rows) == 51


def test_the_terminal_and_the_summary_say_who_ended_the_run(plants, tmp_path, capsys):
    code, out, err = cli(capsys, "run", "--mission", "hover", "--stop-time", "1", "--native",
                         "--replace", f"plant={plants['ends', 2]}", "--out", tmp_path)
    assert code == 0 and err == ""
    assert ("plant ended the simulation in its doStep at t = 0.5 s (fmi2Discard, "
            "fmi2Terminated), before the stop time 1 s: the run ends there, its last point "
            "t = 0.5 s") in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["completed"] and summary["stop_time"] == END
    assert summary["ended_by_fmu"] == {"component": "plant", "call": "doStep", "at_s": END,
                                       "signal": "fmi2Discard, fmi2Terminated",
                                       "last_point_s": END}
    assert len((tmp_path / "results.csv").read_text().splitlines()) == 52
    code, _, err = cli(capsys, "run", "--mission", "hover", "--stop-time", "1", "--native",
                       "--replace", f"plant={plants['discards', 2]}", "--out", tmp_path)
    assert code == 1 and "plant: doStep failed at t = 0.5 s (fmi2Discard)" in err


def test_the_api_says_who_ended_the_run(plants):
    import heli_cosim
    run = heli_cosim.simulate("hover", stop_time=1.0, native=True,
                              replace={"plant": plants["ends", 3]})
    assert run.completed and run.time[-1] == END and len(run.time) == 51
    assert run.ended == {"component": "plant", "call": "doStep", "at_s": END,
                         "signal": "terminateSimulation", "last_point_s": END}
    assert heli_cosim.simulate("hover", stop_time=0.2, native=True).ended is None


def test_a_campaign_run_that_an_fmu_ends_is_a_completed_row(plants):
    """Campaigns share the master: the ended run is completed, and the next run (the
    ended instance not reset but loaded again) is as well."""
    fmus = dict(ensure_built())
    fmus["plant"] = plants["ends", 2]
    blobs = {block: (path.name, path.read_bytes()) for block, path in fmus.items()}
    evaluator = Evaluator(blobs, Runs.of("hover", 1.0))
    try:
        rows = [evaluator(Case(i, {}))[0] for i in (1, 2)]
    finally:
        evaluator.close()
    for row in rows:
        assert row["status"] == "completed" and row["error"] == ""


@pytest.mark.parametrize("standard", ["reference2", "reference3"])
@pytest.mark.parametrize("coupling", ["ordered", "jacobi-ns"])
def test_the_reference_stair_ends_its_run_at_9_s_as_in_fmpy(standard, coupling):
    """Stair counts up every second and ends the simulation at 9 s (FMI 2.0: fmi2Discard
    with fmi2Terminated; FMI 3.0: terminateSimulation): asked for 12 s, the run is
    completed with fmpy's 901 rows, the last at 9 s with the count 10."""
    from support.foreign import fmus
    from heli_cosim.system.system import System
    stair = fmus(standard)["Stair"]
    master = Master(System({"stair": stair}, [], {}), 0.01, coupling=coupling)
    memory = MemoryRecorder()
    result = master.run(12.0, [memory])
    assert result.completed and result.ended.component == "stair"
    assert result.ended.at == pytest.approx(9.0, abs=1e-9) and result.ended.reached
    theirs = fmpy.simulate_fmu(str(stair), stop_time=12.0, output_interval=0.01,
                               fmi_type="CoSimulation")
    assert len(theirs) == 901 == len(memory.rows)
    ours = np.array(memory.rows)
    assert np.array_equal(ours[:, 1], theirs["counter"])
    assert np.max(np.abs(ours[:, 0] - theirs["time"])) < 1e-12     # (their clock: k h)
    assert memory.rows[-1] == [9.0, 10]
