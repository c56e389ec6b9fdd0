"""Benchmark: the 200 s square mission (20 000 steps of 10 ms) with the four native C FMUs
against the four Python FMUs, in our master (its compiled loop, every output recorded in
memory) and in the plain C host (tests/harness/host.c, two columns written to CSV), the
median of N runs each; the whole `heli-cosim run [--native]` process once. Prints a
table; asserts nothing.

    python benchmarks/bench_native.py [--repeat N]
"""
import argparse
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from bench_cosim import whole_process  # noqa: E402
from bench_hosts import c_host_run  # noqa: E402
from support.chost import build_host, clean_environment  # noqa: E402
from heli_cosim.cli.main import make_system  # noqa: E402
from heli_cosim.master.master import Master  # noqa: E402
from heli_cosim.output.recorders import MemoryRecorder  # noqa: E402

STOP = 200.0


def master_loop(system):
    """Seconds of the master's run (FMUs loaded and initialised before)."""
    master = Master(system)
    result = master.run(STOP, [MemoryRecorder()])
    assert result.completed, result.error
    return master.timing["total"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    systems = {"Python FMUs": make_system("square"),
               "native FMUs": make_system("square", native=True)}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        host = build_host(tmp)
        rows = {}
        for i, (label, system) in enumerate(systems.items()):
            master = [master_loop(system) for _ in range(args.repeat)]
            c_host = [c_host_run(host, system, tmp / f"{i}-{k}", clean_environment())["loop_s"]
                      for k in range(args.repeat)]
            native = ["--native"] if label == "native FMUs" else []
            process, _ = whole_process(tmp / f"run-{i}", *native)
            rows[label] = (statistics.median(master), statistics.median(c_host), process)
    print(f"200 s square mission, seconds (median of {args.repeat}; the whole process once)")
    print(f"  {'':12s} {'our master':>11s} {'C host':>8s} {'heli-cosim run':>15s}")
    for label, (master, c_host, process) in rows.items():
        print(f"  {label:12s} {master:11.3f} {c_host:8.3f} {process:15.2f}")
    python, native = rows["Python FMUs"], rows["native FMUs"]
    print(f"  native faster by: master x{python[0] / native[0]:.1f}, C host "
          f"x{python[1] / native[1]:.1f}")


if __name__ == "__main__":
    main()
