"""One run of a campaign on a worker: the settings every run shares, a case (one run's own
parameters), the figures of a finished run, and the evaluator that keeps one process's
FMU instances between runs. The Dask side is ``cluster``; what the runs mean is
``montecarlo``, ``sweep`` and ``steps``.
"""
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.tracking import DEG, LOOP_COLUMNS, MISSIONS, errors, summary
from ..analysis.verdict import PAPER_ENVELOPE
from ..blocks.python_fmus import facade_class
from ..output.recorders import MemoryRecorder
from ..running.run import master_of
from ..running.setup import Setup
from ..helicopter.runner import voltage_limits
from ..helicopter.spec import FlightSpec
from ..helicopter.structure import read_loop

TRAJECTORY_EVERY = 10             # travel trajectory kept every 10th point for the envelope


def default_of(block, name):
    """A block's default parameter value, from its model's Parameters."""
    return getattr(facade_class(block).model_class.Parameters, name)


@dataclass(frozen=True)
class Runs:
    """What every run of a campaign shares, shipped to the workers as it is: the spec of
    the run (its mission, stop time and step resolved), the set-up of the system it made
    (running.setup.Setup: the values set, isolated components, own steps, interfaces,
    ticks), and the campaign's own: reuse the instances between runs, seconds of wall
    time a run may take (isolation)."""
    spec: FlightSpec = FlightSpec(mission="square", stop_time=200.0, step_size=0.01)
    setup: Setup = Setup()
    reuse_instances: bool = True
    run_timeout: float = 600.0

    @classmethod
    def of(cls, mission, stop_time, step_size=0.01, parameters=None, isolated=(),
           reuse_instances=True, run_timeout=600.0, **keys):
        """The Runs of a mission flown over a system's values set (``parameters``:
        component -> {variable: value}), ``isolated`` components and the spec's ``keys``,
        nothing else set up (a test's, a benchmark's)."""
        from ..running.kinds import Frozen
        setup = Setup(Frozen({c: Frozen(v) for c, v in (parameters or {}).items()}),
                      tuple(isolated))
        return cls(FlightSpec.of(keys, mission=mission, stop_time=stop_time,
                                 step_size=step_size), setup, reuse_instances, run_timeout)

    @property
    def step_size(self):
        return self.spec.step_size

    @property
    def stop_time(self):
        return self.spec.stop_time


@dataclass
class Case:
    run: int
    parameters: dict                                  # component -> {variable: value}
    step_size: float = None                           # None: the settings' step

    def row(self):
        """The start of its table row: the run, its step if its own, and its parameters
        as component.variable."""
        own = {} if self.step_size is None else {"step_size": self.step_size}
        return {"run": self.run, **own, **{f"{c}.{k}": v for c, values in
                                           self.parameters.items() for k, v in values.items()}}


# -- one run's figures -----------------------------------------------------------------------

def figures(data, runs, v_limits):
    """The summary figures of one run of ``runs`` (analysis.summary, flattened), the
    signed error ranges against the paper's envelope and the time at the stops;
    degrees, seconds."""
    plant = runs.setup.parameters.get("plant", {})
    stops = {axis: (plant.get(f"{axis}_min", default_of("plant", f"{axis}_min")),
                    plant.get(f"{axis}_max", default_of("plant", f"{axis}_max")))
             for axis in ("elevation", "pitch")}
    report = summary(data, runs.spec.mission, v_limits, stops)
    out = {"verdict": report["tracking"]["verdict"],
           "lost_at_s": report["tracking"]["lost_at_s"]}
    e = errors(data)
    for axis, values in report["errors_deg"].items():
        for key in ("peak", "steady_max", "steady_rms"):
            v = values[key]
            out[f"{axis}_{key}_deg"] = math.nan if v is None else v
        out[f"{axis}_min_deg"] = float(np.min(-e[axis]))         # reference minus angle
        out[f"{axis}_max_deg"] = float(np.max(-e[axis]))
    out["within_paper_envelope"] = all(
        lo <= out[f"{a}_min_deg"] and out[f"{a}_max_deg"] <= hi
        for a, (lo, hi) in PAPER_ENVELOPE.items())
    out["saturation_time_s"] = report["saturation_time_s"]
    t = data["time"]
    h = float(t[1] - t[0]) if len(t) > 1 else runs.step_size
    for axis in ("elevation", "pitch"):
        column = data.get(f"plant.{axis}_true")
        if column is None:                       # a replacing plant without true angles
            out[f"{axis}_stop_time_s"] = math.nan
            continue
        low = plant.get(f"{axis}_min", default_of("plant", f"{axis}_min"))
        high = plant.get(f"{axis}_max", default_of("plant", f"{axis}_max"))
        out[f"{axis}_stop_time_s"] = float(np.sum((column <= low) | (column >= high)) * h)
    return out


# -- the worker side -----------------------------------------------------------------------

class Evaluator:
    """Runs cases of one campaign in one process: the FMUs written once (in ``folder``,
    else a temporary folder of its own), the instances kept and reset between runs
    (Master(keep_instances=True)); ``close()`` removes the folder."""

    def __init__(self, fmu_blobs, runs, watch=None, folder=None):
        if folder is None:
            self.folder = Path(tempfile.mkdtemp(prefix="heli_cosim_worker_"))
        else:                           # (the runner's: its parent removes it, dead or not)
            self.folder = Path(folder)
            self.folder.mkdir(parents=True, exist_ok=True)
        paths = {}
        for block, (name, blob) in fmu_blobs.items():
            path = self.folder / block / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(blob)
            paths[block] = path
        self.system = runs.setup.onto(read_loop(fmus=paths))
        if runs.spec.call_timeout:                     # (read by the proxy: out_of_process)
            os.environ["HELI_COSIM_CALL_TIMEOUT"] = repr(float(runs.spec.call_timeout))
        self.runs = runs
        self.master = master_of(self.system, runs.spec, runs.step_size,
                                keep_instances=runs.reuse_instances, watch=watch)
        self.fatal = False      # an FMU went fatal here: this process must not run it again
        self.progress = None    # master.run's progress(k, n), the runner's simulated time

    def close(self):
        self.master.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def __call__(self, case):
        s = self.runs
        params = {c: dict(v) for c, v in s.setup.parameters.items()}
        params.setdefault("reference", {})["mission"] = MISSIONS[s.spec.mission]["code"]
        for component, values in case.parameters.items():
            params.setdefault(component, {}).update(values)
        self.system.parameters = params
        memory = MemoryRecorder()
        row = case.row()
        self.master.step_size = case.step_size or s.step_size
        try:
            result = self.master.run(s.stop_time, [memory], progress=self.progress)
        except Exception as error:                         # a bad case, not a bad campaign
            result = None
            message = f"{type(error).__name__}: {error}"
        else:
            message = result.error
            self.fatal = self.fatal or result.fatal
        data = memory.arrays()
        completed = result is not None and result.completed
        row["status"] = "completed" if completed else "failed"
        row["error"] = "" if completed else " ".join(str(message).split())
        if completed:
            row.update(figures(data, s, voltage_limits(params)))
        trajectory = None
        if completed:
            # (the travel and its reference for the envelope; the other angles, where the
            # system records them, for the report's view of one run)
            kept = [n for n in LOOP_COLUMNS if n in data or n in ("plant.travel",
                                                                  "reference.travel_ref")]
            trajectory = {name: (data[name][::TRAJECTORY_EVERY] * DEG).astype(np.float32)
                          for name in kept}
            trajectory["time"] = data["time"][::TRAJECTORY_EVERY]
        return row, trajectory, self.master.timing["total"]
