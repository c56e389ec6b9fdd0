"""Benchmark: what a campaign run costs against the loop's own cost, and the client's memory
against the number of runs. Prints figures; asserts nothing.

* native FMUs: a campaign's cost per run (its wall time x workers / runs, after a warm-up:
  everything a run costs a worker, Dask and the runner process included) beside a plain C
  loop over the same four native FMUs (tests/harness/host.c, writing the time column
  only) and beside our master's own
  time for one run (FMUs loaded before, every output recorded in memory);
* Python FMUs: the same, beside our master's own time for one run;
* ``heli-cosim run --native``: the master's time (results.csv and the summary's recorders)
  beside the same loop with the memory recorder;
* with ``--memory 500,2000``: the client's peak RSS (VmHWM of the ``heli-cosim
  montecarlo`` process alone, not its workers) for campaigns of those sizes.

    python benchmarks/bench_campaign.py [--runs N] [--workers W] [--stop-time S]
                                        [--memory 500,2000,10000]
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from bench_cosim import whole_process  # noqa: E402
from support.chost import build_host, clean_environment, run_host, write_plan  # noqa: E402
from heli_cosim.campaigns.cluster import dask_client, fmu_payload, run_cases  # noqa: E402
from heli_cosim.campaigns.montecarlo import make_cases  # noqa: E402
from heli_cosim.campaigns.worker import Evaluator, Runs  # noqa: E402
from heli_cosim.cli.main import make_system  # noqa: E402
from heli_cosim.master.master import Master  # noqa: E402
from heli_cosim.output.recorders import MemoryRecorder  # noqa: E402


def campaign_cost(system, runs, workers, stop):
    """Seconds a run costs a worker in a campaign: wall x workers / runs, after a warm-up
    (the workers have loaded the FMUs)."""
    settings = Runs.of("square", stop, 0.01, system.parameters)
    with dask_client(workers=workers) as client:
        run_cases(client, make_cases(2 * workers, 99, 0.3), system.components, settings,
                  progress=False)
        statuses = []
        began = time.perf_counter()
        run_cases(client, make_cases(runs, 1, 0.3), system.components, settings,
                  progress=False, on_result=lambda r: statuses.append(r[0]["status"]))
        wall = time.perf_counter() - began
    assert statuses.count("completed") == runs, set(statuses)
    return wall * workers / runs, 60 * runs / wall


def machinery(system, stop, runs):
    """What the campaign adds to a run inside a worker, measured in one process and so
    without the machine's run-to-run noise: the evaluator's wall time (parameters set,
    instances reset, the run, its figures and trajectory) minus the master's own time,
    the mean over ``runs`` runs after one."""
    blobs, _ = fmu_payload(system.components)
    evaluator = Evaluator(blobs, Runs.of("square", stop, 0.01, system.parameters))
    try:
        added = []
        for case in make_cases(runs + 1, 3, 0.3):
            began = time.perf_counter()
            _, _, seconds = evaluator(case)
            added.append(time.perf_counter() - began - seconds)
        return statistics.mean(added[1:]), seconds
    finally:
        evaluator.close()


def master_run(system, stop, repeat):
    """Our master's own time for one run (FMUs loaded before), the median of ``repeat``."""
    seconds = []
    for _ in range(repeat):
        master = Master(system)
        assert master.run(stop, [MemoryRecorder()]).completed
        seconds.append(master.timing["total"])
    return statistics.median(seconds)


def c_loop(system, stop, repeat, folder):
    """The plain C host's loop over the same FMUs, the median: its FMI calls one value
    each, its clock read around each call, and the time column written (as text) only."""
    folder.mkdir(parents=True, exist_ok=True)
    host = build_host(folder)
    seconds = []
    for k in range(repeat):
        plan = write_plan(system, folder / f"plan-{k}", stop)
        done, timing, _ = run_host(host, plan, folder / f"out-{k}.csv", env=clean_environment())
        if done.returncode != 0:
            raise SystemExit(f"C host failed: {done.stderr[-2000:]}")
        seconds.append(timing["loop_s"])
    return statistics.median(seconds)


