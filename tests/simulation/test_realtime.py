"""Paced runs (--real-time, simulate(real_time=)): each point waits for its wall-clock time,
in the compiled loop where it applies, the trajectory stays the unpaced one bit for bit,
summary.json has the pacing and deadline figures, pacing.png is drawn; --rt-priority,
--cpu and --deadline-miss.

The wall-clock checks have the tolerances of a shared machine: a paced run can never be
faster than its due times (a lower bound that holds however loaded the machine is), and
its achieved factor is only checked loosely from above; the precise figures are in
benchmarks/bench_realtime.py."""
import gc
import json
import os
import re
import time
from pathlib import Path

import numpy as np
import pytest
from pythonfmu import FmuBuilder

import heli_cosim
from heli_cosim.realtime import pacing, isolation as realtime
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.helicopter.runner import make_system
from heli_cosim.cli.main import parser
from support.cli import cli

HOVER = ["run", "--mission", "hover"]
KEYS = {"factor", "achieved_factor", "steps", "steps_late", "late_threshold_ms",
        "max_lateness_ms", "mean_lateness_ms", "loop", "period_ms", "lateness_ms",
        "computation_ms", "deadline_threshold_ms", "periods_late", "deadline_miss",
        "overrun_count", "overruns", "machine_stalls", "isolation", "late_periods",
        "handover_ms"}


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
    # paced or not: the same text, row for row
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


@pytest.fixture(scope="module")
def slow_reference(tmp_path_factory):
    """tests/fmus/slow_reference.py: a reference whose doStep sleeps 30 ms from 0.2 s to
    0.25 s (five steps longer than a 10 ms period), in the compiled loop."""
    return Path(FmuBuilder.build_FMU(Path(__file__).parents[1] / "fmus" / "slow_reference.py",
                                     dest=tmp_path_factory.mktemp("slow")))


def paced_master(native, factor=10, stop=1.0, **pacer_options):
    """(master, pacer, arrays) of a paced hover run in a Master, and the unpaced arrays."""
    system = make_system("hover", native=native)
    runs = []
    for pacer in (None, pacing.Pacer(factor, 0.01, **pacer_options)):
        master, memory = Master(system), MemoryRecorder()
        assert master.run(stop, [memory], pacer=pacer).completed
        runs.append((master, pacer, memory.arrays()))
    return runs[1], runs[0][2]


@pytest.mark.filterwarnings("ignore:real time x10 not kept")
@pytest.mark.parametrize("native", [True, False], ids=["native", "python"])
def test_paced_runs_take_the_compiled_loop_and_keep_every_bit(native):
    (master, pacer, paced), fast = paced_master(native)
    assert master.loop_used == "compiled" and pacer.loop == "compiled"
    assert paced.keys() == fast.keys()
    for name in fast:
        assert np.array_equal(paced[name], fast[name]), name
    # the C loop filled every point's slot: lateness >= 0 (it sleeps to the deadline),
    # a computation time and the slowest component of every point that stepped
    assert len(pacer.lateness) == 101 and np.all(pacer.lateness >= 0)
    assert np.all(pacer.compute > 0) and np.all(pacer.slowest[:100] >= 0)
    assert np.all(pacer.slowest_s[:100] <= pacer.compute[:100])
    assert pacer.names == list(master.system.components)


def check_figures(figures, steps, factor):
    assert set(figures) == KEYS
    assert figures["steps"] == steps and figures["factor"] == factor
    late = figures["lateness_ms"]
    assert set(late) == {"p50", "p99", "p99.9", "max"}
    assert 0 <= late["p50"] <= late["p99"] <= late["p99.9"] <= late["max"]
    assert late["max"] == figures["max_lateness_ms"]
    compute = figures["computation_ms"]
    assert 0 < compute["p50"] <= compute["p99"] <= compute["max"]
    assert figures["period_ms"] == pytest.approx(10 / factor)
    assert figures["deadline_threshold_ms"] == pytest.approx(figures["period_ms"] / 10)
    assert 0 <= figures["steps_late"] <= steps and 0 <= figures["periods_late"] <= steps
    assert figures["overrun_count"] == len(figures["overruns"])


