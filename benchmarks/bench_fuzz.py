"""Benchmark: the state-machine fuzzing of tests/hosts/test_fuzz_state_machine.py at scale, with
random sequences (tests/support/fuzz_model.random_calls) instead of hypothesis's, in batches of
driver processes (tests/support/fuzz_driver.py) over the four kinds of FMUs (native and Python,
FMI 2.0 and 3.0). Prints sequences, calls, calls a second and every property violation
per kind; a driver that dies or hangs is reported with its batch's seed.

    python benchmarks/bench_fuzz.py [--calls 1000000] [--batch 2000] [--seed 1]
"""
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1] / "tests"
sys.path.insert(0, str(TESTS))

from heli_cosim.blocks.native import ensure_native  # noqa: E402
from heli_cosim.blocks.python_fmus import ensure_built  # noqa: E402

KINDS = {"native FMI 2.0": (2, ensure_native), "native FMI 3.0": (3, ensure_native),
         "python FMI 2.0": (2, ensure_built), "python FMI 3.0": (3, ensure_built)}


def fuzz_kind(fmi, paths, calls, batch, seed):
    done = {"sequences": 0, "calls": 0, "violations": [], "failures": []}
    while done["calls"] < calls:
        command = [sys.executable, str(TESTS / "support" / "fuzz_driver.py"), "--random",
                   str(batch), "--seed", str(seed), "--fmi", str(fmi), *map(str, paths)]
        try:
            run = subprocess.run(command, capture_output=True, text=True, timeout=600,
                                 cwd=TESTS)
        except subprocess.TimeoutExpired:
            done["failures"].append(f"seed {seed}: hung")
            seed += 1
            continue
        if run.returncode != 0:
            done["failures"].append(f"seed {seed}: exit {run.returncode}, "
                                    f"{run.stdout.split()[-2:]}")
        else:
            result = json.loads(run.stdout.splitlines()[-1])
            done["sequences"] += result["sequences"]
            done["calls"] += result["calls"]
            done["violations"] += result["violations"]
        seed += 1
    return done


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=1_000_000, help="calls in all (all kinds)")
    p.add_argument("--batch", type=int, default=2000, help="sequences a driver process")
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    print(f"{'FMUs':16} {'sequences':>10} {'calls':>10} {'calls/s':>9} {'violations':>10} "
          f"{'crashes':>8}")
    for i, (kind, (fmi, make)) in enumerate(KINDS.items()):
        paths = list(make(fmi_version=fmi).values())
        began = time.perf_counter()
        done = fuzz_kind(fmi, paths, args.calls // len(KINDS), args.batch,
                         args.seed + 100000 * i)
        seconds = time.perf_counter() - began
        print(f"{kind:16} {done['sequences']:>10} {done['calls']:>10} "
              f"{done['calls'] / seconds:>9.0f} {len(done['violations']):>10} "
              f"{len(done['failures']):>8}", flush=True)
        for v in done["violations"][:5]:
            print("   ", json.dumps(v))
        for f in done["failures"][:5]:
            print("   ", f)


if __name__ == "__main__":
    main()