def client_peak_rss(runs, workers, stop, folder):
    """Peak RSS (MB) of the montecarlo process itself, read from /proc while it runs."""
    command = [sys.executable, "-m", "heli_cosim.cli.main", "montecarlo", "--native",
               "--runs", str(runs), "--workers", str(workers), "--stop-time", str(stop),
               "--out", str(folder)]
    began = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    peak = 0
    while child.poll() is None:
        try:
            for line in Path(f"/proc/{child.pid}/status").read_text().splitlines():
                if line.startswith("VmHWM:"):
                    peak = max(peak, int(line.split()[1]))
        except OSError:
            pass
        time.sleep(0.2)
    if child.returncode != 0:
        raise SystemExit(f"montecarlo of {runs} runs failed: {child.stderr.read().decode()}")
    report = json.loads((Path(folder) / "campaign.json").read_text())
    return peak / 1024, time.perf_counter() - began, report["runs_per_minute"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=200)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--stop-time", type=float, default=200.0)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--memory", default="", help="campaign sizes for the client's peak RSS")
    args = p.parse_args()
    stop, n, w = args.stop_time, args.runs, args.workers
    native, python = make_system("square", native=True), make_system("square")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        loop = c_loop(native, stop, args.repeat, tmp / "host")
        own_native = master_run(native, stop, args.repeat)
        own_python = master_run(python, stop, max(1, args.repeat // 2))
        cost_native, rate_native = campaign_cost(native, n, w, stop)
        cost_python, rate_python = campaign_cost(python, max(w, n // 20), w, stop)
        alone_native, _ = campaign_cost(native, n // 2, 1, stop)
        alone_python, _ = campaign_cost(python, max(1, n // 40), 1, stop)
        _, summary = whole_process(tmp / "run-native", "--native")
        added_native, run_native = machinery(native, stop, args.repeat)
        added_python, run_python = machinery(python, stop, 2)
        print(f"square mission of {stop:g} s; campaign spread 0.3 on {w} local workers "
              f"(medians of {args.repeat} where repeated)")
        print(f"  native FMUs: a campaign run costs {cost_native * 1e3:7.1f} ms "
              f"({rate_native:.0f} runs/min); the C loop {loop * 1e3:.1f} ms: "
              f"x{cost_native / loop:.2f}; our master alone {own_native * 1e3:.1f} ms: "
              f"x{cost_native / own_native:.2f}")
        print(f"  Python FMUs: a campaign run costs {cost_python:7.3f} s "
              f"({rate_python:.1f} runs/min); our master alone {own_python:.3f} s: "
              f"x{cost_python / own_python:.2f}")
        print(f"  on 1 worker (the other core free, as for the master alone): native "
              f"{alone_native * 1e3:.1f} ms, x{alone_native / own_native:.2f} of our master, "
              f"x{alone_native / loop:.2f} of the C loop; Python {alone_python:.3f} s, "
              f"x{alone_python / own_python:.2f} of our master")
        print(f"  what the campaign adds to a run in a worker (figures, trajectory, reset): "
              f"native {added_native * 1e3:.1f} ms to {run_native * 1e3:.1f} ms "
              f"(x{1 + added_native / run_native:.2f}), Python {added_python * 1e3:.1f} ms to "
              f"{run_python:.3f} s (x{1 + added_python / run_python:.3f})")
        print(f"  heli-cosim run --native: the master's time {summary['wall_time_s'] * 1e3:.1f} ms "
              f"(results.csv and the summary recorded); with the memory recorder "
              f"{own_native * 1e3:.1f} ms: x{summary['wall_time_s'] / own_native:.2f}")
        for runs in [int(v) for v in args.memory.split(",") if v]:
            rss, wall, rate = client_peak_rss(runs, w, stop, tmp / f"mc-{runs}")
            print(f"  montecarlo --native --runs {runs}: client peak RSS {rss:.0f} MB, "
                  f"{wall:.0f} s, {rate:.0f} runs/min")


if __name__ == "__main__":
    main()
