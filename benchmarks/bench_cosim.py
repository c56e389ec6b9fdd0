"""Benchmark: the 200 s square mission through the four FMUs against a monolithic loop of
the same model classes without FMI, and with the native C plant in place of the Python
one. Prints figures; asserts nothing.

    python benchmarks/bench_cosim.py [--repeat N]
"""
import argparse
import statistics
import time

from heli_cosim import build
from heli_cosim.fmus.attitude_ctrl.model import AttitudeControllerModel
from heli_cosim.fmus.plant.model import HelicopterPlantModel
from heli_cosim.fmus.position_ctrl.model import PositionControllerModel
from heli_cosim.fmus.reference.model import MissionReferenceModel
from heli_cosim.master import Master
from heli_cosim.native import ensure_native_plant
from heli_cosim.recorders import MemoryRecorder
from heli_cosim.system import read_system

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


def cosimulation(fmus):
    system = read_system(fmus=fmus)
    system.set_parameter("reference", "mission", 1)
    master = Master(system, STEP)
    result = master.run(STOP, [MemoryRecorder()])
    assert result.completed, result.error
    return master.timing


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    fmus = build.ensure_built()
    with_native = dict(fmus, plant=ensure_native_plant())
    mono, cosim, native, timings = [], [], [], []
    for _ in range(args.repeat):
        a = time.perf_counter()
        monolithic()
        mono.append(time.perf_counter() - a)
        timings.append(cosimulation(fmus))
        cosim.append(timings[-1]["total"])
        native.append(cosimulation(with_native)["total"])
    steps = int(round(STOP / STEP))
    m, c = statistics.median(mono), statistics.median(cosim)
    print(f"square mission, {STOP:g} s at {STEP * 1000:g} ms = {steps} steps, "
          f"median of {args.repeat}")
    print(f"  monolithic (model classes): {m:.3f} s  ({steps / m:,.0f} steps/s)")
    print(f"  co-simulation (4 FMUs):     {c:.3f} s  ({steps / c:,.0f} steps/s)")
    print(f"  ratio co-simulation / monolithic: {c / m:.2f}")
    nat = statistics.median(native)
    print(f"  co-simulation, native C plant: {nat:.3f} s  ({steps / nat:,.0f} steps/s), "
          f"{100 * (1 - nat / c):.0f} % less than with the Python plant")
    t = min(timings, key=lambda x: x["total"])
    other = t["total"] - t["doStep"] - t["get/set"] - t["recording"]
    print("  where the co-simulation's time goes (fastest run):")
    for key, value in (("doStep", t["doStep"]), ("get/set", t["get/set"]),
                       ("recording", t["recording"]), ("set-up and bookkeeping", other)):
        print(f"    {key:24s} {value:7.3f} s  {100 * value / t['total']:5.1f} %")


if __name__ == "__main__":
    main()