@pytest.mark.filterwarnings("ignore:real time x10 not kept")
def test_the_figures_of_a_paced_run_are_ordered_and_pacing_png_is_drawn(tmp_path, capsys):
    code, _, err = cli(capsys, *HOVER, "--native", "--stop-time", "1", "--real-time", "10",
                       "--out", tmp_path / "paced")
    assert code == 0, err
    figures = json.loads((tmp_path / "paced" / "summary.json").read_text())["real_time"]
    check_figures(figures, 100, 10.0)
    assert figures["loop"] == "compiled" and figures["deadline_miss"] == "warn"
    assert figures["isolation"]["gc_frozen"] is True
    assert figures["isolation"]["rt_priority"] is None and figures["isolation"]["cpu"] is None
    png = (tmp_path / "paced" / "pacing.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
    code, _, err = cli(capsys, *HOVER, "--native", "--stop-time", "0.2", "--out",
                       tmp_path / "fast")
    assert code == 0, err
    assert not (tmp_path / "fast" / "pacing.png").exists()


@pytest.mark.filterwarnings("ignore:real time x10 not kept")
def test_a_spun_wait_keeps_the_trajectory_and_ends_on_the_deadline():
    """--spin-us: the compiled loop wakes early and spins; it never releases a point
    before its due time (lateness >= 0) and the rows are the unpaced ones."""
    (master, pacer, paced), fast = paced_master(True, stop=0.5, spin=0.5e-3)
    assert master.loop_used == "compiled" and pacer.spin == 0.5e-3
    assert np.all(pacer.lateness >= 0)
    for name in fast:
        assert np.array_equal(paced[name], fast[name]), name
    # every wait's spin noted its longest gap between two clock reads (under the wait)
    assert not np.isnan(pacer.stall[1:]).any() and np.all(pacer.stall[1:] >= 0)
    stalls = pacer.figures()["machine_stalls"]
    assert stalls["largest_ms"] == pytest.approx(pacer.stall[1:].max() * 1e3)
    assert 0 <= stalls["periods_late_by_stall"] <= stalls["periods_late"]


def test_late_periods_are_the_machines_where_a_gap_in_the_spin_made_them_late():
    """machine_stalls: a period is the machine's when, without the longest gap its spin
    saw, it would have been within the deadline (1 ms of a 10 ms period)."""
    pacer = pacing.Pacer(1, 0.01)
    pacer.begin(5)
    pacer._last_k = 5
    pacer.lateness[1:] = [0.0001, 0.004, 0.004, 0.0, 0.0015]
    pacer.stall[1:] = [0.00005, 0.0038, 0.0002, 0.0006, 0.0]
    stalls = pacer.figures()["machine_stalls"]
    assert stalls == {"largest_ms": pytest.approx(3.8), "over_threshold": 3,
                      "threshold_ms": pytest.approx(0.1), "periods_late_by_stall": 1,
                      "periods_late": 3}
    assert pacing.Pacer(1, 0.01).figures()["machine_stalls"] is None   # nothing spun


def test_the_probe_sees_the_cpu_taken_from_its_thread():
    """realtime.probe spins a thread in windows of its periods; another thread pinned to
    the same CPU takes it in turns (the scheduler's slices of a few ms): the probe counts
    those gaps, and how late its sleeps woke."""
    import threading
    cpu = min(os.sched_getaffinity(0))
    stop = threading.Event()

    def busy():
        os.sched_setaffinity(0, {cpu})
        while not stop.is_set():
            sum(range(1000))
    rival = threading.Thread(target=busy)
    rival.start()
    try:
        found = realtime.probe(0.5, cpu=cpu, period=0.01, window=0.009)
    finally:
        stop.set()
        rival.join()
    assert found["isolation"]["cpu"] == cpu and found["seconds"] == 0.5
    wake = found["wake_ms"]
    assert 0 <= wake["p50"] <= wake["p99"] <= wake["p99.9"] <= wake["p100"]
    assert found["gaps"] >= found["gaps_over_ms"]["0.1"] >= found["gaps_over_ms"]["1"] >= 1
    assert found["largest_gap_ms"] == found["largest"][0]["ms"] >= 1.0
    assert found["gaps_total_ms"] >= found["largest_gap_ms"]


@pytest.mark.skipif(pacing.rt_budget() is None, reason="no real-time budget on this system")
def test_a_spin_beyond_the_kernels_real_time_budget_is_refused(tmp_path, capsys):
    """At SCHED_FIFO a spin of nearly the whole period would have the kernel throttle the
    loop (50 ms of every second by default): bad input, naming the budget."""
    budget = pacing.rt_budget()[0]
    spin = f"{(budget + (1 - budget) / 2) * 10_000:g}"
    code, _, err = cli(capsys, *HOVER, "--stop-time", "0.1", "--real-time", "--rt-priority",
                       "10", "--spin-us", spin, "--out", tmp_path / "r")
    assert code == 2 and err.strip().count("\n") == 0
    assert f"--spin-us {spin} spins" in err and "sched_rt_runtime_us" in err, err
    assert not (tmp_path / "r").exists()


@pytest.mark.filterwarnings("ignore:real time x10 not kept")
def test_the_python_loop_keeps_its_pacing_and_gives_the_same_figures():
    """The jacobi coupling runs in the Python loop: paced there, with the same figures."""
    paced = heli_cosim.simulate("hover", stop_time=0.5, real_time=10, coupling="jacobi")
    check_figures(paced.summary["real_time"], 50, 10.0)
    assert paced.summary["real_time"]["loop"] == "python"


def test_a_slow_step_is_an_overrun_naming_its_component(tmp_path, capsys, slow_reference):
    code, _, err = cli(capsys, *HOVER, "--stop-time", "0.4", "--real-time",
                       "--replace", f"reference={slow_reference}", "--out", tmp_path)
    assert code == 0, err
    figures = json.loads((tmp_path / "summary.json").read_text())["real_time"]
    check_figures(figures, 40, 1.0)
    assert figures["loop"] == "compiled"
    slow = [o for o in figures["overruns"] if 0.195 <= o["time_s"] <= 0.245]
    assert len(slow) == 5                      # each 30 ms step is one, named
    for overrun in slow:
        assert overrun["slowest"] == "reference"
        assert overrun["computation_ms"] >= overrun["slowest_ms"] >= 25
    assert figures["periods_late"] >= 5        # (the points after them started late)
    assert figures["max_lateness_ms"] > 20
    warned = [line for line in err.splitlines() if "overrun" in line]
    assert len(warned) == 1 and "longest doStep: reference" in warned[0]


def test_deadline_miss_abort_ends_the_run_with_exit_1_naming_the_time(tmp_path, capsys,
                                                                     slow_reference):
    code, _, err = cli(capsys, *HOVER, "--stop-time", "0.4", "--real-time",
                       "--deadline-miss", "abort", "--replace", f"reference={slow_reference}",
                       "--out", tmp_path)
    assert code == 1
    assert len(err.strip().splitlines()) == 1, err
    found = re.fullmatch(r"heli-cosim: run stopped: deadline missed at t = ([\d.]+) s: the "
                         r"period began ([\d.]+) ms late \(more than 10% of the 10 ms "
                         r"period; --deadline-miss abort\); results up to t = ([\d.]+) s "
                         r"kept in .*", err.strip())
    assert found, err
    missed, late, kept = float(found[1]), float(found[2]), float(found[3])
    assert late > 1.0
    assert missed <= 0.21 + 1e-9               # the slow step at 0.2 s, or a hiccup before
    assert kept == pytest.approx(missed - 0.01)
    times = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1, ndmin=2)[:, 0]
    assert times[-1] == pytest.approx(kept)
    figures = json.loads((tmp_path / "summary.json").read_text())["real_time"]
    assert figures["deadline_miss"] == "abort" and figures["periods_late"] >= 1


