"""``heli-cosim tune`` end to end on short missions with our native FMUs: it finds gains
that meet requirements the paper's gains miss on a plant that is not the paper's rig, and
what it writes runs again (``run --parameter-set``); a failed run is an infeasible
candidate, not the end of the search; a tuning killed with SIGKILL resumes to the result
of one never killed; bad settings are one line, before any run."""
import json
import os
import signal
import time
from pathlib import Path

import pytest

import heli_cosim
from heli_cosim.campaigns.worker import default_of
from heli_cosim.tuning.design import GAINS, OWNER, design_of
from support.cli import cli, started

# our plant with its input gains halved and its damping doubled (Assumption 1 still holds:
# |b - bN| < bN), on which the paper's gains lose the travel reference's steady state
OFF_RIG = {"a1_e": 0.0472, "a1_p": 0.267, "b_t": 0.0454, "a2_e": -0.1, "a2_p": -0.046,
           "a2_t": -0.012}
OFF_SET = [arg for name, value in OFF_RIG.items() for arg in ("--set", f"plant.{name}={value}")]
SHORT = ["--mission", "square", "--stop-time", "100", "--native", "--workers", "2"]
NEED = ["--require", "verdict==ok", "--require", "travel_steady_max_deg<=0.5"]




def test_on_a_plant_off_the_paper_rig_tune_finds_gains_that_meet_what_the_paper_gains_miss(
        capsys, tmp_path):
    out = tmp_path / "tuned"
    code, text, err = cli(capsys, "tune", *SHORT, *OFF_SET, *NEED, "--plants", "3",
                          "--spread", "0.1", "--evaluations", "19", "--population", "6",
                          "--verify", "3", "--out", out)
    print(text, err)
    assert code == 0, err
    report = json.loads((out / "tuning.json").read_text())
    start, best = report["start"], report["best"]
    assert not start["feasible"] and "verdict==ok missed on 3 of 3 plants" in start["reason"]
    assert best["feasible"] and best["objective"] <= 0.5
    assert report["verification"]["tuned"]["feasible"]
    assert not report["verification"]["start"]["feasible"]
    assert len(report["candidates"]) == 19
    paper = {name: default_of(OWNER[name], name) for name in GAINS}
    design = design_of(paper)
    for candidate in report["candidates"]:                 # every one flown met the theory
        assert design.violations({**paper, **candidate["gains"]}) == []
    for name in ("tuned.ssv", "convergence.png", "verification.png", "verification.csv"):
        assert (out / name).stat().st_size > 0, name
    # the parameter set runs: the off-rig plant with the tuned gains tracks
    code, text, err = cli(capsys, "run", "--mission", "square", "--stop-time", "100",
                          "--native", *OFF_SET, "--parameter-set", out / "tuned.ssv",
                          "--out", tmp_path / "run")
    assert code == 0, err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["tracking"]["verdict"] == "ok"
    assert summary["errors_deg"]["travel"]["steady_max"] <= 0.5


def test_on_a_plant_of_another_make_tune_identifies_it_and_finds_gains_that_track(
        capsys, tmp_path):
    """tests/fmus/lagged_plant.py (plain pythonfmu: other coefficients, motor lags, coarser
    encoders), on which the paper's gains are degraded: --identify gets its input gains
    within 10 % and the search gains for which it tracks (verdict ok)."""
    from pythonfmu import FmuBuilder
    plant = FmuBuilder.build_FMU(Path(__file__).parents[1] / "fmus" / "lagged_plant.py",
                                 dest=tmp_path)
    out = tmp_path / "lagged"
    code, text, err = cli(capsys, "tune", "--replace", f"plant={plant}", "--identify",
                          "--spread", "0", "--mission", "square", "--stop-time", "100",
                          "--evaluations", "19", "--population", "6", "--verify", "0",
                          "--workers", "2", "--out", out)
    print(text, err)
    assert code == 0, err
    report = json.loads((out / "tuning.json").read_text())
    true = {"b_e_nom": 0.12, "b_p_nom": 0.42, "b_t_nom": 0.07}   # (lagged_plant.PARAMETERS)
    for name, value in true.items():
        assert abs(report["nominal"][name] / value - 1) < 0.10, (name, report["nominal"])
    assert not report["start"]["feasible"] and "verdict==ok" in report["start"]["reason"]
    assert report["best"]["feasible"]
    assert report["best"]["gains"] != report["start"]["gains"]


