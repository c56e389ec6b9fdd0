"""The master carries FMI 3.0 clocks (simulation/clocking.py, docs/clocks.md), on a C FMU
of ours with a clock of every kind (tests/fmus/clock_kinds): two instances, the second's
triggered clock driven by the first's output clock, run in co-simulation with event mode
and in scheduled execution; the ticks and the clocked values against the kinds' rules,
computed here on their own."""
import shutil
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from support.fmi3_fmus import zip_tree
from heli_cosim.building.runnable import NotRunnable, prepare
from heli_cosim.building.toolchain import compile_shared
from heli_cosim.cli.main import main
from heli_cosim.master.clocking import ClockError
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import Connection, System, SystemDescriptionError

HERE = Path(__file__).parents[1]      # (tests/)
STEP, STOP = 0.01, 0.3
N = int(round(STOP / STEP))


def build_clock_kinds(folder):
    """ClockKinds.fmu (co-simulation with event mode, scheduled execution) built into folder."""
    source = HERE / "fmus" / "clock_kinds"
    tree = Path(folder) / "ClockKinds"
    binaries = tree / "binaries" / fmpy.platform_tuple
    binaries.mkdir(parents=True, exist_ok=True)
    compile_shared([source / "model.c"], binaries / "ClockKinds.so")
    shutil.copy(source / "modelDescription.xml", tree)
    return zip_tree(tree, Path(folder) / "ClockKinds.fmu")


@pytest.fixture(scope="module")
def clock_kinds(tmp_path_factory):
    return build_clock_kinds(tmp_path_factory.mktemp("clock_kinds"))


def pair(fmu, implementations=None, parameters=None, extra=()):
    connections = [Connection("a", "every_third", "b", "kick"),
                   Connection("a", "time_out", "b", "u"), *extra]
    return System({"a": fmu, "b": fmu}, connections, parameters or {},
                  dict(implementations or {}))


def run(system, stop=STOP):
    rows = MemoryRecorder()
    result = Master(system, STEP).run(stop, [rows])
    assert result.completed, result.error
    return rows.arrays()


def expected():
    """The points k (t = k h) at which each clock ticks over 0 .. STOP, by its kind."""
    fast = list(range(1, N + 1, 2))                   # constant: 0.02 s from a shift of 0.01
    slow = list(range(0, N + 1, 5))                   # fixed: 0.05 s, asked of the FMU
    aperiodic, k, i = [], 1, 1                        # changing: the i-th interval 0.01 i
    while k <= N:
        aperiodic.append(k)
        i += 1
        k += i
    delayed = [k + 2 for k in slow if k + 2 <= N]     # countdown: 0.02 s after each slow
    third = fast[2::3]                                # output: every third fast tick
    tuned = list(range(0, N + 1, 4))                  # tunable: 0.04 s unless set
    return {"fast": fast, "slow": slow, "aperiodic": aperiodic, "delayed": delayed,
            "every_third": third, "kick": [], "tuned": tuned}


def held_counts(ticks):
    """A clocked counter as the master records it: the ticks so far, held between."""
    counts = np.zeros(N + 1)
    for k in ticks:
        counts[k:] += 1
    return counts


@pytest.mark.parametrize("interfaces", [
    {}, {"a": "ScheduledExecution", "b": "ScheduledExecution"},
    {"a": "CoSimulation", "b": "ScheduledExecution"}],
    ids=["event mode", "scheduled execution", "mixed"])
