"""The couplings as strategy objects (master/couplings.py): the registry the master
builds them from by name, and each one's clock, the points and steps it gives a run."""
import pytest

from heli_cosim.master.couplings import (COUPLINGS, REGISTRY, Clock, Coupling, Jacobi,
                                         JacobiNs, NanosecondClock, Ordered, SumClock,
                                         checked_coupling, coupling)
from heli_cosim.master.master import Master


def test_the_registry_knows_the_three_couplings_by_name_in_the_command_lines_order():
    assert COUPLINGS == ("ordered", "jacobi", "jacobi-ns")
    assert [REGISTRY[name] for name in COUPLINGS] == [Ordered, Jacobi, JacobiNs]
    for name in COUPLINGS:
        assert checked_coupling(name) == name
        built = coupling(name)
        assert isinstance(built, REGISTRY[name]) and built.name == name


def test_an_unknown_coupling_is_named_with_the_ones_there_are():
    with pytest.raises(ValueError) as error:
        checked_coupling("jacobbi")
    assert str(error.value) == "coupling 'jacobbi': the master knows ordered, jacobi, jacobi-ns"
    with pytest.raises(ValueError, match="coupling 'jacobbi'"):
        Master(None, coupling="jacobbi")


def test_the_master_builds_its_coupling_from_the_name_or_takes_one_as_it_is():
    master = Master(None, loop_tolerance=1e-6, loop_iterations=7, coupling="ordered")
    assert isinstance(master.coupling, Ordered)
    assert (master.coupling.loop_tolerance, master.coupling.loop_iterations) == (1e-6, 7)
    own = JacobiNs()
    assert Master(None, coupling=own).coupling is own
    assert Ordered.compiled and not Jacobi.compiled and not JacobiNs.compiled


def test_a_jacobi_coupling_refuses_clocked_fmus_and_passes_every_output_as_read():
    plan = [(["ctrl"], False), (["plant"], False)]
    feedthrough = {"plant": False, "ctrl": True}
    with pytest.raises(ValueError, match="ctrl: FMUs with clocks run in the ordered "
                                         "coupling, not jacobi-ns"):
        JacobiNs().wire(plan, feedthrough, {"ctrl": object()})
    wired = Jacobi().wire(plan, feedthrough, {})
    assert wired == ([(["plant"], False), (["ctrl"], False)],
                     {"plant": False, "ctrl": False}, ["ctrl"])      # (re-read: Ecos's)
    assert JacobiNs().wire(plan, feedthrough, {})[2] == []          # (as read: libcosim's)
    assert Ordered().wire(plan, feedthrough, {}) == (plan, feedthrough, [])
    with pytest.raises(ValueError, match="algebraic loop through a, b, with clocks"):
        Ordered().wire([(["a", "b"], True)], {"a": True, "b": True}, {"b": object()})


def walk(clock):
    """Every point's time and the step from it, as the Python loop asks them."""
    t, points = None, []
    for k in range(clock.n + 1):
        t, step = clock.point(k, t)
        points.append((t, step))
    return points


@pytest.mark.parametrize("name", COUPLINGS)
def test_each_clock_ends_on_the_stop_time_with_a_last_step_that_reaches_it(name):
    points = walk(coupling(name).clock(0.0, 0.001, 5999, 5.999))
    assert points[-1][0] == 5.999 and points[0][0] == 0.0
    t, step = points[-2]
    assert t + step == 5.999


def test_the_clocks_differ_as_the_tools_they_reproduce_do():
    grid = walk(Clock(0.0, 0.01, 200, 2.0))
    sums = walk(SumClock(0.0, 0.01, 200, 2.0))
    nanoseconds = walk(NanosecondClock(0.0, 0.01, 200, 2.0))
    assert grid[100][0] == 100 * 0.01 == 1.0
    total = 0.0
    for _ in range(100):
        total += 0.01
    assert sums[100][0] == total != 1.0                  # (Ecos's sum, off in the last bits)
    assert nanoseconds[100][0] == 1.0 and nanoseconds[3][0] == 30_000_000 / 1e9
    assert nanoseconds[3][1] == 40_000_000 / 1e9 - 30_000_000 / 1e9   # (h_k = t_k+1 - t_k)
    assert grid[3][1] == sums[3][1] == 0.01


@pytest.mark.parametrize("clock_class, own", [
    (Clock, lambda t: 7 * 0.001), (SumClock, lambda t: 7 * 0.001),
    (NanosecondClock, lambda t: 5_992_000_000 / 1e9 - t)])
def test_a_slower_components_own_step_ends_on_its_next_own_point_or_the_stop_time(
        clock_class, own):
    clock = clock_class(0.0, 0.001, 5999, 5.999)          # (5999 = 7 * 857)
    k = 5985
    t = clock.time(k, (k - 1) * 0.001)
    assert clock.own_step(k, 7, t) == own(t)              # (to the point k + 7)
    k = 5992
    t = clock.time(k, (k - 1) * 0.001)
    assert t + clock.own_step(k, 7, t) == 5.999           # (the last: cut at the stop time)


def test_a_coupling_is_one_class_over_one_interface():
    for cls in REGISTRY.values():
        assert issubclass(cls, Coupling)
        assert {"wire", "clock", "settle"} <= set(dir(cls))
    assert hasattr(Ordered, "solve") and not hasattr(Jacobi, "solve")   # (no algebraic loop)
