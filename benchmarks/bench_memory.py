"""Benchmark: max RSS of ``heli-cosim run --mission hover`` against simulated time, each
run a fresh process (its own rusage from wait4), to show whether memory grows with the run
length; and the cost per row of each recorder, fed the rows of a real run. Prints
figures; asserts nothing.

    python benchmarks/bench_memory.py [--stop-times 60,360,1800,3600] [--long 86400]
"""
import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from heli_cosim.output import recorders
from heli_cosim.helicopter.loop_recorder import LoopRecorder
from heli_cosim.analysis.tracking import summary


def max_rss_mb(stop_time, out):
    """Max RSS of one ``heli-cosim run`` child process, in MB, and its wall time."""
    command = [sys.executable, "-m", "heli_cosim.cli.main", "run", "--mission", "hover",
               "--stop-time", str(stop_time), "--out", str(out)]
    began = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - began
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise RuntimeError(f"run of {stop_time:g} s failed: {child.stderr.read().decode()}")
    return usage.ru_maxrss / 1024, wall                 # Linux: ru_maxrss in kB


def rows_of(path):
    """A run's rows as the master hands them to the recorders (lists of floats)."""
    with open(path) as f:
        reader = csv.reader(f)
        columns = next(reader)
        return columns, [[float(v) for v in row] for row in reader]


def cost_per_row_us(make, finish, columns, rows, repeat):
    """Mean cost per row in µs of record() alone, and with open, close and what simulate
    does with the recorder at the end of the run (finish: arrays, summary)."""
    recorder = make()
    recorder.open(columns)
    began = time.perf_counter()
    for _ in range(repeat):
        for row in rows:
            recorder.record(row)
    recorded = time.perf_counter()
    recorder.close()
    finish(recorder)
    n = repeat * len(rows)
    return 1e6 * (recorded - began) / n, 1e6 * (time.perf_counter() - began) / n


def recorder_kinds(folder):
    """name: (make, finish) of the recorders simulate used (MemoryRecorder, then arrays and
    summary) and uses (CsvRecorder, and LoopRecorder, then its report and series)."""
    limits = (-16.55, 16.55)
    return {"MemoryRecorder, then arrays and summary": (
                recorders.MemoryRecorder, lambda r: summary(r.arrays(), "hover", limits)),
            "LoopRecorder, then report and series": (
                lambda: LoopRecorder("hover", limits),
                lambda r: (r.report(), r.series.arrays())),
            "CsvRecorder (flushed every row)": (
                lambda: recorders.CsvRecorder(folder / "bench.csv"), lambda r: None)}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--stop-times", default="60,360,1800,3600",
                   help="simulated seconds, comma-separated")
    p.add_argument("--long", type=float, help="one more, longer run (e.g. 86400 for 24 h)")
    p.add_argument("--repeat", type=int, default=20, help="passes over the rows for the "
                   "per-row cost")
    args = p.parse_args()
    stops = [float(s) for s in args.stop_times.split(",")] + ([args.long] if args.long else [])
    rss = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        print("hover mission, one process per run: simulated time, max RSS, wall time")
        for stop in stops:
            rss[stop], wall = max_rss_mb(stop, folder / f"run_{stop:g}")
            print(f"  {stop:8g} s   {rss[stop]:7.1f} MB   {wall:7.1f} s", flush=True)
        if 360.0 in rss and 3600.0 in rss:
            print(f"  max RSS 3600 s / 360 s: {rss[3600.0] / rss[360.0]:.3f}")
        shortest = min(stops)
        columns, rows = rows_of(folder / f"run_{shortest:g}" / "results.csv")
        print(f"cost per row ({len(columns)} columns, the {len(rows)} rows of the "
              f"{shortest:g} s run, {args.repeat} passes):")
        print(f"  {'':42s} record()   with the end of the run")
        for name, (make, finish) in recorder_kinds(folder).items():
            alone, total = cost_per_row_us(make, finish, columns, rows, args.repeat)
            print(f"  {name:42s} {alone:5.2f} µs   {total:5.2f} µs")


if __name__ == "__main__":
    main()
