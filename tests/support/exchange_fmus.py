"""Model-exchange FMUs of our own for the tests: LinearExchange (tests/fmus/linear_exchange),
a hand-written FMI 2.0 model-exchange FMU in C, compiled by the system C compiler; its
parameters make it a lag, a step source, a sawtooth or a half of an algebraic loop."""
import math
import zipfile
from pathlib import Path

import fmpy

from heli_cosim.building.toolchain import compile_shared

SOURCE = Path(__file__).parents[1] / "fmus" / "linear_exchange"


def build_linear_exchange(folder, feedthrough=False):
    """LinearExchange.fmu built into folder; ``feedthrough``: its description declares y
    dependent on the input u (for d != 0), else on the state alone."""
    folder = Path(folder)
    name = "LinearExchangeFeedthrough" if feedthrough else "LinearExchange"
    binaries = folder / f"{name}.tree" / "binaries" / fmpy.platform
    binaries.mkdir(parents=True, exist_ok=True)
    binary = compile_shared([SOURCE / "model.c", SOURCE.parent / "fmi2_unsupported.c"],
                            binaries / "LinearExchange.so",
                            libraries=["m"])
    text = (SOURCE / "modelDescription.xml").read_text().replace(
        "{Y_DEPENDENCIES}", "1 3" if feedthrough else "1")
    fmu = folder / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", text)
        z.write(binary, f"binaries/{fmpy.platform}/LinearExchange.so")
    return fmu


# The square mission's reference (paper, Section 5: a square wave of 20 degrees and a
# period of 100 s through 1/(3 s + 1)^2) made of three LinearExchange FMUs: the wave
# (its edges time events), the filter's first lag, and its second, whose y is the
# reference's derivative, (x1 - x2) / 3 (direct feedthrough).
REFERENCE_AS_ME = ("square", "filter1", "filter2")
_TAU = 3.0
_REFERENCE_PARAMETERS = {
    "square": {"a": 0.0, "b": 0.0, "c": 0.0, "e": 1.0, "level0": 0.0,
               "level1": math.radians(20.0), "t_switch": 0.0, "period": 100.0},
    "filter1": {"a": -1 / _TAU, "b": 1 / _TAU},
    "filter2": {"a": -1 / _TAU, "b": 1 / _TAU, "c": -1 / _TAU, "d": 1 / _TAU}}
# the reference block's outputs -> the component and variable that give them here
_REFERENCE_OUTPUTS = {"elevation_ref": ("filter2", "x"), "travel_ref": ("filter2", "x"),
                      "elevation_ref_dot": ("filter2", "y"),
                      "travel_ref_dot": ("filter2", "y")}


def square_mission_with_me_reference(folder, fmi_version=2, native=True):
    """The square mission with our FMUs (native, or Python; the plant offers model
    exchange), its reference block replaced by the three model-exchange FMUs above: a
    System."""
    from heli_cosim.helicopter.runner import make_system
    from heli_cosim.system.system import Connection, System
    mission = make_system("square", native=native, fmi_version=fmi_version)
    plain, feedthrough = build_linear_exchange(folder), build_linear_exchange(folder, True)
    components = {n: p for n, p in mission.components.items() if n != "reference"}
    components.update(square=plain, filter1=plain, filter2=feedthrough)
    connections = [c for c in mission.connections if c.source != "reference"] + [
        Connection(*_REFERENCE_OUTPUTS[c.output], c.target, c.input)
        for c in mission.connections if c.source == "reference"] + [
        Connection("square", "y", "filter1", "u"), Connection("filter1", "y", "filter2", "u")]
    parameters = {n: dict(v) for n, v in mission.parameters.items() if n != "reference"}
    parameters.update({n: dict(v) for n, v in _REFERENCE_PARAMETERS.items()})
    return System(components, connections, parameters)


def me_square_archive(folder, fmi_version=2, native=True):
    """The SSP archive of square_mission_with_me_reference, in folder."""
    from heli_cosim.ssp.archive import Experiment, export_ssp
    system = square_mission_with_me_reference(folder, fmi_version, native)
    return export_ssp(system, Path(folder) / "me_square.ssp", Experiment(0.0, 200.0, 0.01))


ME_GROUP = ",".join(REFERENCE_AS_ME + ("plant",))
# results.csv columns of the co-simulated square mission -> those of the run above
REFERENCE_COLUMNS = {"reference.elevation_ref": "filter2.x",
                     "reference.elevation_ref_dot": "filter2.y"}
PLANT_COLUMNS = ("plant.elevation_true", "plant.pitch_true", "plant.travel_true")


def read_results(path):
    """results.csv as {column: numpy array}."""
    import csv
    import numpy as np
    with open(path) as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def deviations(me, cs):
    """The largest differences of the model-exchange run from the co-simulated one: the
    plant's true angles, its encoder readings, and the reference (rad, rad/s)."""
    import numpy as np
    out = {c: float(np.max(np.abs(me[c] - cs[c]))) for c in PLANT_COLUMNS}
    out.update({c: float(np.max(np.abs(me[c] - cs[c])))
                for c in ("plant.elevation", "plant.pitch", "plant.travel")})
    out.update({c: float(np.max(np.abs(me[ours] - cs[c])))
                for c, ours in REFERENCE_COLUMNS.items()})
    return out
