"""Model-exchange FMUs solved together (fmi.together): one CVODE over the states of all
of them, the connections between them solved at every right-hand side, events of every
member; chosen by --solve-together or an SSD system's oms:VariableStepSolver.

On FMUs other tools wrote (tests/support/foreign.py): OpenModelica's MassSpringSubSystem1 and 2,
the two halves of its MassSpringSystem, solved together against the monolithic model
(co-simulated they are 3.3e-3 off at 10 ms steps); the Reference FMUs BouncingBall and
Stair solved together, each with its own events.
"""
import csv
import json
import math
import re
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from heli_cosim.cli.main import main
from heli_cosim.fmi.together import Together
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import Connection, System

from support.foreign import fmus
from support.exchange_only import model_exchange_only

LINKS = [Connection("s1", "x1", "s2", "x1"), Connection("s2", "x2", "s1", "x2")]
SIGNALS = (("s1", "x1"), ("s2", "x2"), ("s1", "v1"), ("s2", "v2"))


@pytest.fixture(scope="module")
def om():
    return fmus("openmodelica")


@pytest.fixture(scope="module")
def whole(om):
    """The monolithic MassSpringSystem, fmpy's own CVODE at a tight tolerance."""
    return simulate_fmu(str(om["MassSpringSystem"]), fmi_type="ModelExchange",
                        stop_time=1.0, output_interval=0.001, relative_tolerance=1e-10)


def fly(components, connections, groups, stop=1.0, step=0.01):
    master = Master(System(dict(components), list(connections), together=groups), step)
    memory = MemoryRecorder()
    result = master.run(stop, [memory])
    assert result.completed, result.error
    return memory.arrays(), master.integration


def off(data, whole, prefix=""):
    return max(float(np.max(np.abs(np.interp(data["time"], whole["time"], whole[v])
                                   - data[f"{prefix}{c}.{v}"]))) for c, v in SIGNALS)


def test_the_halves_solved_together_are_the_monolithic_model(om, whole, tmp_path):
    """Solved together the two halves are one ODE: they match the monolithic model to
    CVODE's tolerance, whatever the communication step (measured 2.2e-8 at a relative
    tolerance of 1e-9, at 10 ms and 100 ms alike; co-simulated: 3.3e-3 at 10 ms)."""
    halves = {"s1": om["MassSpringSubSystem1"], "s2": om["MassSpringSubSystem2"]}
    worst = {}
    for step in (0.01, 0.1):
        data, how = fly(halves, LINKS, [Together(("s1", "s2"), relative_tolerance=1e-9)],
                        step=step)
        worst[step] = off(data, whole)
        assert how["s1"]["solved_together"] == ["s1", "s2"] == how["s2"]["solved_together"]
        assert how["s1"]["continuous_states"] == 4 and how["s1"]["connections_solved"] == 2
        assert how["s1"]["events"]["input"] == 0      # (nothing from outside the group)
    assert max(worst.values()) < 1e-6, worst
    apart, _ = fly({n: model_exchange_only(p, tmp_path / f"{n}.fmu")
                    for n, p in halves.items()}, LINKS, [], step=0.01)
    assert off(apart, whole) > 1e3 * max(worst.values())     # (the one-step hold)


def test_the_tolerance_is_the_groups(om, whole):
    """At the default relative tolerance (the members' DefaultExperiment's, else 1e-6)
    the error is of that order, not of the tight one."""
    halves = {"s1": om["MassSpringSubSystem1"], "s2": om["MassSpringSubSystem2"]}
    data, how = fly(halves, LINKS, [Together(("s1", "s2"))])
    assert how["s1"]["relative_tolerance"] == 1e-6
    assert 1e-8 < off(data, whole) < 1e-4