def test_every_kind_of_clock_ticks_where_its_kind_says(clock_kinds, interfaces):
    rows = run(pair(clock_kinds, interfaces))
    ticks = expected()
    for name in ("a", "b"):
        for clock in ("fast", "slow", "aperiodic", "delayed", "every_third", "tuned"):
            got = list(np.nonzero(rows[f"{name}.{clock}"])[0])
            assert got == ticks[clock], (name, clock)
        for clock in ("fast", "slow", "aperiodic", "delayed", "tuned"):
            assert np.array_equal(rows[f"{name}.{clock}_ticks"], held_counts(ticks[clock])), \
                (name, clock)
    # b's triggered clock ticks with a's output clock, at the same point
    assert list(np.nonzero(rows["b.kick"])[0]) == ticks["every_third"]
    assert np.array_equal(rows["b.kicks"], held_counts(ticks["every_third"]))
    assert not rows["a.kick"].any()                  # (a's is not connected)
    # a clocked input takes a value only at its clock's ticks: b.sum_u adds a's time there
    sums = np.zeros(N + 1)
    for k in ticks["fast"]:
        sums[k:] += k * STEP
    assert np.allclose(rows["b.sum_u"], sums, rtol=0, atol=1e-12)
    assert not rows["a.sum_u"].any()                 # (a.u is not connected: 0)


def test_the_ticks_are_counted_in_the_summary(clock_kinds, tmp_path, capsys):
    """Through the command line, as an SSP 2.0 archive with a clock connection."""
    archive = tmp_path / "clocks.ssp"
    ssd = (
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<ssd:SystemStructureDescription version="2.0" name="clocks" '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">'
        '<ssd:System name="top"><ssd:Elements>'
        + "".join(
            f'<ssd:Component name="{n}" source="resources/ClockKinds.fmu"'
            f'{" implementation=" + chr(34) + "ScheduledExecution" + chr(34) if n == "b" else ""}>'
            '<ssd:Connectors>'
            '<ssd:Connector name="every_third" kind="output"><ssc:Clock/></ssd:Connector>'
            '<ssd:Connector name="kick" kind="input"><ssc:Clock/></ssd:Connector>'
            '<ssd:Connector name="time_out" kind="output"><ssc:Float64/></ssd:Connector>'
            '<ssd:Connector name="u" kind="input"><ssc:Float64/><ssd:Clock name="fast"/>'
            '</ssd:Connector></ssd:Connectors></ssd:Component>' for n in ("a", "b"))
        + '</ssd:Elements><ssd:Connections>'
        '<ssd:Connection startElement="a" startConnector="every_third" endElement="b" '
        'endConnector="kick"/>'
        '<ssd:Connection startElement="a" startConnector="time_out" endElement="b" '
        'endConnector="u"/></ssd:Connections></ssd:System>'
        '<ssd:DefaultExperiment startTime="0" stopTime="0.3"/>'
        '</ssd:SystemStructureDescription>')
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(clock_kinds, "resources/ClockKinds.fmu")
    import json
    code = main(["run", "--system", str(archive), "--step-size", "0.01",
                 "--out", str(tmp_path / "out")])
    _, err = capsys.readouterr()
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    ticks = expected()
    assert summary["clock_ticks"]["b.kick"] == len(ticks["every_third"])
    assert summary["clock_ticks"]["a.aperiodic"] == len(ticks["aperiodic"])
    assert summary["interfaces"] == {"a": "co-simulation", "b": "scheduled execution"}
    header = (tmp_path / "out" / "results.csv").read_text().splitlines()[0].split(",")
    assert "b.kick" in header and "a.every_third" in header


def test_a_tick_off_the_grid_is_refused_naming_the_clock(clock_kinds):
    system = pair(clock_kinds, parameters={"a": {"slow_interval": 0.015}})
    with pytest.raises(ClockError, match=r"a\.slow: its interval 0\.015 s is no whole "
                                         r"number of communication steps of 0\.01 s"):
        Master(system, STEP).run(STOP)


def test_a_clock_connection_into_a_periodic_clock_is_one_line(clock_kinds):
    system = pair(clock_kinds, extra=[Connection("a", "every_third", "b", "slow")])
    with pytest.raises(SystemDescriptionError, match=(
            r"connection a\.every_third -> b\.slow: b\.slow is a fixed \(time-based\) "
            r"clock, which ticks on its own interval; only a triggered input clock")):
        system.check()


def test_a_clock_joined_to_a_value_is_one_line(clock_kinds):
    system = pair(clock_kinds, extra=[Connection("a", "every_third", "b", "slow_interval")])
    with pytest.raises(SystemDescriptionError):
        system.check()
    system = System({"a": clock_kinds, "b": clock_kinds},
                    [Connection("a", "time_out", "b", "kick")])
    with pytest.raises(SystemDescriptionError, match=r"joins the Clock 'kick' to the "
                                                     r"Float64 'time_out'"):
        system.check()


