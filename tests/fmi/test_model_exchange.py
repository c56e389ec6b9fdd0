"""Model-exchange FMUs in the master (fmi.exchange): integrated over each communication
step by CVODE, with their time, state and step events, inputs held over the step.

On FMUs other tools wrote (tests/support/foreign.py): the Reference FMUs, FMI 2.0 and 3.0, made
model-exchange only by dropping <CoSimulation> from their model description (as many
tools export them), checked against the solutions known in closed form and against
fmpy's own model-exchange run; OpenModelica's MassSpringSubSystem1/2, coupled as model
exchange, against its monolithic MassSpringSystem.
"""
import json
import math
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from heli_cosim.cli.main import main
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import Connection, System

from support.exchange_only import model_exchange_only
from support.foreign import fmus
from support.ssd_text import component, connections, connector, elements, ssd


@pytest.fixture(scope="module", params=["reference2", "reference3"])
def reference(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(request.param)
    return {name: model_exchange_only(path, folder / f"{name}.fmu")
            for name, path in fmus(request.param).items()
            if name in ("Dahlquist", "BouncingBall", "Stair", "VanDerPol")}


def fly(components, connections=(), stop=3.0, step=0.01):
    master = Master(System(dict(components), list(connections)), step)
    memory = MemoryRecorder()
    result = master.run(stop, [memory])
    assert result.completed, result.error
    assert master.loop_used == "python"           # (the compiled loop steps no integrator)
    return memory.arrays(), master.integration


def test_a_decay_is_integrated_to_the_tolerance(reference):
    """Dahlquist: x' = -k x, x(0) = 1, k = 1. (CVODE keeps the local error within the
    tolerances; the global error measured 1.9e-6.)"""
    data, how = fly({"m": reference["Dahlquist"]})
    assert np.max(np.abs(data["m.x"] - np.exp(-data["time"]))) < 1e-5
    assert how["m"]["integrator"].startswith("CVODE") and how["m"]["relative_tolerance"] == 1e-6


def test_a_bouncing_ball_meets_its_state_events(reference):
    """BouncingBall: falls from 1 m (g = 9.81), bounces with e = 0.7: its first impact at
    sqrt(2 / 9.81) s, found by root finding, not at a communication point."""
    data, how = fly({"m": reference["BouncingBall"]})
    events = how["m"]["events"]
    assert events["state"] >= 4 and events["time"] == 0
    assert data["m.h"].min() > -1e-6                  # never through the floor
    t1 = math.sqrt(2 / 9.81)
    after = int(math.ceil(t1 / 0.01))                 # the first point after the impact
    v_after = 0.7 * 9.81 * t1 - 9.81 * (data["time"][after] - t1)
    assert data["m.v"][after] == pytest.approx(v_after, abs=1e-4)
    fmpy = simulate_fmu(str(reference["BouncingBall"]), fmi_type="ModelExchange",
                        stop_time=3.0, output_interval=0.01, relative_tolerance=1e-6)
    assert np.max(np.abs(np.interp(data["time"], fmpy["time"], fmpy["h"]) - data["m.h"])) < 1e-4


def test_time_events_land_on_their_times(reference):
    """Stair: the counter goes up by one at every whole second (time events)."""
    data, how = fly({"m": reference["Stair"]}, stop=5.0)
    assert how["m"]["events"]["time"] == 5
    k = np.round(data["time"] * 100).astype(int)
    assert np.array_equal(data["m.counter"], 1 + k // 100)


def test_a_nonlinear_oscillator_agrees_with_a_tight_reference(reference):
    """VanDerPol (mu = 1) against fmpy's own CVODE run at a relative tolerance of 1e-9."""
    data, _ = fly({"m": reference["VanDerPol"]}, stop=10.0)
    tight = simulate_fmu(str(reference["VanDerPol"]), fmi_type="ModelExchange",
                         stop_time=10.0, output_interval=0.01, relative_tolerance=1e-9)
    for name in ("x0", "x1"):
        worst = np.max(np.abs(np.interp(data["time"], tight["time"], tight[name])
                              - data[f"m.{name}"]))
        assert worst < 1e-3, (name, worst)


def test_coupled_subsystems_converge_to_the_monolithic_model(tmp_path):
    """OpenModelica's two-mass spring system cut in two, each half model exchange only,
    coupled through positions: the coupled run approaches the monolithic one as the
    communication step shrinks (measured 3.3e-3 at 10 ms, 6.4e-4 at 1 ms: the coupling's
    one-step hold), and each input change at a point is an event of its FMU."""
    # (each half's input changes at every point, t = 0 and the stop time included)
    om = fmus("openmodelica")
    halves = {name: model_exchange_only(om[f"MassSpringSubSystem{i}"], tmp_path / f"{i}.fmu")
              for i, name in ((1, "s1"), (2, "s2"))}
    whole = simulate_fmu(str(om["MassSpringSystem"]), fmi_type="ModelExchange",
                         stop_time=1.0, output_interval=0.001, relative_tolerance=1e-9)
    links = [Connection("s1", "x1", "s2", "x1"), Connection("s2", "x2", "s1", "x2")]
    worst = {}
    for step in (0.01, 0.001):
        data, how = fly(halves, links, stop=1.0, step=step)
        assert how["s1"]["events"]["input"] == round(1.0 / step) + 1    # at every point
        worst[step] = max(float(np.max(np.abs(np.interp(data["time"], whole["time"],
                                                        whole[v]) - data[f"{c}.{v}"])))
                          for c, v in (("s1", "x1"), ("s2", "x2"), ("s1", "v1"), ("s2", "v2")))
    assert worst[0.001] < 1e-3 and worst[0.001] < worst[0.01] / 4, worst


def test_run_system_states_the_integrator(tmp_path, capsys):
    """An SSP archive with a model-exchange FMU: run --system integrates it and says how,
    in the summary and on the terminal."""
    ball = model_exchange_only(fmus("reference2")["BouncingBall"], tmp_path / "ball.fmu")
    text = ssd(elements(component("ball", connector("h", "output"), connector("v", "output")))
               + connections())
    archive = tmp_path / "ball.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("SystemStructure.ssd", text)
        z.write(ball, "resources/ball.fmu")
    assert main(["run", "--system", str(archive), "--stop-time", "2", "--out",
                 str(tmp_path / "out")]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    how = summary["model_exchange"]["ball"]
    assert how["integrator"].startswith("CVODE") and how["events"]["state"] >= 3
    out = capsys.readouterr().out
    assert "ball: model exchange, integrated by CVODE" in out and "relative tolerance 1e-06" in out
