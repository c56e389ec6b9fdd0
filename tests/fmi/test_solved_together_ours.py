"""Model-exchange FMUs solved together (fmi.together), on an FMU of our own whose
behaviour each test chooses through its parameters: LinearExchange (tests/fmus/
linear_exchange, hand-written C, FMI 2.0 model exchange only; tests/support/exchange_fmus.py),
der(x) = a x + b u + g level, y = c x + d u + e level, a time event at t_switch (the
level steps from level0 to level1), a step event when a completed integrator step finds
x above reset_above (x reset to x0), and ``evaluations``, its right-hand sides counted.

The paths the public FMUs do not take: an algebraic loop between members (converging,
against the linear ODE it makes; not converging: one line naming the group), a group fed
from outside (the input held over the step, one event at its change), a time event and a
step event of a member, the SSD's maximumStepSize, the API's solve_together, and a
refused member leaving no group half bound.
"""
import json
import zipfile

import numpy as np
import pytest

import heli_cosim
from heli_cosim.cli.main import main
from heli_cosim.fmi.together import Together
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.ssp.archive import Experiment, export_ssp
from heli_cosim.system.system import Connection, System

from support.exchange_fmus import build_linear_exchange

LAG = {"a": -5.0, "b": 5.0}                          # x' = (u - x) / 0.2, y = x
STEP_AT = 0.505                                      # between two communication points
SOURCE = {"a": 0.0, "b": 0.0, "c": 0.0, "e": 1.0, "level1": 1.0, "t_switch": STEP_AT}
CASCADE = [Connection("src", "y", "lag1", "u"), Connection("lag1", "y", "lag2", "u")]
LOOP = [Connection("p", "y", "q", "u"), Connection("q", "y", "p", "u")]


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("linear_exchange")
    return {"plain": build_linear_exchange(folder),
            "feedthrough": build_linear_exchange(folder, feedthrough=True)}


def fly(components, connections, parameters, groups, stop=1.0, step=0.01):
    system = System(dict(components), list(connections), parameters, together=groups)
    master = Master(system, step)
    memory = MemoryRecorder()
    result = master.run(stop, [memory])
    assert result.completed, result.error
    return memory.arrays(), master.integration


def cascade_step(t, t0, tau=0.2):
    """The two lags of the cascade after a unit step of their input at t0: 1 - e^-s and
    1 - e^-s (1 + s), s = (t - t0) / tau."""
    s = np.maximum(t - t0, 0.0) / tau
    return 1 - np.exp(-s), 1 - np.exp(-s) * (1 + s)


def cascade(fmus, groups, stop=1.0):
    components = {"src": fmus["plain"], "lag1": fmus["plain"], "lag2": fmus["plain"]}
    return fly(components, CASCADE, {"src": SOURCE, "lag1": LAG, "lag2": LAG},
               [Together(tuple(g), relative_tolerance=1e-9) for g in groups], stop)


def worst(data, t0):
    first, second = cascade_step(data["time"], t0)
    return max(np.max(np.abs(data["lag1.x"] - first)), np.max(np.abs(data["lag2.x"] - second)))


def test_a_time_event_of_a_member_is_met_where_it_falls(fmus):
    """The source's level steps at 0.505 s, between two communication points: solved
    together with the lags, the lags see it there (one time event), as the analytic step
    response from 0.505 s, not from the next point."""
    data, how = cascade(fmus, [("src", "lag1", "lag2")])
    assert how["lag1"]["events"] == {"time": 1, "state": 0, "step": 0, "input": 0}
    assert worst(data, STEP_AT) < 1e-6, worst(data, STEP_AT)
    assert worst(data, STEP_AT + 0.005) > 1e-2          # (the hold would be seen)


def test_an_input_from_outside_the_group_is_held_over_the_step(fmus):
    """The source outside the group (integrated alone): the group gets its step at the
    first communication point after it (0.51 s) and holds it over the step; the change is
    one input event of the group (the other: the first value fed, at the start, counted
    as an FMU integrated alone counts it); the lags then follow the step response from
    0.51 s."""
    data, how = cascade(fmus, [("lag1", "lag2")])
    assert how["lag1"]["solved_together"] == ["lag1", "lag2"]
    assert how["lag1"]["events"]["input"] == 2, how["lag1"]["events"]
    assert how["src"]["events"]["time"] == 1            # (the source's own integrator)
    assert worst(data, 0.51) < 1e-6, worst(data, 0.51)
    assert worst(data, STEP_AT) > 1e-2


