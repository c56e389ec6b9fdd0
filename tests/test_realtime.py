"""Paced runs (--real-time, simulate(real_time=)): each point waits for its wall-clock time,
the trajectory stays the unpaced one bit for bit, summary.json has the pacing figures.

The wall-clock checks have the tolerances of a shared machine: a paced run can never be
faster than its due times (a lower bound that holds however loaded the machine is), and
its achieved factor is only checked loosely from above; the precise figures are in
benchmarks/bench_realtime.py."""
import json
import time

import numpy as np
import pytest

import heli_cosim
from heli_cosim.simulation import pacing
from heli_cosim.cli.main import parser
from test_cli import cli

HOVER = ["run", "--mission", "hover"]
KEYS = {"factor", "achieved_factor", "steps", "steps_late", "late_threshold_ms",
        "max_lateness_ms", "mean_lateness_ms"}


def timed_cli(capsys, *args):
    began = time.perf_counter()
    code, out, err = cli(capsys, *args)
    return code, out, err, time.perf_counter() - began


def test_real_time_takes_factor_one_by_default_and_is_off_without_the_option():
    assert parser().parse_args(HOVER + ["--real-time", "--out", "x"]).real_time == 1.0
    assert parser().parse_args(HOVER + ["--real-time", "10", "--out", "x"]).real_time == 10
    assert parser().parse_args(HOVER + ["--out", "x"]).real_time is None


def test_factor_one_takes_the_wall_clock_and_keeps_the_trajectory(tmp_path, capsys):
    code, _, err = cli(capsys, *HOVER, "--stop-time", "1", "--out", tmp_path / "fast")
    assert code == 0, err
    code, _, err, wall = timed_cli(capsys, *HOVER, "--stop-time", "1", "--real-time",
                                   "--out", tmp_path / "paced")
    assert code == 0, err
    assert wall >= 0.99
    paced = json.loads((tmp_path / "paced" / "summary.json").read_text())
    assert set(paced["real_time"]) == KEYS
    figures = paced["real_time"]
    assert figures["factor"] == 1.0 and figures["steps"] == 100
    assert 0.8 <= figures["achieved_factor"] <= 1.05
    assert figures["late_threshold_ms"] == 1.0
    assert 0 <= figures["mean_lateness_ms"] <= figures["max_lateness_ms"]
    assert "real_time" not in json.loads((tmp_path / "fast" / "summary.json").read_text())
    # the compiled loop unpaced, the Python loop paced: the same text, row for row
    assert ((tmp_path / "paced" / "results.csv").read_text()
            == (tmp_path / "fast" / "results.csv").read_text())


@pytest.mark.filterwarnings("ignore:real time x10 not kept")     # a loaded machine's hiccups
def test_api_factor_ten_paces_and_keeps_every_array():
    fast = heli_cosim.simulate("hover", stop_time=2, output_dir=None)
    began = time.perf_counter()
    paced = heli_cosim.simulate("hover", stop_time=2, output_dir=None, real_time=10)
    assert time.perf_counter() - began >= 0.2
    assert paced.summary["real_time"]["factor"] == 10.0
    assert paced.summary["real_time"]["achieved_factor"] <= 10.5
    assert paced.columns == fast.columns
    for name in fast.columns:
        assert np.array_equal(paced[name], fast[name]), name


@pytest.mark.parametrize("factor", ["0", "-1", "nan", "inf"])
def test_a_factor_that_is_not_positive_is_one_line_and_exit_2(tmp_path, capsys, factor):
    code, out, err = cli(capsys, *HOVER, "--stop-time", "1", "--real-time", factor,
                         "--out", tmp_path / "run")
    assert code == 2
    assert err.strip().count("\n") == 0
    assert err.startswith("heli-cosim: error: --real-time must be a number > 0")
    assert not (tmp_path / "run").exists()
    with pytest.raises(heli_cosim.HeliCosimError, match="--real-time must be"):
        heli_cosim.simulate("hover", stop_time=1, real_time=float(factor))


def test_a_run_that_cannot_keep_up_warns_in_one_line_and_goes_on(tmp_path, capsys):
    code, out, err = cli(capsys, *HOVER, "--stop-time", "0.5", "--real-time", "1e6",
                         "--out", tmp_path)
    assert code == 0, err
    warnings = [line for line in err.splitlines() if "not kept" in line]
    assert len(warnings) == 1
    assert warnings[0].startswith("heli-cosim: warning: real time x1e+06 not kept: ")
    figures = json.loads((tmp_path / "summary.json").read_text())["real_time"]
    assert figures["steps_late"] > 0
    assert f"{figures['steps_late']} of 50 steps late" in warnings[0]
    assert figures["achieved_factor"] < 1e6
    assert len(np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)) == 51


def test_pacer_figures_from_a_clock_running_behind():
    """Points 1..4 released 0.5, 2, 3 and 0.5 ms late: two late (> 1 ms), largest 3 ms,
    mean 1.5 ms; 0.04 simulated s took 40.5 ms of wall time at factor 1."""
    now = [100.0]
    pacer = pacing.Pacer(1, 0.01, clock=lambda: now[0])
    pacer.wait(0)
    assert pacer.shortfall() is None and pacer.achieved_factor() is None
    for k, lag in enumerate([0.5e-3, 2e-3, 3e-3, 0.5e-3], start=1):
        now[0] = 100.0 + k * 0.01 + lag
        pacer.wait(k)
    figures = pacer.figures()
    assert figures["steps"] == 4 and figures["steps_late"] == 2
    assert figures["max_lateness_ms"] == pytest.approx(3.0)
    assert figures["mean_lateness_ms"] == pytest.approx(1.5)
    assert figures["achieved_factor"] == pytest.approx(0.04 / 0.0405)
    assert pacer.shortfall() == ("real time x1 not kept: 2 of 4 steps late (by more than "
                                 "1 ms), largest 3.0 ms; achieved x0.988")


def test_a_short_hiccup_is_counted_but_not_warned_about():
    """A point 3 ms late at factor 1 (10 ms steps) after which the run catches up: late in
    the figures, no warning; 12 ms late (more than a step): a warning."""
    for lag, warned in ((3e-3, False), (12e-3, True)):
        now = [0.0]
        pacer = pacing.Pacer(1, 0.01, clock=lambda: now[0])
        pacer.wait(0)
        for k in range(1, 101):
            now[0] = k * 0.01 + (lag if k == 50 else 0.0)
            pacer.wait(k)
        assert pacer.figures()["steps_late"] == 1
        assert (pacer.shortfall() is not None) == warned
