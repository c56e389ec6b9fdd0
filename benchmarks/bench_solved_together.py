"""The plant as model exchange solved together with model-exchange FMUs of ours, on the
square mission, against the co-simulation run: the deviations and the wall time.

The reference is made of three LinearExchange FMUs (tests/support/exchange_fmus.py: the wave,
the filter's two lags), solved together with the native plant (FMI 2.0 and 3.0) in one
CVODE; beside it, the plant as model exchange integrated alone (its own CVODE, the
reference block co-simulated), so that the group's share of the deviation shows.

    python benchmarks/bench_solved_together.py [--stop-time 200]
"""
import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from support.exchange_fmus import (ME_GROUP, deviations, me_square_archive,  # noqa: E402
                                   read_results)
from heli_cosim.cli.main import main  # noqa: E402


def run(args, out):
    began = time.perf_counter()
    assert main(args + ["--out", str(out)]) == 0, args
    return read_results(out / "results.csv"), time.perf_counter() - began


def figures(name, me, cs, seconds):
    off = deviations(me, cs)
    print(f"{name}: {seconds:.0f} s wall; " + ", ".join(
        f"{column} {value:.2g}" for column, value in off.items()))


def main_bench():
    parser = argparse.ArgumentParser()
    parser.add_argument("--stop-time", default="200")
    stop = ["--stop-time", parser.parse_args().stop_time]
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        cs, seconds = run(["run", "--mission", "square", "--native"] + stop, folder / "cs")
        print(f"co-simulation (native, RK4 plant, exact reference): {seconds:.0f} s wall")
        alone, seconds = run(["run", "--mission", "square", "--native", "--implementation",
                              "plant=ModelExchange"] + stop, folder / "alone")
        alone["filter2.x"] = alone["reference.elevation_ref"]     # (the same block)
        alone["filter2.y"] = alone["reference.elevation_ref_dot"]
        figures("plant as model exchange alone", alone, cs, seconds)
        for version in (2, 3):
            sub = folder / f"fmi{version}"
            sub.mkdir()
            archive = me_square_archive(sub, version)
            me, seconds = run(["run", "--system", str(archive), "--solve-together", ME_GROUP]
                              + stop, sub / "me")
            figures(f"FMI {version}.0 plant solved together with the reference", me, cs,
                    seconds)


if __name__ == "__main__":
    main_bench()