def loop_solution(t, d, x0=(1.0, 0.0)):
    """p and q, x' = -x + u, y = x + d u, each fed the other's y: u_p = (x_q + d x_p) /
    (1 - d^2), u_q = (x_p + d x_q) / (1 - d^2), so x' = M x; x(t) = V e^(L t) V^T x0."""
    m = -np.eye(2) + np.array([[d, 1.0], [1.0, d]]) / (1 - d * d)
    values, vectors = np.linalg.eigh(m)
    x = np.array([vectors @ (np.exp(values * s) * (vectors.T @ x0)) for s in t])
    u_p = (x[:, 1] + d * x[:, 0]) / (1 - d * d)
    return x, x[:, 0] + d * u_p


def loop_parameters(d):
    return {"p": {"d": d, "x0": 1.0}, "q": {"d": d}}


@pytest.mark.parametrize("tolerance", [1e-6, 1e-9])
def test_an_algebraic_loop_between_members_is_solved_at_every_right_hand_side(fmus,
                                                                              tolerance):
    """Two members feeding each other through their direct feedthrough (y = x + d u,
    d = -0.5: a loop gain of 0.25): the fixed point at every right-hand side makes them
    the linear ODE x' = M x, matched to CVODE's tolerance (measured 9.6e-6 at 1e-6, 1.5e-8
    at 1e-9; with the loop iterated only to the master's 1e-10 it was 1.6e-2 and 5e-4:
    the iteration's remainder spoilt CVODE's Jacobian)."""
    loop = {"p": fmus["feedthrough"], "q": fmus["feedthrough"]}
    data, how = fly(loop, LOOP, loop_parameters(-0.5),
                    [Together(("p", "q"), relative_tolerance=tolerance)])
    assert how["p"]["algebraic_loop"] is True and how["q"]["connections_solved"] == 2
    x, y_p = loop_solution(data["time"], -0.5)
    off = max(np.max(np.abs(data["p.x"] - x[:, 0])), np.max(np.abs(data["q.x"] - x[:, 1])),
              np.max(np.abs(data["p.y"] - y_p)))
    assert off < 100 * tolerance, off
    assert abs(data["q.x"][-1]) > 0.1                   # (q moved: the loop carried p)


def linear_ssp(path, fmus, components, connections, parameters, solver=None):
    """An SSP of LinearExchange components (export_ssp), its system's OMSimulator solver
    annotation replaced by ``solver`` (an oms:VariableStepSolver element) if given."""
    system = System(components, connections, parameters)
    archive = export_ssp(system, path, Experiment(0.0, 1.0, 0.01))
    if solver is None:
        return archive
    with zipfile.ZipFile(archive) as z:
        items = {name: z.read(name) for name in z.namelist()}
    text = items["SystemStructure.ssd"].decode()
    start = text.index("<oms:FixedStepMaster")
    end = text.index("/>", start) + 2
    items["SystemStructure.ssd"] = (text[:start] + solver + text[end:]).encode()
    with zipfile.ZipFile(archive, "w") as z:
        for name, data in items.items():
            z.writestr(name, data)
    return archive


