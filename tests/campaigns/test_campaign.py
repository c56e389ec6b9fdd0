"""Campaigns on a local Dask cluster of 2 worker processes; the draws; the sweep."""
import csv
import json
import math

import pytest

from heli_cosim.campaigns.montecarlo import ASSUMPTION_MARGIN, GAINS, draw, make_cases
from heli_cosim.campaigns.worker import Runs
from heli_cosim.cli.main import make_system
from heli_cosim.campaigns.cluster import dask_client
from heli_cosim.campaigns.sweep import fitted_slope, parse_couple

from support.collect import collected
from support.cli import cli

SHORT = ["--mission", "square", "--stop-time", "3"]


@pytest.fixture(scope="module")
def client():
    with dask_client(workers=2) as c:
        assert len(c.scheduler_info()["workers"]) == 2
        yield c


def table(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_draw_depends_only_on_seed_and_run():
    assert draw(7, 3, 0.3) == draw(7, 3, 0.3)
    assert draw(7, 3, 0.3) != draw(7, 4, 0.3) != draw(8, 3, 0.3)
    assert [c.parameters for c in make_cases(5, 7, 0.3)][3] == {"plant": draw(7, 3, 0.3)}


def test_draws_stay_within_the_spread_and_assumption_1():
    from heli_cosim.campaigns.worker import default_of as _defaults
    for run in range(300):
        plant = draw(1, run, 0.9)        # a spread wide enough to hit Assumption 1's edge
        for name, value in plant.items():
            if name.endswith("_phase"):
                assert 0 <= value < 2 * math.pi
            elif name.endswith("_amp"):
                assert 0 <= value <= 2 * _defaults("plant", name)
            else:
                default = _defaults("plant", name)
                assert abs(value - default) <= 0.9 * abs(default) + 1e-15, name
        for gain, (block, nominal) in GAINS.items():
            b_nom = _defaults(block, nominal)
            assert abs(plant[gain] - b_nom) <= ASSUMPTION_MARGIN * b_nom, gain


def test_a_small_campaign_one_row_per_run_same_seed_same_table(tmp_path, capsys):
    args = ["montecarlo", *SHORT, "--runs", "4", "--spread", "0.3", "--workers", "2"]
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        code, out, err = cli(capsys, *args, "--seed", seed, "--out", tmp_path / name)
        assert code == 0, err
    a, b, c = (table(tmp_path / n / "runs.csv") for n in "abc")
    assert [r["run"] for r in a] == ["0", "1", "2", "3"]
    assert all(r["status"] == "completed" for r in a)
    assert (tmp_path / "a" / "runs.csv").read_bytes() == (tmp_path / "b" / "runs.csv").read_bytes()
    assert [r["plant.a1_e"] for r in a] != [r["plant.a1_e"] for r in c]
    assert [r["travel_peak_deg"] for r in a] != [r["travel_peak_deg"] for r in c]
    report = json.loads((tmp_path / "a" / "campaign.json").read_text())
    assert report["workers"] == 2 and report["completed"] == 4
    assert (tmp_path / "a" / "campaign.png").stat().st_size > 10_000
    assert "p50" in out and "4 runs: 4 completed" in out


def test_a_failing_run_is_recorded_and_the_others_complete(client):
    system = make_system("square")
    settings = Runs.of("square", 2.0, 0.01, system.parameters)
    cases = make_cases(4, 5, 0.3)
    cases[2].parameters["plant"]["Vop"] = -1.0          # outside the valid range
    results = collected(client, cases, system.components, settings)
    rows = [r[0] for r in results]
    assert [r["run"] for r in rows] == [0, 1, 2, 3]
    assert [r["status"] for r in rows] == ["completed", "completed", "failed", "completed"]
    assert "Vop" in rows[2]["error"] and "must be > 0" in rows[2]["error"]
    assert results[2][1] is None and results[3][1] is not None
    # the worker that saw the failure went on with fresh instances: same figures as alone
    again = collected(client, [cases[3]], system.components, settings)
    assert again[0][0]["travel_peak_deg"] == rows[3]["travel_peak_deg"]


def test_reused_instances_give_the_same_rows_as_reloaded_ones(client):
    system = make_system("square")
    cases = make_cases(3, 11, 0.3)
    rows = {}
    for reuse in (True, False):
        settings = Runs.of("square", 2.0, 0.01, system.parameters, reuse_instances=reuse)
        rows[reuse] = [r[0] for r in collected(client, cases, system.components, settings)]
    def plain(rows):                    # NaN (no steady window in 2 s) compares unequal
        return [{k: None if isinstance(v, float) and math.isnan(v) else v
                 for k, v in r.items()} for r in rows]
    assert plain(rows[True]) == plain(rows[False])
    assert all(r["status"] == "completed" for r in rows[True])


def test_sweep_of_g_e_shows_the_one_over_g_law(tmp_path, capsys):
    """Lemma 1 on the elevation channel, ideal sensors, hover after 30 s: the ultimate
    error falls with g (f = 5 g) close to 1/g."""
    code, out, err = cli(capsys, "sweep", "--parameter", "attitude_ctrl.g_e", "--values",
                         "1,2,5,10", "--couple", "f=5g", "--mission", "hover",
                         "--set", "plant.counts_e=0", "--set", "plant.counts_p=0",
                         "--set", "plant.counts_t=0", "--workers", "2", "--out", tmp_path)
    assert code == 0, err
    report = json.loads((tmp_path / "sweep.json").read_text())
    errors = report["ultimate_error_deg"]
    print("g_e sweep:", errors, "slope", report["slope"])
    assert all(a > b for a, b in zip(errors, errors[1:]))          # monotone
    assert -1.4 < report["slope"] < -0.6
    rows = table(tmp_path / "sweep.csv")
    assert [float(r["attitude_ctrl.f_e"]) for r in rows] == [5.0, 10.0, 25.0, 50.0]
    assert (tmp_path / "sweep.png").is_file() and "slope" in out


def test_couple_and_slope_helpers():
    assert parse_couple("f=5g", "attitude_ctrl.g_e") == ("attitude_ctrl.f_e", 5.0)
    assert parse_couple("f_t=2*g", "position_ctrl.g_t") == ("position_ctrl.f_t", 2.0)
    with pytest.raises(ValueError, match="--couple"):
        parse_couple("f=5x", "attitude_ctrl.g_e")
    assert fitted_slope([1, 10, 100], [3.0, 0.3, 0.03]) == pytest.approx(-1.0)


@pytest.mark.parametrize("args, expected", [
    (["--runs", "0"], "--runs must be at least 1"),
    (["--spread", "1.5"], "--spread must be in [0, 1)"),
    (["--workers", "0"], "--workers must be at least 1"),
    (["--set", "plant.nothing=1"], "nothing"),
])
def test_bad_campaign_input(tmp_path, capsys, args, expected):
    code, _, err = cli(capsys, "montecarlo", *SHORT, *args, "--out", tmp_path)
    assert code == 2 and expected in err


def test_sweep_rejects_unknown_parameter(tmp_path, capsys):
    code, _, err = cli(capsys, "sweep", "--parameter", "plant.a1_e", "--values", "1,2",
                       "--out", tmp_path)
    assert code == 2 and "the sweep knows" in err


def test_campaign_on_an_existing_scheduler(tmp_path, capsys):
    """--scheduler ADDRESS: the campaign goes to a cluster that was already running (here a
    local one standing in for a remote cluster); the FMUs reach its workers by plugin."""
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster:
        code, out, err = cli(capsys, "montecarlo", *SHORT, "--runs", "3", "--seed", "1",
                             "--scheduler", cluster.scheduler_address, "--out", tmp_path)
    assert code == 0, err
    rows = table(tmp_path / "runs.csv")
    assert [r["status"] for r in rows] == ["completed"] * 3
    assert json.loads((tmp_path / "campaign.json").read_text())["workers"] == 2


def test_a_run_whose_fmu_went_fatal_retires_its_runner_process(tmp_path):
    """A plant built by plain pythonfmu raises in run 1 (fmi2Fatal): that run is a failed
    row, the runner process it ran in is ended (campaigns.isolation: FMI allows no further
    call to that FMU), and every other run completes in a process where that FMU never
    failed; the Dask workers themselves stay."""
    import os
    from pathlib import Path
    from pythonfmu import FmuBuilder
    from heli_cosim.blocks import python_fmus as build
    from heli_cosim.campaigns.worker import Case
    raising = FmuBuilder.build_FMU(Path(__file__).parents[1] / "fmus" / "raising_plant.py",
                                   dest=tmp_path)
    paths = dict(build.ensure_built(), plant=Path(raising))
    cases = [Case(i, {"plant": {"fail_in": 1 if i == 1 else 0, "fail_at": 0.5}})
             for i in range(6)]
    settings = Runs.of("hover", 1.0)
    with dask_client(workers=2) as c:
        before = set(c.run(os.getpid).values())
        results = collected(c, cases, paths, settings)
        after = worker_pids_once_settled(c)
    rows = [row for row, _, _ in results]
    assert [r["run"] for r in rows] == list(range(6))
    assert rows[1]["status"] == "failed" and "fmi2Fatal" in rows[1]["error"]
    assert "rotor model diverged" in rows[1]["error"]
    assert all(r["status"] == "completed" for i, r in enumerate(rows) if i != 1), rows
    assert after == before                 # the runner was replaced, not the worker


def worker_pids_once_settled(client, workers=2, seconds=60):
    """The worker processes' pids once ``workers`` of them answer (one may be restarting)."""
    import os
    import time
    deadline = time.monotonic() + seconds
    while True:
        try:
            client.wait_for_workers(workers, timeout=seconds)
            pids = client.run(os.getpid)
            if len(pids) == workers:
                return set(pids.values())
        except Exception:
            if time.monotonic() > deadline:
                raise
        time.sleep(0.5)