def test_a_failed_run_is_an_infeasible_candidate_with_its_reason_and_the_search_goes_on(
        capsys, tmp_path, failing_plant):
    code, text, err = cli(capsys, "tune", "--mission", "hover", "--stop-time", "40",
                          "--replace", f"plant={failing_plant}", "--spread", "0",
                          "--plants", "2", "--evaluations", "5", "--population", "2",  # (one plant: no spread)
                          "--workers", "2", "--out", tmp_path / "failing")
    assert code == 1
    assert err.strip().count("\n") == 0 and "no candidate met the requirements" in err
    report = json.loads((tmp_path / "failing" / "tuning.json").read_text())
    assert len(report["candidates"]) == 5                  # every evaluation flown
    for candidate in report["candidates"]:
        assert not candidate["feasible"]
        assert "1 of 1 runs failed" in candidate["reason"] and "plant" in candidate["reason"]
    assert not (tmp_path / "failing" / "tuned.ssv").exists()


RESUMED = ["tune", "--mission", "hover", "--stop-time", "40", "--native", "--plants", "2",
           "--evaluations", "13", "--population", "4", "--verify", "2", "--workers", "1",
           "--seed", "3"]


def test_a_tuning_killed_with_sigkill_resumes_to_the_uninterrupted_result(tmp_path):
    whole = started(*RESUMED, "--out", tmp_path / "whole")
    assert whole.wait(timeout=600) == 0, whole.stderr.read()
    killed = started(*RESUMED, "--out", tmp_path / "killed")
    journal = tmp_path / "killed" / "tuning.jsonl"
    deadline = time.monotonic() + 300
    while (not journal.exists() or len(journal.read_text().splitlines()) < 3) and \
            time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(killed.pid, signal.SIGKILL)                  # the client and its workers
    killed.wait(timeout=60)
    kept = len(journal.read_text().splitlines()) - 1
    assert 2 <= kept < 4, kept                             # killed part way
    resumed = started(*RESUMED, "--resume", "--out", tmp_path / "killed")
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    ours, theirs = (json.loads((tmp_path / d / "tuning.json").read_text())
                    for d in ("whole", "killed"))
    assert theirs["generations_resumed"] == kept and ours["generations_resumed"] == 0
    assert theirs["candidates"] == ours["candidates"]
    assert theirs["best"] == ours["best"] and theirs["verification"] == ours["verification"]
    assert (tmp_path / "killed" / "tuned.ssv").read_bytes() == \
        (tmp_path / "whole" / "tuned.ssv").read_bytes()


@pytest.mark.parametrize("args, words", [
    (["--tune", "k_e1,k_x2"], "design variable 'k_x2': the controllers have no such gain"),
    (["--bounds", "k_t1=5:0.1"], "--bounds k_t1=5:0.1: needs 0 < low < high"),
    (["--require", "travel_stedy_max_deg<=0.1"], "no run has a figure 'travel_stedy_max_deg'"),
    (["--ratio", "6"], "the start point breaks the paper's conditions: Lemma 1: f_e = 25"),
    (["--set", "position_ctrl.g_t=0.5"], "Lemma 1: f_t = 1 < r g_t = 5 x 0.5"),
    (["--spread", "0", "--vary", "plant.a1e=0.08:0.1"], "did you mean 'a1_e'?"),
])
def test_bad_settings_are_one_line_naming_them_before_any_run(capsys, tmp_path, args, words):
    code, _, err = cli(capsys, "tune", "--native", "--out", tmp_path / "bad", *args)
    assert code == 2 and err.count("\n") == 1 and words in err, err
    assert not (tmp_path / "bad" / "tuning.jsonl").exists()     # no search begun


def test_the_api_tunes_as_the_command_does(tmp_path):
    result = heli_cosim.tune("hover", stop_time=40.0, native=True, plants=2, evaluations=5,
                             population=2, verify=0, workers=1, output_dir=tmp_path,
                             tune="k_t1 k_t2")
    assert set(result.best) >= {"k_t1", "k_t2"} and result.tuned_ssv.exists()
    assert len(result.report["candidates"]) == 5
    with pytest.raises(heli_cosim.HeliCosimError, match="--objective travel_peek_deg"):
        heli_cosim.tune("hover", objective="travel_peek_deg")