def test_a_loop_that_does_not_converge_stops_the_run_naming_the_group(fmus, tmp_path,
                                                                       capsys):
    """d = 2: a loop gain of 4, no fixed point the iteration reaches; the run stops with
    one line naming the group and the loop, exit 1."""
    loop = {"p": fmus["feedthrough"], "q": fmus["feedthrough"]}
    archive = linear_ssp(tmp_path / "loop.ssp", fmus, loop, LOOP, loop_parameters(2.0))
    code = main(["run", "--system", str(archive), "--solve-together", "p,q",
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    said = [line for line in err if "did not converge" in line]
    assert code == 1 and len(said) == 1, (code, err)
    assert "p, q (solved together): the algebraic loop" in said[0], said


def test_a_step_event_of_a_member_resets_it(fmus):
    """A sawtooth, x' = 1, whose completed integrator step above 0.255 asks for event
    mode; the event resets x to 0. The group completes a step at every communication
    point: the resets come at 0.26, 0.52 and 0.78 s, x is t less the last of them, and
    the lag it feeds sees the reset at once."""
    saw = {"a": 0.0, "b": 0.0, "g": 1.0, "level0": 1.0, "level1": 1.0, "reset_above": 0.255}
    data, how = fly({"saw": fmus["plain"], "lag": fmus["plain"]},
                    [Connection("saw", "y", "lag", "u")], {"saw": saw, "lag": LAG},
                    [Together(("saw", "lag"), relative_tolerance=1e-9)])
    assert how["saw"]["events"]["step"] == 3, how["saw"]["events"]
    t = data["time"]
    expected = t - 0.26 * np.floor(t / 0.26 + 1e-9)
    assert np.max(np.abs(data["saw.x"] - expected)) < 1e-8
    assert np.max(data["saw.x"]) < 0.26
    after = np.searchsorted(t, 0.26 + 1e-9)
    assert data["lag.x"][after + 1] < data["lag.x"][after] < data["lag.x"][after - 1]


def test_the_ssds_maximum_step_size_bounds_cvodes_step(fmus, tmp_path, capsys):
    """An SSD system with OMSimulator's VariableStepSolver and a maximumStepSize of 1 ms:
    its two lags solved together, said with the largest step; CVODE takes at least one
    step per millisecond, so each member is evaluated at least 1000 times in 1 s; without
    the limit far fewer times."""
    components = {"src": fmus["plain"], "lag": fmus["plain"]}
    parameters = {"src": SOURCE, "lag": LAG}
    connections = [Connection("src", "y", "lag", "u")]
    counts = {}
    for limit in ("", ' maximumStepSize="0.001"'):
        solver = f'<oms:VariableStepSolver description="cvode"{limit}/>'
        archive = linear_ssp(tmp_path / f"max{len(counts)}.ssp", fmus, components,
                             connections, parameters, solver)
        out = tmp_path / f"out{len(counts)}"
        assert main(["run", "--system", str(archive), "--out", str(out)]) == 0
        terminal = capsys.readouterr().out
        assert "src, lag: solved together" in terminal, terminal
        how = json.loads((out / "summary.json").read_text())["model_exchange"]
        assert how["lag"]["max_step"] == (0.001 if limit else None)
        rows = (out / "results.csv").read_text().splitlines()
        last = dict(zip(rows[0].split(","), rows[-1].split(",")))
        counts[bool(limit)] = float(last["lag.evaluations"])
    assert counts[True] >= 1000 > counts[False], counts


def test_the_api_solves_a_group_together(fmus, tmp_path):
    """heli_cosim.simulate(system=..., solve_together=[[...]]): the group's integration in
    the summary, the cascade's step response from the time event where it falls."""
    components = {"src": fmus["plain"], "lag1": fmus["plain"], "lag2": fmus["plain"]}
    archive = linear_ssp(tmp_path / "cascade.ssp", fmus, components, CASCADE,
                         {"src": SOURCE, "lag1": LAG, "lag2": LAG})
    result = heli_cosim.simulate(system=str(archive), solve_together=[["src", "lag1", "lag2"]])
    assert result.completed, result.error
    how = result.summary["model_exchange"]
    assert how["lag2"]["solved_together"] == ["src", "lag1", "lag2"]
    assert how["lag2"]["events"]["time"] == 1
    first, second = cascade_step(result.time, STEP_AT)
    assert np.max(np.abs(result["lag2.x"] - second)) < 1e-4      # (1e-6: the default tolerance)


def test_a_member_refused_leaves_no_group_half_bound(fmus, tmp_path):
    """A group whose second member runs co-simulation (it asks for it; TypedSource, our
    C co-simulation FMU): the run fails before its first step naming that member, and
    the first member is left an FMU integrated alone (its summary as such), not a member
    of a group never made (whose summary raised and hid the refusal)."""
    from support.typed import build_typed_source
    system = System({"lag": fmus["plain"], "src": build_typed_source(tmp_path)}, [], {},
                    implementations={"src": "CoSimulation"},
                    together=[Together(("lag", "src"))])
    master = Master(system, 0.01)
    result = master.run(0.1, [MemoryRecorder()])
    assert not result.completed and result.error.startswith(
        "src: solved together (--solve-together) needs its model-exchange interface"), result
    assert "solved_together" not in master.integration["lag"]
