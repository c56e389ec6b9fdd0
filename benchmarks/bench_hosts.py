"""Benchmark: what one FMI call costs our FMUs in fmpy (a Python host) and in a plain C
host (tests/harness/host.c), with the launcher, with pythonfmu's binary alone, and the
native C FMUs.
Prints figures; asserts nothing.

    python benchmarks/bench_hosts.py [--calls N]
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from support.chost import (build_host, clean_environment, python_environment,  # noqa: E402
                           run_host, write_plan)
from heli_cosim.blocks import python_fmus as build  # noqa: E402
from heli_cosim.cli.main import make_system  # noqa: E402
from heli_cosim.fmi.instances import initialised  # noqa: E402
from heli_cosim.blocks.native import ensure_native  # noqa: E402

STOP = 200.0
FIRST_OUTPUT = {"plant": "elevation", "position_ctrl": "pitch_ref", "attitude_ctrl": "Vf",
                "reference": "travel_ref"}


def fmpy_per_call(path, block, calls):
    """Mean doStep and single-variable fmi2GetReal, in microseconds, inside fmpy."""
    with initialised(block, path) as c:
        fmu, vr = c.instance, [c.variable(FIRST_OUTPUT[block]).valueReference]
        a = time.perf_counter()
        for k in range(calls):
            fmu.doStep(k * 0.01, 0.01)
        b = time.perf_counter()
        for _ in range(calls):
            fmu.getReal(vr)
        e = time.perf_counter()
    return 1e6 * (b - a) / calls, 1e6 * (e - b) / calls


def c_host_run(host, system, folder, env):
    plan = write_plan(system, folder, STOP, record=["plant.elevation", "plant.travel"])
    done, timing, _ = run_host(host, plan, Path(folder) / "out.csv", env=env)
    if done.returncode != 0:
        raise SystemExit(f"C host failed: {done.stderr[-2000:]}")
    return timing


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--calls", type=int, default=20000)
    args = p.parse_args()
    fmus = build.ensure_built()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        plain = {b: build.build_fmu(b, tmp / "plain", launcher=False) for b in build.BLOCKS}
        host = build_host(tmp)

        def system(blocks):
            s = make_system("square")
            for block, path in blocks.items():
                s.replace(block, path)
            return s

        runs = {   # column label: (system, environment)
            "C: launcher": (system(fmus), clean_environment()),
            "C: pythonfmu+preload": (system(plain), python_environment()),
            "C: launcher+native plant": (system(dict(fmus, plant=ensure_native()["plant"])),
                                         clean_environment()),
            "C: four native": (system(ensure_native()), clean_environment()),
        }
        timings = {label: c_host_run(host, s, tmp / str(i), env)
                   for i, (label, (s, env)) in enumerate(runs.items())}
        print(f"one FMI call, microseconds (fmpy: mean of {args.calls} calls; C host: mean "
              f"over the {STOP:g} s square mission)")
        print(f"  {'block':14s} {'fmpy doStep':>12s} {'fmpy get':>9s}   "
              + "   ".join(f"{label:>22s}" for label in timings))
        for block in build.BLOCKS:
            step, get = fmpy_per_call(fmus[block], block, args.calls)
            cells = [f"{t[block]['doStep_us']:8.2f} / {t[block]['getset_us']:5.2f} "
                     for t in timings.values()]
            print(f"  {block:14s} {step:12.2f} {get:9.2f}   " + "   ".join(
                f"{cell:>22s}" for cell in cells))
        print("  (C host cells: doStep / one get or set; 'launcher': no Python in the host's "
              "environment; 'pythonfmu+preload': pythonfmu's binary alone, libpython in "
              "LD_PRELOAD)")
        for label, t in timings.items():
            print(f"  {label:22s} mission loop {t['loop_s']:6.3f} s, set-up {t['setup_s']:.3f} s")


if __name__ == "__main__":
    main()
