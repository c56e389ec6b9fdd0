"""Benchmark: the 200 s square mission through the four FMUs against a monolithic loop of
the same model classes without FMI, side by side in one run: our master (compiled and
Python loop; the native C plant; the four native FMUs), the whole `heli-cosim run` process, fmpy's
simulate_ssp and Ecos on the exported archive. Prints a table; asserts nothing.

    python benchmarks/bench_cosim.py [--repeat N]
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from support.chost import ecos_binary  # noqa: E402
from heli_cosim.blocks import python_fmus as build
from heli_cosim.cli import main as cli  # noqa: E402
from heli_cosim.fmus.attitude_ctrl.model import AttitudeControllerModel
from heli_cosim.fmus.plant.model import HelicopterPlantModel
from heli_cosim.fmus.position_ctrl.model import PositionControllerModel
from heli_cosim.fmus.reference.model import MissionReferenceModel
from heli_cosim.master.master import Master
from heli_cosim.blocks.native import ensure_native
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.helicopter.structure import read_loop

STOP, STEP = 200.0, 0.01
ATTITUDE_INPUTS = ("elevation", "pitch", "elevation_ref", "elevation_ref_dot", "pitch_ref",
                   "pitch_ref_dot")


def monolithic():
    """The same loop and step semantics, calling the model classes directly."""
    plant, pos, att, ref = (HelicopterPlantModel(), PositionControllerModel(),
                            AttitudeControllerModel(), MissionReferenceModel(mission=1))
    rows = []
    n = int(round(STOP / STEP))
    for k in range(n + 1):
        t = k * STEP
        pos.travel, pos.travel_ref, pos.travel_ref_dot = (plant.travel, ref.travel_ref,
                                                          ref.travel_ref_dot)
        for name, value in zip(ATTITUDE_INPUTS, (plant.elevation, plant.pitch, ref.elevation_ref,
                                                 ref.elevation_ref_dot, pos.pitch_ref,
                                                 pos.pitch_ref_dot)):
            att.set_input(name, value)
        plant.Vf, plant.Vb = att.Vf, att.Vb
        rows.append((t, plant.elevation, plant.travel, plant.pitch, att.Vf))
        if k < n:
            for block in (ref, pos, att, plant):
                block.step(t, STEP)
    return rows


def cosimulation(fmus, compiled=True):
    system = read_loop(fmus=fmus)
    system.set_parameter("reference", "mission", 1)
    master = Master(system, STEP, compiled=compiled)
    result = master.run(STOP, [MemoryRecorder()])
    assert result.completed, result.error
    return master.timing


def whole_process(folder, *options):
    """`heli-cosim run --mission square [options]`, process start to exit (results.csv,
    summary.json and the figure written); the master's own time from its summary.json."""
    a = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", "run", "--mission", "square",
                           "--out", str(folder), *options], capture_output=True, text=True)
    seconds = time.perf_counter() - a
    if done.returncode != 0:
        raise SystemExit(f"heli-cosim run failed: {done.stderr.strip()}")
    return seconds, json.loads((Path(folder) / "summary.json").read_text())


def fmpy_ssp(archive):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv
    parameters = read_ssv(str(archive), resource="resources/parameters.ssv")
    a = time.perf_counter()
    simulate_ssp(str(archive), stop_time=STOP, step_size=STEP, parameter_set=parameters)
    return time.perf_counter() - a


def ecos(binary, archive, folder):
    """Ecos on the archive, without CSV output, serial; the whole process."""
    a = time.perf_counter()
    done = subprocess.run([str(binary), "simulate", "--path", str(archive), "--stopTime",
                           str(STOP), "--stepSize", str(STEP), "--noCsv", "--noParallel"],
                          cwd=folder, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"ecos failed ({done.returncode}): {done.stderr.strip()[-300:]}")
    return time.perf_counter() - a


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    fmus = build.ensure_built()
    native = ensure_native()
    with_native = dict(fmus, plant=native["plant"])
    figures = {name: [] for name in ("monolithic", "master", "python loop", "native plant",
                                     "native", "process", "fmpy simulate_ssp", "ecos")}
    timings, process_master = [], []
    with tempfile.TemporaryDirectory() as tmp:
        binary, no_ecos = ecos_binary(tmp)
        archive = Path(tmp) / "heli.ssp"
        if cli.main(["export-ssp", str(archive), "--mission", "square"]) != 0:
            raise SystemExit("export-ssp failed")
        for _ in range(args.repeat):
            a = time.perf_counter()
            monolithic()
            figures["monolithic"].append(time.perf_counter() - a)
            timings.append(cosimulation(fmus))
            figures["master"].append(timings[-1]["total"])
            figures["python loop"].append(cosimulation(fmus, compiled=False)["total"])
            figures["native plant"].append(cosimulation(with_native)["total"])
            figures["native"].append(cosimulation(native)["total"])
            seconds, summary = whole_process(Path(tmp) / "run")
            figures["process"].append(seconds)
            process_master.append(summary["wall_time_s"])
            figures["fmpy simulate_ssp"].append(fmpy_ssp(archive))
            if binary:
                figures["ecos"].append(ecos(binary, archive, tmp))
    steps = int(round(STOP / STEP))
    median = {k: statistics.median(v) for k, v in figures.items() if v}
    m = median["monolithic"]
    print(f"square mission, {STOP:g} s at {STEP * 1000:g} ms = {steps} steps, median of "
          f"{args.repeat}, side by side in one run")
    rows = [
        ("monolithic loop of the model classes", "monolithic"),
        ("our master, four Python FMUs (compiled loop)", "master"),
        ("our master, four Python FMUs (Python loop)", "python loop"),
        ("our master, native C plant", "native plant"),
        ("our master, four native C FMUs", "native"),
        ("heli-cosim run --mission square, whole process", "process"),
        ("fmpy simulate_ssp on the exported archive", "fmpy simulate_ssp"),
        ("Ecos --noCsv --noParallel on the archive, whole process", "ecos"),
    ]
    print("| what | time [s] | / monolithic |")
    print("|---|---|---|")
    for label, key in rows:
        if key in median:
            print(f"| {label} | {median[key]:.3f} | {median[key] / m:.2f} |")
        else:
            print(f"| {label} | skipped: {no_ecos} | |")
    print(f"master in the process (summary.json wall_time_s): "
          f"{statistics.median(process_master):.3f} s")
    t = min(timings, key=lambda x: x["total"])
    other = t["total"] - t["doStep"] - t["get/set"] - t["recording"]
    print("where the master's time goes (fastest run, compiled loop, memory recorder):")
    for key, value in (("doStep", t["doStep"]), ("get/set", t["get/set"]),
                       ("recording", t["recording"]), ("set-up and bookkeeping", other)):
        print(f"  {key:24s} {value:7.3f} s  {100 * value / t['total']:5.1f} %")


if __name__ == "__main__":
    main()