@pytest.mark.parametrize("options, message", [
    (["--real-time", "--cpu", "9999"], "--cpu 9999: not a CPU this process may run on"),
    (["--real-time", "--cpu", "-1"], "--cpu -1: not a CPU this process may run on"),
    (["--real-time", "--rt-priority", "0"], "--rt-priority must be an integer from 1 to"),
    (["--cpu", "0"], "--cpu needs --real-time"),
    (["--rt-priority", "10"], "--rt-priority needs --real-time"),
    (["--spin-us", "100"], "--spin-us needs --real-time"),
    (["--real-time", "--spin-us", "-5"], "--spin-us must be from 0 to 1e6 us, got -5")])
def test_bad_isolation_options_are_one_line_and_exit_2(tmp_path, capsys, options, message):
    code, _, err = cli(capsys, *HOVER, "--stop-time", "0.1", *options, "--out", tmp_path / "r")
    assert code == 2
    assert err.strip().count("\n") == 0
    assert err.startswith(f"heli-cosim: error: {message}"), err
    assert not (tmp_path / "r").exists()


def test_isolation_applies_and_restores_the_loop_threads_settings():
    before = (os.sched_getscheduler(0), os.sched_getaffinity(0), gc.isenabled())
    cpu = min(before[1])
    lines = []
    with realtime.isolated(priority=10, cpu=cpu, warn=lines.append) as isolation:
        assert not gc.isenabled()
        assert os.sched_getaffinity(0) == {cpu}
        if isolation.report["rt_priority"] is not None:        # (allowed: root here)
            assert os.sched_getscheduler(0) & ~getattr(os, "SCHED_RESET_ON_FORK", 0) \
                == os.SCHED_FIFO
        else:
            assert len(lines) >= 1
        held = isolation.report["cpu_dma_latency_us"]
        if held is not None:                    # the kernel's PM QoS request, held at 0
            assert held == 0 and cpu_dma_latency() == 0
        else:
            assert any(realtime.CPU_DMA_LATENCY in line for line in lines)
    assert (os.sched_getscheduler(0), os.sched_getaffinity(0), gc.isenabled()) == before
    if held is not None:
        assert cpu_dma_latency() > 0                # let go with the isolation


