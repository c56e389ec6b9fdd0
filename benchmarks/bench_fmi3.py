"""Benchmark: what one FMI 3.0 call costs next to FMI 2.0, through fmpy in this Python
process (the master's host), and the 200 s square mission with FMI 3.0 components in it.
Prints figures; asserts nothing.

Per call (µs, mean of N calls): doStep through fmpy's FMU2Slave/FMU3Slave and through the
master's Component (for FMI 3.0 on out-arguments made once), a get of one
Real/Float64 output through fmpy's getReal/getFloat64, and through the master's batched
reader (``values.reader``: the FMU's own C function on arrays made once). Pairs with the
same model: the plant built by our build step for FMI 2.0 (pythonfmu 0.7 + our launcher's
fast path, and pythonfmu's binary alone) and for FMI 3.0 (pythonfmu3 + our FMI 3.0
launcher and the same fast path, ``build --fmi-version 3``), and by pythonfmu3 alone; for C, our
native FMI 2.0 plant and the hand-written FMI 3.0 reference (different models: the get is
comparable, doStep is each model's own cost).

    python benchmarks/bench_fmi3.py [--calls N] [--repeat R]

Each figure is the least of R repetitions (the machine is shared: the least is the one
least disturbed).
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from support.fmi3_fmus import build_c_reference, build_pythonfmu3_plant  # noqa: E402
from heli_cosim.blocks import python_fmus as build  # noqa: E402
from heli_cosim.fmi.instances import initialised  # noqa: E402
from heli_cosim.master.master import Master  # noqa: E402
from heli_cosim.blocks.native import ensure_native, ensure_native_plant  # noqa: E402
from heli_cosim.output.recorders import MemoryRecorder  # noqa: E402
from heli_cosim.helicopter.runner import make_system  # noqa: E402


def per_call(path, block, output, calls):
    """(fmpy doStep, Component.do_step, fmpy get, batched reader get), µs per call."""
    with initialised(block, path) as c:
        fmu, vr = c.instance, [c.variable(output).valueReference]
        get = fmu.getFloat64 if c.standard.version == 3 else fmu.getReal
        read = c.reader([output])
        clock = time.perf_counter
        a = clock()
        for k in range(calls):
            fmu.doStep(k * 0.01, 0.01)
        b = clock()
        for k in range(calls, 2 * calls):
            c.do_step(k * 0.01, 0.01)
        d = clock()
        for _ in range(calls):
            get(vr)
        e = clock()
        for _ in range(calls):
            read()
        f = clock()
    return [1e6 * x / calls for x in (b - a, d - b, e - d, f - e)]


def mission(replaces, compiled=True, stop=200.0):
    master = Master(make_system("square", replaces=replaces), compiled=compiled)
    result = master.run(stop, [MemoryRecorder()])
    assert result.completed, result.error
    return master.loop_used, master.timing


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--calls", type=int, default=20000)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    fmus = build.ensure_built()
    fmus3 = build.ensure_built(fmi_version=3)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        c3 = build_c_reference(tmp)
        plant3 = build_pythonfmu3_plant(tmp / "plant3")
        plain2 = build.build_fmu("plant", tmp / "plain", launcher=False)
        rows = [
            ("plant, FMI 2.0, launcher (ours)", fmus["plant"], "plant", "elevation"),
            ("plant, FMI 2.0, pythonfmu binary", plain2, "plant", "elevation"),
            ("plant, FMI 3.0, launcher (ours)", fmus3["plant"], "plant", "elevation"),
            ("plant, FMI 3.0, pythonfmu3 binary", plant3, "plant", "elevation"),
            ("native C plant, FMI 2.0", ensure_native_plant(), "plant", "elevation"),
            ("native C plant, FMI 3.0", ensure_native(["plant"], fmi_version=3)["plant"],
             "plant", "elevation"),
            ("C reference, FMI 3.0", c3, "reference", "travel_ref"),
        ]
        print(f"one call through fmpy in this process, µs (mean of {args.calls}, least of "
              f"{args.repeat})")
        print(f"  {'FMU':36s} {'fmpy doStep':>11s} {'master doStep':>13s} {'fmpy get':>9s} "
              f"{'reader get':>11s}")
        for label, path, block, output in rows:
            runs = [per_call(path, block, output, args.calls) for _ in range(args.repeat)]
            step, ours, get, read = (min(column) for column in zip(*runs))
            print(f"  {label:36s} {step:11.2f} {ours:13.2f} {get:9.2f} {read:11.2f}")
        print(f"200 s square mission, s (loop; doStep / get-set / total; least of "
              f"{args.repeat})")
        for label, replaces, compiled in [
                ("all FMI 2.0", [], True),
                ("all FMI 3.0 (ours)", [f"{b}={p}" for b, p in fmus3.items()], True),
                ("all native FMI 3.0", [f"{b}={p}" for b, p in
                                        ensure_native(fmi_version=3).items()], True),
                ("C FMI 3.0 reference", [f"reference={c3}"], True),
                ("all FMI 2.0, Python loop", [], False),
                ("C FMI 3.0 reference, Python loop", [f"reference={c3}"], False),
                ("pythonfmu3 FMI 3.0 plant (loop)", [f"plant={plant3}"], True)]:
            runs = [mission(replaces, compiled) for _ in range(args.repeat)]
            loop, t = min(runs, key=lambda run: run[1]["total"])
            print(f"  {label:36s} {loop:8s} {t['doStep']:6.3f} / {t['get/set']:6.3f} / "
                  f"{t['total']:6.3f}")


if __name__ == "__main__":
    main()
