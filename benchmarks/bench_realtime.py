"""Benchmark: how well a paced run (``--real-time``) keeps the wall clock. Runs S seconds
of hover through ``heli_cosim.simulate`` at each factor and prints the wall time of the
run, the achieved factor and the lateness of its points (summary["real_time"]). Prints
figures; asserts nothing (the tests check loose bounds only, this machine being shared).

    python benchmarks/bench_realtime.py [--stop-time 5] [--factors 1,10]
"""
import argparse
import time
import warnings

import heli_cosim


def paced(stop_time, factor):
    """One paced hover run: (wall time of the call, its summary's pacing figures)."""
    began = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # the figures below say it all
        result = heli_cosim.simulate("hover", stop_time=stop_time, real_time=factor)
    return time.perf_counter() - began, result.summary["real_time"]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--stop-time", type=float, default=5.0)
    p.add_argument("--factors", default="1,10")
    args = p.parse_args()
    heli_cosim.simulate("hover", stop_time=0.1)          # builds and warms up the FMUs
    print(f"{args.stop_time:g} s of hover, 10 ms steps")
    print("factor  wall [s]  due [s]  achieved  late (> 1 ms)  largest [ms]  mean [ms]")
    for factor in (float(f) for f in args.factors.split(",")):
        wall, f = paced(args.stop_time, factor)
        print(f"{factor:6g}  {wall:8.3f}  {args.stop_time / factor:7.3f}  "
              f"{f['achieved_factor']:8.4f}  {f['steps_late']:5d} of {f['steps']:<5d}  "
              f"{f['max_lateness_ms']:12.3f}  {f['mean_lateness_ms']:9.4f}")


if __name__ == "__main__":
    main()
