"""Benchmark: a Monte-Carlo campaign on 1 and 2 local worker processes (runs per minute,
parallel efficiency), reused against reloaded FMU instances, and the cost of one run
against a single ``heli-cosim run``. Prints figures; asserts nothing.

    python benchmarks/bench_campaign.py [--runs N] [--stop-time S]
"""
import argparse
import subprocess
import sys
import tempfile
import time

from heli_cosim.campaigns.montecarlo import make_cases
from heli_cosim.campaigns.worker import Settings
from heli_cosim.cli.main import make_system
from heli_cosim.campaigns.cluster import dask_client, run_cases


def campaign(workers, runs, stop, reuse=True):
    system = make_system("square")
    settings = Settings("square", 1, stop, 0.01, system.parameters, reuse_instances=reuse)
    cases = make_cases(runs, 1, 0.3)
    with dask_client(workers=workers) as client:
        run_cases(client, make_cases(workers, 99, 0.3), system.components, settings,
                  progress=False)                    # warm-up: workers load the FMUs
        began = time.perf_counter()
        results = run_cases(client, cases, system.components, settings, progress=False)
        wall = time.perf_counter() - began
    assert all(r[0]["status"] == "completed" for r in results)
    return wall, sum(r[2] for r in results) / runs


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--stop-time", type=float, default=200.0)
    args = p.parse_args()
    n, stop = args.runs, args.stop_time
    one, run_1 = campaign(1, n, stop)
    two, run_2 = campaign(2, n, stop)
    reload_two, run_reload = campaign(2, n, stop, reuse=False)
    with tempfile.TemporaryDirectory() as tmp:
        began = time.perf_counter()
        subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", "run", "--mission", "square",
                        "--stop-time", str(stop), "--out", tmp], check=True,
                       capture_output=True)
        single = time.perf_counter() - began
    print(f"campaign of {n} square missions of {stop:g} s, spread 0.3 (after a warm-up)")
    print(f"  1 worker process:  {one:7.1f} s  {60 * n / one:6.1f} runs/min")
    print(f"  2 worker processes: {two:6.1f} s  {60 * n / two:6.1f} runs/min")
    print(f"  parallel efficiency on 2: {one / (2 * two):.2f}  (speed-up {one / two:.2f})")
    print(f"  one run inside a worker: {run_1:.3f} s (1 worker), {run_2:.3f} s (2 workers)")
    print(f"  2 workers, instances reloaded for every run: {reload_two:.1f} s "
          f"({60 * n / reload_two:.1f} runs/min; a run {run_reload:.3f} s) against "
          f"{two:.1f} s with reset")
    print(f"  a single 'heli-cosim run' (new process, build cache warm, results and "
          f"figure written): {single:.2f} s")


if __name__ == "__main__":
    main()
