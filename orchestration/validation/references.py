"""Reference results: one fixed scenario per block, run through the built FMU.

Each block folder keeps ``reference.csv``, the result of its scenario, as the
Reference-FMUs do; a test re-runs the scenario on a fresh build and compares. Regenerate
after an intended change of behaviour with ``python -m heli_cosim.validation.references``.
"""
import csv
import math
import sys

from ..blocks.python_fmus import FMU_SOURCES, build_all
from ..fmi.instances import initialised

STEP = 0.01


def _plant_inputs(t):
    return {"Vf": 2.0 + 1.5 * math.sin(0.7 * t), "Vb": 1.5 + 1.0 * math.cos(0.4 * t)}


def _position_inputs(t):
    return {"travel": 0.05 * math.sin(0.3 * t), "travel_ref": 0.02 * min(t, 5.0),
            "travel_ref_dot": 0.02 if t < 5.0 else 0.0}


def _attitude_inputs(t):
    return {"elevation": 0.05 * math.sin(0.9 * t), "pitch": 0.1 * math.sin(1.3 * t),
            "elevation_ref": 0.03, "elevation_ref_dot": 0.0,
            "pitch_ref": 0.05 * math.cos(0.5 * t), "pitch_ref_dot": -0.025 * math.sin(0.5 * t)}


# block -> (stop time, record every n-th step, inputs as a function of time)
SCENARIOS = {
    "plant": (10.0, 10, _plant_inputs),
    "position_ctrl": (10.0, 10, _position_inputs),
    "attitude_ctrl": (10.0, 10, _attitude_inputs),
    "reference": (200.0, 100, lambda t: {}),
}


def drive(c, stop, inputs, outputs, every=1, step=STEP):
    """Step one initialised component to ``stop``, setting inputs(t) at each communication
    point; rows [t, outputs...] at every ``every``-th point, t = 0 included."""
    rows = []
    n = int(round(stop / step))
    for k in range(n + 1):
        t = k * step
        for name, value in inputs(t).items():
            c.set(name, value)
        if k % every == 0:
            rows.append([t, *(c.get(name) for name in outputs)])
        if k < n:
            c.do_step(t, step)
    return rows


def run_scenario(block, fmu_path):
    """Rows [time, outputs...] of the block's scenario; the header is row 0."""
    stop, every, inputs = SCENARIOS[block]
    with initialised(block, fmu_path, stop_time=stop) as c:
        outputs = c.names("output")
        return [["time", *outputs]] + drive(c, stop, inputs, outputs, every)


def reference_path(block):
    return FMU_SOURCES / block / "reference.csv"


def read_reference(block):
    with open(reference_path(block), newline="") as f:
        rows = list(csv.reader(f))
    return [rows[0]] + [[float(x) for x in row] for row in rows[1:]]


def write_references(out_dir):
    for block, path in build_all(out_dir).items():
        rows = run_scenario(block, path)
        with open(reference_path(block), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(rows[0])
            w.writerows([[repr(float(x)) for x in row] for row in rows[1:]])
        print(f"{reference_path(block)}: {len(rows) - 1} rows")


if __name__ == "__main__":
    write_references(sys.argv[1] if len(sys.argv) > 1 else "build/fmus")
