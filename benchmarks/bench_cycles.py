"""Benchmark: does memory grow per instance? N cycles of instantiate, set up, initialise,
one doStep and free of each of the four FMUs in one process, and the process's resident
memory (RSS) after cycle 1, 10, 100, 1000, ... and its growth after cycle 1. Prints
figures; asserts nothing.

Each way of loading runs in a process of its own (this script again), so that one does
not inherit another's memory:

* component       our Component (component.initialised): the FMU unpacked once, shared
* fmpy            fmpy's FMU2Slave on one folder per FMU, unpacked once
* fmpy-extract    fmpy's FMU2Slave, each cycle on a new unpacked copy (a new path), as
                  with fmpy.extract per instance
* simulate        fmpy.simulate_fmu on the unpacked folder, stop time one step
* simulate-fmu    fmpy.simulate_fmu on the .fmu file (it unpacks a new copy each call)
* c-host          the C host (tests/harness/threads.c, pattern "cycles"): libraries
                  loaded once, no Python in the host
* c-host-reload   the same, each cycle also dlopen and dlclose every FMU library

    python benchmarks/bench_cycles.py [--cycles N] [--ways component,fmpy,...]
                                      [--no-launcher] [--tracemalloc]

--no-launcher loads FMUs built with pythonfmu's own binary (fmus/common/launcher left
out), to tell the launcher's share from pythonfmu's. --tracemalloc also prints where
Python's own allocations grew between cycle 1 and the last, innermost frame first (it
slows the cycles down many times). A cycle that fails ends that way's figures there.
"""
import argparse
import gc
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave

from heli_cosim.blocks import python_fmus as build
from heli_cosim.fmi.model_description import load_model_description
from heli_cosim.fmi.instances import initialised
from heli_cosim.fmi.unpack import unpacked

STEP = 0.01
WAYS = ("component", "fmpy", "fmpy-extract", "simulate", "simulate-fmu", "c-host",
        "c-host-reload")
C_HOST_PATTERNS = {"c-host": "cycles", "c-host-reload": "reload-cycles"}


def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def cycle_component(fmus):
    for block, path in fmus.items():
        with initialised(block, path, stop_time=1.0) as c:
            c.do_step(0.0, STEP)


def _fmpy_cycle(block, md, folder):
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder, instanceName=block,
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=1.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, STEP)
    fmu.terminate()
    fmu.freeInstance()


def cycler(way, fmus):
    """The function running one cycle of the four FMUs the given way."""
    mds = {block: load_model_description(path) for block, path in fmus.items()}
    if way == "component":
        return lambda: cycle_component(fmus)
    if way == "fmpy":
        folders = {block: str(unpacked(path)) for block, path in fmus.items()}
        return lambda: [_fmpy_cycle(b, mds[b], folders[b]) for b in fmus]
    if way == "fmpy-extract":
        def cycle():
            for block, path in fmus.items():
                folder = fmpy.extract(str(path))
                _fmpy_cycle(block, mds[block], folder)
                shutil.rmtree(folder, ignore_errors=True)
        return cycle
    if way in ("simulate", "simulate-fmu"):
        sources = {block: str(unpacked(path) if way == "simulate" else path)
                   for block, path in fmus.items()}
        return lambda: [fmpy.simulate_fmu(sources[b], validate=False, stop_time=STEP,
                                          step_size=STEP, output_interval=STEP,
                                          model_description=mds[b]) for b in fmus]
    raise SystemExit(f"bench_cycles: unknown way '{way}'; known: {', '.join(WAYS)}")


def fmus_to_load(launcher, folder):
    """Ours from the cache, or built with pythonfmu's own binary (no launcher) into folder."""
    if launcher:
        return build.ensure_built()
    return {block: build.build_fmu(block, folder, launcher=False) for block in build.BLOCKS}


def report(way, figures, ms_per_cycle, failed=""):
    """One line: RSS after the marked cycles [(cycle, MB)], the growth after cycle 1."""
    done, growth = figures[-1][0], figures[-1][1] - figures[0][1]
    cells = "  ".join(f"{k}: {mb:6.1f}" for k, mb in figures)
    print(f"{way:13s} RSS [MB] after cycle {cells}   growth after cycle 1: {growth:+.1f} MB "
          f"({1e3 * growth / max(done - 1, 1):.1f} kB/cycle), {ms_per_cycle:.0f} ms/cycle"
          f"{failed}", flush=True)