def cpu_dma_latency():
    """The CPUs' wake-up latency the kernel now grants (us), as the file reads."""
    import struct
    with open(realtime.CPU_DMA_LATENCY, "rb") as f:
        return struct.unpack("i", f.read(4))[0]


def test_a_refused_priority_is_one_warning_and_the_run_goes_on(monkeypatch):
    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    lines = []
    with realtime.isolated(priority=50, warn=lines.append) as isolation:
        pass
    assert isolation.report["rt_priority"] is None
    refused = [line for line in lines if "--rt-priority" in line]
    assert refused == ["--rt-priority 50: SCHED_FIFO not allowed (Operation not permitted); "
                       "the run goes on without it"]


def test_ctrl_c_ends_a_paced_compiled_run_within_a_short_chunk(tmp_path):
    """A paced compiled loop returns to Python every ~0.1 s of wall time (unpaced: every
    500 rows, 5 s at real time), so Ctrl-C stops it well before the 5 s mark."""
    from support.interrupt import interrupt_a_run
    code, err = interrupt_a_run(tmp_path / "run", "--native", "--real-time")
    assert code == 130, err
    found = re.fullmatch(r"heli-cosim: run interrupted at t = ([\d.]+) s; results up to "
                         r"t = ([\d.]+) s kept in (.*)", err.strip())
    assert found, err
    stopped, kept = float(found[1]), float(found[2])
    assert 0 < kept <= stopped < 5
    figures = json.loads((tmp_path / "run" / "summary.json").read_text())["real_time"]
    assert figures["loop"] == "compiled" and figures["steps"] >= round(kept / 0.01)


def test_latency_tells_what_the_machine_gives_a_loop(tmp_path, capsys):
    """heli-cosim latency: the probe's figures as lines (and JSON); bad input exit 2."""
    code, out, err = cli(capsys, "latency", "--seconds", "0.3", "--cpu",
                         str(min(os.sched_getaffinity(0))), "--json", tmp_path / "l.json")
    assert code == 0, err
    assert out.startswith("0.3 s of 10 ms periods, a thread at normal priority, CPU ")
    assert "woke after its sleep late by [ms]: p50 " in out and "while it spun 5 ms" in out
    found = json.loads((tmp_path / "l.json").read_text())
    assert found["seconds"] == 0.3 and found["isolation"]["rt_priority"] is None
    assert f"max {found['wake_ms']['p100']:.3f}" in out
    for options, message in ((["--seconds", "0"], "--seconds must be positive"),
                             (["--cpu", "9999"], "--cpu 9999: not a CPU")):
        code, _, err = cli(capsys, "latency", *options)
        assert code == 2 and err.startswith(f"heli-cosim: error: {message}"), err
