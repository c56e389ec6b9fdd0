"""Benchmark: an FMU in a process of its own. The 200 s square mission with the native FMUs,
the plant in process, isolated (its own Linux binary in our server) and Windows-only
under wine, side by side in one run: the master's time (FMUs loaded and initialised
before its loop; the server's start under wine is in the figure), the median of N runs,
and the ratio to the all-in-process run. Then fmpy 0.3.32's own remoting (its linux64
client, TCP to its server under wine) on the same Windows-only plant alone, beside ours
alone: fmpy's simulate_fmu, 2 s of constant voltages; a second instance of fmpy's in one
process (its lock file) is tried with a time limit. Prints a table; asserts nothing.

    python benchmarks/bench_vendor.py [--repeat N]
"""
import argparse
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
import zipfile
from pathlib import Path

from heli_cosim.blocks.native import build_native
from heli_cosim.cli.main import make_system
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import System

STOP = 200.0


def windows_only(fmu, out):
    with zipfile.ZipFile(fmu) as z, zipfile.ZipFile(out, "w") as o:
        for name in z.namelist():
            if name.startswith("binaries/win64/") or not name.startswith(("binaries/",
                                                                          "sources/")):
                o.writestr(name, z.read(name))
    return out


def master_time(plant, isolated=False, stop=STOP):
    system = make_system("square", native=True, replaces=[f"plant={plant}"])
    if isolated:
        system.isolated = {"plant"}
    master = Master(system)
    result = master.run(stop, [MemoryRecorder()])
    assert result.completed, result.error
    return master.timing["total"]


FMPY_RUN = textwrap.dedent("""
    import sys, time
    from fmpy import simulate_fmu
    began = time.perf_counter()
    for _ in range(int(sys.argv[2])):
        simulate_fmu(sys.argv[1], stop_time=2.0, output_interval=0.01, step_size=0.01,
                     start_values={"Vf": 6.0, "Vb": 6.0})
    print(time.perf_counter() - began)
""")


def fmpy_remoting(win, folder, instances):
    """Seconds of fmpy's simulate_fmu on its remoted copy, ``instances`` runs in one
    process; None if it did not finish within 60 s."""
    from fmpy.util import add_remoting
    remoted = folder / "remoted.fmu"
    remoted.write_bytes(win.read_bytes())
    add_remoting(str(remoted), "linux64", "win64")
    import os
    from heli_cosim.building.out_of_process import wine
    env = dict(os.environ)                  # (its client starts "wine64" from the PATH)
    env["PATH"] = f"{Path(wine()).parent}{os.pathsep}{env.get('PATH', '')}"
    import signal
    run = subprocess.Popen([sys.executable, "-c", FMPY_RUN, str(remoted), str(instances)],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                           env=env, start_new_session=True)
    try:
        out, _ = run.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        out = None
    finally:                         # (its server under wine too, which holds the lock)
        try:
            os.killpg(run.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        run.wait()
    return float(out.split()[-1]) if out and run.returncode == 0 else None


def ours_alone(win):
    began = time.perf_counter()
    system = System({"plant": win}, [], {"plant": {"Vf": 6.0, "Vb": 6.0}})
    result = Master(system).run(2.0, [MemoryRecorder()])
    assert result.completed, result.error
    return time.perf_counter() - began


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        full = build_native("plant", tmp, platforms=["x86_64-linux", "x86_64-windows"])
        win = windows_only(full, tmp / "PlantWin.fmu")
        cases = {"all in process": (full, False), "plant isolated": (full, True),
                 "plant under wine": (win, False)}
        for plant, isolated in cases.values():
            master_time(plant, isolated, stop=1.0)        # (caches, wine's prefix: warm)
        times = {label: [] for label in cases}
        for _ in range(args.repeat):                      # side by side, pair by pair
            for label, (plant, isolated) in cases.items():
                times[label].append(master_time(plant, isolated))
        base = statistics.median(times["all in process"])
        print(f"200 s square mission, native FMUs, master time (median of {args.repeat}):")
        for label, values in times.items():
            m = statistics.median(values)
            print(f"  {label:18s} {m:7.3f} s   x{m / base:5.2f}   "
                  f"({(m - base) / (STOP / 0.01) * 1e6:5.1f} us a step more)")
        print("the Windows-only plant alone, 2 s, whole call (load, start, run):")
        print(f"  ours under wine       {ours_alone(win):7.3f} s")
        one = fmpy_remoting(win, tmp, 1)
        print(f"  fmpy's remoting       {'failed' if one is None else f'{one:7.3f} s'}")
        two = fmpy_remoting(win, tmp, 2)
        print(f"  fmpy's, 2 instances   {'hung (60 s limit)' if two is None else f'{two:7.3f} s'}")


if __name__ == "__main__":
    main()