def measure(way, cycles, trace, fmus):
    """Run in this process; print one line of figures."""
    cycle = cycler(way, fmus)
    marks = {1, cycles} | {10 ** k for k in range(1, 7) if 10 ** k < cycles}
    if trace:
        tracemalloc.start(25)
    figures, first, failed, began = [], None, "", time.perf_counter()
    for k in range(1, cycles + 1):
        try:
            cycle()
        except Exception as error:
            failed = f"; FAILED in cycle {k}: {' '.join(str(error).split())}"
            figures.append((k - 1, rss_mb()))
            break
        if k == 1 and trace:
            gc.collect()                 # what cycles of objects hold is not growth
            first = tracemalloc.take_snapshot()
        if k in marks:
            figures.append((k, rss_mb()))
    report(way, figures, 1e3 * (time.perf_counter() - began) / max(figures[-1][0], 1), failed)
    if trace and first is not None:
        gc.collect()
        stats = tracemalloc.take_snapshot().compare_to(first, "traceback")
        grown = sum(s.size_diff for s in stats)
        print(f"  Python allocations (tracemalloc) grew {grown / 2**10:+.0f} kB; the largest:")
        for s in stats[:6]:
            where = " <- ".join(f"{f.filename.split('/')[-1]}:{f.lineno}"
                                for f in reversed(list(s.traceback)[-3:]))
            print(f"    {s.size_diff / 2**10:+8.1f} kB {s.count_diff:+6d} blocks  {where}")


def measure_c_host(way, cycles, fmus, folder):
    """The threads host's cycles: it prints "rss CYCLE KB" lines itself."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from support.chost import build_threads_host, clean_environment, fmu_argument
    host = build_threads_host(folder)
    arguments = [fmu_argument(path, Path(folder) / block) for block, path in fmus.items()]
    began = time.perf_counter()
    done = subprocess.run([str(host), C_HOST_PATTERNS[way], str(cycles), *arguments],
                          capture_output=True, text=True, env=clean_environment())
    figures = [(int(k), int(kb) / 1024) for _, k, kb in
               (line.split() for line in done.stdout.splitlines() if line.startswith("rss"))]
    if done.returncode != 0 or not figures:
        print(f"{way:13s} FAILED (exit {done.returncode}): {done.stderr.strip()[-300:]}")
        return
    report(way, figures, 1e3 * (time.perf_counter() - began) / cycles)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cycles", type=int, default=1000)
    p.add_argument("--ways", default=",".join(WAYS),
                   help="comma-separated, of: " + ", ".join(WAYS))
    p.add_argument("--tracemalloc", action="store_true")
    p.add_argument("--no-launcher", action="store_true",
                   help="the FMUs with pythonfmu's own binary, without our launcher")
    p.add_argument("--in-process", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.cycles < 1:
        p.error(f"--cycles must be at least 1, got {args.cycles}")
    ways = args.ways.split(",")
    unknown = [w for w in ways if w not in WAYS]
    if unknown:
        p.error(f"unknown way '{unknown[0]}'; known: {', '.join(WAYS)}")
    if args.in_process:
        with tempfile.TemporaryDirectory() as folder:
            fmus = fmus_to_load(not args.no_launcher, folder)
            for way in ways:
                measure(way, args.cycles, args.tracemalloc, fmus)
        return
    build.ensure_built()        # built once, before the measured processes start
    binary = "pythonfmu's binary alone" if args.no_launcher else "our launcher"
    print(f"{args.cycles} cycles of the four FMUs (instantiate, set up, initialise, one "
          f"doStep, free), one process per way; {binary}; Python {sys.version.split()[0]}")
    for way in ways:
        if way in C_HOST_PATTERNS:
            with tempfile.TemporaryDirectory() as folder:
                fmus = fmus_to_load(not args.no_launcher, folder)
                measure_c_host(way, args.cycles, fmus, folder)
            continue
        command = [sys.executable, __file__, "--in-process", "--cycles", str(args.cycles),
                   "--ways", way]
        command += ["--tracemalloc"] * args.tracemalloc + ["--no-launcher"] * args.no_launcher
        with tempfile.TemporaryDirectory() as scratch:     # simulate_fmu's copies land here
            subprocess.run(command, check=False, env=dict(os.environ, TMPDIR=scratch))


if __name__ == "__main__":
    main()