def test_an_interval_for_a_constant_clock_is_refused(clock_kinds):
    system = pair(clock_kinds, parameters={"a": {"fast": 0.04}})
    with pytest.raises(SystemDescriptionError, match=r"a\.fast: is a constant input clock; "
                                                     r"only a fixed or tunable"):
        system.check()


def test_clocks_are_carried_in_the_ordered_coupling_only(clock_kinds):
    with pytest.raises(ValueError, match=r"FMUs with clocks run in the ordered coupling, "
                                         r"not jacobi"):
        Master(pair(clock_kinds), STEP, coupling="jacobi").run(STOP)


def test_the_user_ticks_a_triggered_clock(clock_kinds):
    system = pair(clock_kinds)
    system.ticks = {"a": {"kick": [0.0, 0.05, 0.12, 5.0]}}      # (5 s: after the stop)
    rows = run(system)
    assert list(np.nonzero(rows["a.kick"])[0]) == [0, 5, 12]
    assert rows["a.kicks"][-1] == 3


def test_ticks_for_a_clock_that_ticks_on_its_own_are_refused(clock_kinds, tmp_path,
                                                             capsys):
    system = pair(clock_kinds)
    system.ticks = {"a": {"fast": [0.1]}}
    with pytest.raises(ClockError, match=r"a\.fast: is a constant clock, which ticks on its "
                                         r"own; only a triggered clock takes ticks"):
        Master(system, STEP).run(STOP)
    system.ticks = {"a": {"kick": [0.015]}}
    with pytest.raises(ClockError, match=r"a\.kick: ticks at t = 0\.015 s, between the "
                                         r"communication points"):
        Master(system, STEP).run(STOP)


def test_an_interval_set_for_a_tunable_clock_is_its_interval(clock_kinds):
    rows = run(pair(clock_kinds, parameters={"a": {"tuned": 0.06}}))
    assert list(np.nonzero(rows["a.tuned"])[0]) == list(range(0, N + 1, 6))
    assert list(np.nonzero(rows["b.tuned"])[0]) == list(range(0, N + 1, 4))


def test_an_interval_the_fmu_refuses_is_one_line(clock_kinds, tmp_path, capsys):
    result = Master(pair(clock_kinds, parameters={"a": {"tuned": 0.03}}), STEP).run(STOP)
    assert not result.completed and result.last_time is None
    assert result.error == ("a.tuned: fmi3SetIntervalDecimal failed: a: tuned's interval "
                            "must be a multiple of 0.02 s, not 0.03")


def test_a_clocked_fmu_in_a_process_of_its_own_is_refused(clock_kinds):
    system = pair(clock_kinds)
    system.isolated = {"a"}
    system.check()                      # (the description fits; running it so does not)
    with pytest.raises(NotRunnable, match=r"a: the FMU ClockKinds.fmu has clocks, "
                                          r"and an FMU in a process of its own"):
        prepare(system)


def test_an_event_that_never_settles_stops_the_run_naming_it(clock_kinds):
    result = Master(pair(clock_kinds, parameters={"a": {"settle_rounds": 1e9}}), STEP).run(STOP)
    assert not result.completed and result.last_time is None
    assert result.error.startswith("a: fmi3UpdateDiscreteStates (still needing an update "
                                   "after 1000 rounds) failed at t = 0 s")
    rows = run(pair(clock_kinds, parameters={"a": {"settle_rounds": 3}}))   # (3: settles)
    assert list(np.nonzero(rows["a.fast"])[0]) == expected()["fast"]


def test_a_cycle_of_clock_connections_is_refused_before_any_step(clock_kinds):
    system = pair(clock_kinds, extra=[Connection("b", "every_third", "a", "kick")])
    with pytest.raises(ValueError, match=r"algebraic loop through .*, with clocks"):
        Master(system, STEP).run(STOP)