@pytest.fixture(scope="module", params=["reference2", "reference3"])
def reference(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(request.param)
    return {name: model_exchange_only(path, folder / f"{name}.fmu")
            for name, path in fmus(request.param).items() if name in ("BouncingBall", "Stair")}


def test_every_members_events_are_met(reference):
    """BouncingBall's state events and Stair's time events in one integrator: the ball
    as fmpy integrates it alone (its first impact at sqrt(2 h0 / g)), the counter exact
    at every point, both kinds of event counted."""
    data, how = fly({"ball": reference["BouncingBall"], "stair": reference["Stair"]}, [],
                    [Together(("ball", "stair"))], stop=3.0)
    events = how["ball"]["events"]
    assert events["state"] >= 3 and events["time"] >= 2, events
    assert np.array_equal(data["stair.counter"], 1 + np.floor(data["time"] + 1e-9)), \
        data["stair.counter"][:5]
    alone = simulate_fmu(str(reference["BouncingBall"]), fmi_type="ModelExchange",
                         stop_time=3.0, output_interval=0.01)
    assert float(np.min(data["ball.h"])) > -1e-3
    assert np.max(np.abs(np.interp(data["time"], alone["time"], alone["h"])
                         - data["ball.h"])) < 1e-3
    first = math.sqrt(2 * 1.0 / 9.81)
    before = data["ball.v"][data["time"] < first - 0.01]
    after = data["ball.v"][(data["time"] > first + 0.01) & (data["time"] < first + 0.05)]
    assert before[-1] < 0 < after[0]


def oms_ssp(path, om, solver='description="cvode" relativeTolerance="1e-8"', nested=True):
    """An SSP as OMSimulator writes a strongly coupled system: a top system (weakly
    coupled, FixedStepMaster) holding a system of two model-exchange FMUs with its
    oms:VariableStepSolver, the halves coupled through its connections."""
    def annotation(info):
        return ('<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations>'
                f'<oms:SimulationInformation>{info}</oms:SimulationInformation>'
                '</oms:Annotations></ssc:Annotation></ssd:Annotations>')

    def part(i, out, inp):
        return (f'<ssd:Component name="s{i}" type="application/x-fmu-sharedlibrary" '
                f'source="resources/s{i}.fmu" implementation="ModelExchange"><ssd:Connectors>'
                + "".join(f'<ssd:Connector name="{n}" kind="output"><ssc:Real/></ssd:Connector>'
                          for n in out)
                + f'<ssd:Connector name="{inp}" kind="input"><ssc:Real/></ssd:Connector>'
                '</ssd:Connectors></ssd:Component>')

    text = ('<?xml version="1.0"?><ssd:SystemStructureDescription '
            'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
            'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
            'xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/'
            'schema/oms.xsd" name="MassSpring" version="1.0">'
            + ('<ssd:System name="Root"><ssd:Elements>' if nested else "")
            + '<ssd:System name="sc"><ssd:Elements>'
            + part(1, ("x1", "v1"), "x2") + part(2, ("x2", "v2"), "x1")
            + '</ssd:Elements><ssd:Connections>'
            '<ssd:Connection startElement="s1" startConnector="x1" endElement="s2" '
            'endConnector="x1"/><ssd:Connection startElement="s2" startConnector="x2" '
            'endElement="s1" endConnector="x2"/></ssd:Connections>'
            + annotation(f'<oms:VariableStepSolver {solver}/>') + '</ssd:System>'
            + ('</ssd:Elements>'
               + annotation('<oms:FixedStepMaster description="oms-ma" stepSize="0.01"/>')
               + '</ssd:System>' if nested else "")
            + '<ssd:DefaultExperiment startTime="0" stopTime="1"/>'
            '</ssd:SystemStructureDescription>')
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", text)
        z.write(om["MassSpringSubSystem1"], "resources/s1.fmu")
        z.write(om["MassSpringSubSystem2"], "resources/s2.fmu")
    return path


def test_an_oms_strongly_coupled_system_is_solved_together(om, whole, tmp_path, capsys):
    """run --system of such an SSP solves the inner system's FMUs together, at its
    relative tolerance, says so on the terminal and in summary.json, and matches the
    monolithic model (measured 6e-9 at 1e-8)."""
    archive = oms_ssp(tmp_path / "ms.ssp", om)
    assert main(["validate", "--system", str(archive)]) == 0
    shown = capsys.readouterr().out
    assert "solved together: one CVODE over the states of sc.s1, sc.s2" in shown
    assert "ignored: no FixedStepMaster" not in shown
    assert main(["run", "--system", str(archive), "--out", str(tmp_path / "out")]) == 0
    terminal = capsys.readouterr()
    assert "sc.s1, sc.s2: solved together, integrated by CVODE" in terminal.out
    assert "relative tolerance 1e-08" in terminal.out and "replaced" not in terminal.err
    how = json.loads((tmp_path / "out" / "summary.json").read_text())["model_exchange"]
    assert how["sc.s2"]["solved_together"] == ["sc.s1", "sc.s2"]
    assert "VariableStepSolver" in how["sc.s1"]["asked_by"]
    with open(tmp_path / "out" / "results.csv") as f:
        rows = list(csv.reader(f))
    data = {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}
    assert off(data, whole, "sc.") < 1e-6


def test_a_strongly_coupled_top_system_is_solved_together(om, whole, tmp_path, capsys):
    """The top system itself strongly coupled (its VariableStepSolver, no FixedStepMaster):
    no longer "ignored: no FixedStepMaster" and co-simulated, but solved together, the
    communication points at the run's step."""
    archive = oms_ssp(tmp_path / "top.ssp", om, nested=False)
    assert main(["validate", "--system", str(archive)]) == 0
    shown = capsys.readouterr().out
    assert "ignored: no FixedStepMaster" not in shown and "solved together: one CVODE " \
        "over the states of s1, s2" in shown, shown
    assert main(["run", "--system", str(archive), "--step-size", "0.05",
                 "--out", str(tmp_path / "out")]) == 0
    with open(tmp_path / "out" / "results.csv") as f:
        rows = list(csv.reader(f))
    data = {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}
    assert len(data["time"]) == 21 and off(data, whole) < 1e-6


def test_a_solver_we_replace_is_said(om, tmp_path, capsys):
    """An SSD asking for OMSimulator's explicit Euler in its strongly coupled system:
    solved together by CVODE, and the run's terminal says so in one line."""
    archive = oms_ssp(tmp_path / "euler.ssp", om, 'description="euler" maximumStepSize="0.001"')
    assert main(["run", "--system", str(archive), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    said = [line for line in err.splitlines() if "replaced by CVODE" in line]
    assert len(said) == 1 and "'euler'" in said[0] and "sc.s1, sc.s2" in said[0], err


def test_bad_groups_are_refused_in_one_line(om, tmp_path, capsys):
    """--solve-together naming no component, or a component without model exchange:
    one line naming it, exit 2."""
    archive = oms_ssp(tmp_path / "ms.ssp", om)
    assert main(["run", "--system", str(archive), "--solve-together", "nope,sc.s1",
                 "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope: unknown component" in err[0], err
    cs_only = tmp_path / "cs.fmu"
    with zipfile.ZipFile(om["MassSpringSubSystem1"]) as zin, zipfile.ZipFile(cs_only, "w") as z:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb"<ModelExchange[^>]*?(/>|>.*?</ModelExchange>)", b"", data,
                              flags=re.S)
            z.writestr(item, data)
    assert main(["run", "--system", str(archive), "--replace", f"sc.s1={cs_only}",
                 "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sc.s1" in err[0] and "model exchange" in err[0], err


def test_the_ssds_largest_step_is_cvodes(om, whole, tmp_path):
    """OMSimulator's cvode with a maximumStepSize: the group's CVODE is given it (the
    summary's max_step) and the halves still match the monolithic model."""
    archive = oms_ssp(tmp_path / "max.ssp", om,
                      'description="cvode" relativeTolerance="1e-8" maximumStepSize="0.002"')
    assert main(["run", "--system", str(archive), "--out", str(tmp_path / "out")]) == 0
    how = json.loads((tmp_path / "out" / "summary.json").read_text())["model_exchange"]
    assert how["sc.s1"]["max_step"] == 0.002 == how["sc.s2"]["max_step"]
    with open(tmp_path / "out" / "results.csv") as f:
        rows = list(csv.reader(f))
    data = {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}
    assert off(data, whole, "sc.") < 1e-6
