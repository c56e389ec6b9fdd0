"""Benchmark: how soon the command line answers. Whole-process times, side by side in one
run (the cases interleaved, so that the machine's load falls on all of them alike), median
of N: the monolithic loop of the model classes (bench_cosim.monolithic, in this process
and as a process of its own), `heli-cosim run --native --mission square`, `run --mission
square`, `run --mission square --stop-time 0.01`, and the import of heli_cosim.cli.main.

A run's time is its process's, start to exit, with its output going to files (so that
nothing waits for a pipe to close); "figure ready" is the time until responses.png is
in place (it is moved there whole). Each case waits for the figure of the one before, so
that no two overlap. Prints a table; asserts nothing.

    python benchmarks/bench_startup.py [--repeat N]
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))



def monolithic_script():
    """bench_cosim.monolithic as a script of its own: the model classes' imports, the
    loop, nothing else."""
    import inspect
    import bench_cosim
    return "\n".join([
        "from heli_cosim.fmus.attitude_ctrl.model import AttitudeControllerModel",
        "from heli_cosim.fmus.plant.model import HelicopterPlantModel",
        "from heli_cosim.fmus.position_ctrl.model import PositionControllerModel",
        "from heli_cosim.fmus.reference.model import MissionReferenceModel",
        f"STOP, STEP = {bench_cosim.STOP!r}, {bench_cosim.STEP!r}",
        f"ATTITUDE_INPUTS = {bench_cosim.ATTITUDE_INPUTS!r}",
        inspect.getsource(bench_cosim.monolithic), "monolithic()"])


def process(argv, folder, figure=None, env=None, timeout=120):
    """Seconds from start to exit of ``argv`` (output to files in ``folder``), and the
    seconds until ``figure`` exists (None without one)."""
    if figure is not None and figure.exists():
        figure.unlink()
    with open(folder / "stdout.txt", "w") as out, open(folder / "stderr.txt", "w") as err:
        a = time.perf_counter()
        done = subprocess.run(argv, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=env)
        exited = time.perf_counter() - a
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(argv)} failed: {(folder / 'stderr.txt').read_text()}")
        ready = None
        if figure is not None:
            while not figure.exists():
                if time.perf_counter() - a > timeout:
                    raise SystemExit(f"{figure}: not drawn within {timeout} s")
                time.sleep(0.002)
            ready = time.perf_counter() - a
    return exited, ready


def monolithic_loop():
    """The monolithic loop of bench_cosim, in this process (seconds)."""
    import bench_cosim
    a = time.perf_counter()
    bench_cosim.monolithic()
    return time.perf_counter() - a


def environments(tmp):
    """name -> environment of the processes timed: as this one is and, where it keeps
    Python from writing bytecode (PYTHONDONTWRITEBYTECODE: every module of ours, and of
    the Python FMUs, compiled at every start), also with bytecode cached, as an ordinary
    install has it (in a folder of the benchmark's own, PYTHONPYCACHEPREFIX)."""
    here = dict(os.environ)
    if not here.get("PYTHONDONTWRITEBYTECODE"):
        return {"bytecode cached": here}
    cached = {k: v for k, v in here.items() if k != "PYTHONDONTWRITEBYTECODE"}
    cached["PYTHONPYCACHEPREFIX"] = str(tmp / "pycache")
    return {"PYTHONDONTWRITEBYTECODE=1 (as here)": here, "bytecode cached": cached}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    py = sys.executable
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        out = tmp / "run"
        figure = out / "responses.png"
        run = [py, "-m", "heli_cosim.cli.main", "run", "--mission", "square", "--out", str(out)]
        cases = {
            "monolithic loop (in this process)": None,
            "monolithic loop, whole process": ([py, "-c", monolithic_script()], False),
            "run --native --mission square": (run + ["--native"], True),
            "run --mission square": (run, True),
            "run --mission square --stop-time 0.01": (run + ["--stop-time", "0.01"], True),
            "python -c 'import heli_cosim.cli.main'": ([py, "-c", "import heli_cosim.cli.main"],
                                                       False),
            "python -c pass": ([py, "-c", "pass"], False),
        }
        envs = environments(tmp)
        for env in envs.values():      # the FMUs built, the caches (and bytecode) warm first
            process(run + ["--native", "--stop-time", "0.01"], tmp, figure, env)
            process(run + ["--stop-time", "0.01"], tmp, figure, env)
        keys = [(e, name) for e in envs for name in cases]
        exited = {key: [] for key in keys}
        ready = {key: [] for key in keys}
        for _ in range(args.repeat):
            for e, name in keys:
                case = cases[name]
                if case is None:
                    exited[e, name].append(monolithic_loop())
                    continue
                argv, drawn = case
                seconds, until = process(argv, tmp, figure if drawn else None, envs[e])
                exited[e, name].append(seconds)
                if until is not None:
                    ready[e, name].append(until)
    print(f"whole-process times [s], median of {args.repeat}, side by side in one run "
          f"(the 200 s square mission at 10 ms steps unless a stop time is given); "
          f"a run answers when results.csv and summary.json are written")
    for e in envs:
        m = statistics.median(exited[e, "monolithic loop (in this process)"])
        print(f"\n{e}:")
        print("| what | answers after [s] | / monolithic loop | figure ready after [s] |")
        print("|---|---|---|---|")
        for name in cases:
            seconds = statistics.median(exited[e, name])
            until = f"{statistics.median(ready[e, name]):.3f}" if ready[e, name] else ""
            print(f"| {name} | {seconds:.3f} | {seconds / m:.2f} | {until} |")


if __name__ == "__main__":
    main()
