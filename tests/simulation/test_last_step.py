"""The last step ends on the stop time the FMUs were told, never past it (master.py,
``last_step``): t_0 + k h, or a sum of steps, may pass it by an ulp (5999 steps of 1 ms end
at 5.9990000000000006, plus 1 ms is 6.000000000000001), and an FMU that checks the stop
time (OpenModelica's, our ``strict`` test build of the plant: tests/support/ending.py) refuses
that step. Where the last step already ends there it keeps h (the main job's)."""
import random

import numpy as np
import pytest

from heli_cosim.blocks.native import ensure_native
from heli_cosim.master.master import Master, last_step
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.helicopter.runner import make_system

from support.ending import ending_plant


def test_the_last_step_is_cut_only_where_it_would_miss_the_stop_time():
    t = 5999 * 0.001
    assert t + 0.001 > 6.0                                 # (the case of the issue)
    step = last_step(t, 0.001, 6.0)
    assert t + step == 6.0 and step != 0.001
    assert last_step(19999 * 0.01, 0.01, 200.0) == 0.01    # the main job's: kept
    assert 0.2 + last_step(0.2, 0.1, 0.3) == 0.3           # (0.2 + 0.1 passes 0.3)
    pick = random.Random(34)
    for _ in range(20000):
        h = pick.choice([1e-3, 1e-2, 0.1, 1 / 3, 2.5e-4]) * pick.uniform(0.5, 2)
        n = pick.randint(1, 100000)
        start = pick.choice([0.0, pick.uniform(-10, 10)])
        stop = start + n * h * pick.uniform(0.999, 1.001)
        t = start + (n - 1) * h
        if t < stop:
            assert t + last_step(t, h, stop) == stop, (t, h, stop)


@pytest.fixture(scope="module")
def strict(tmp_path_factory):
    """Our native plant, FMI 2.0 and 3.0, refusing a step past the stop time."""
    out = tmp_path_factory.mktemp("strict")
    return {v: ending_plant("strict", v, ensure_native(["plant"], fmi_version=v)["plant"],
                            out) for v in (2, 3)}


def fly(system, stop, h, **options):
    compiled = options.pop("compiled", True)
    master = Master(system, h, compiled=compiled, **options)
    memory = MemoryRecorder()
    result = master.run(stop, [memory])
    assert result.completed, result.error
    return master, np.array(memory.rows)


def test_the_strict_plant_refuses_a_step_past_its_stop_time(strict):
    """The test build does refuse: asked one ulp past the stop time, it fails."""
    from heli_cosim.fmi.failures import ComponentError
    from heli_cosim.fmi.instances import make_component
    system = make_system("hover", replaces=[f"plant={strict[2]}"], native=True)
    plant = make_component("plant", strict[2], system.description("plant"))
    plant.instantiate()
    try:
        plant.start(0.0, 6.0)
        plant.exit_initialization()
        with pytest.raises(ComponentError, match="a step past the stop time"):
            plant.do_step(5999 * 0.001, 0.001)
    finally:
        plant.close()


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("coupling, compiled", [("ordered", True), ("ordered", False),
                                                ("jacobi", False), ("jacobi-ns", False)])
def test_six_seconds_at_1_ms_end_on_the_stop_time(strict, version, coupling, compiled):
    """The case of the issue: a system at 1 ms to 6 s, the plant told 6 s; every coupling,
    both loops, FMI 2.0 and 3.0. The last point is 6 s itself."""
    system = make_system("hover", replaces=[f"plant={strict[version]}"], native=True)
    master, rows = fly(system, 6.0, 0.001, coupling=coupling, compiled=compiled)
    assert master.loop_used == ("compiled" if compiled else "python")
    assert len(rows) == 6001 and rows[-1, 0] == 6.0


def test_the_compiled_loop_cuts_the_last_step_as_the_python_loop_does(strict):
    """0.3 s at 0.1 s: 0.2 + 0.1 passes 0.3; the two loops give the same rows to the bit,
    the last at 0.3 (not 3 * 0.1 = 0.30000000000000004)."""
    system = make_system("hover", replaces=[f"plant={strict[2]}"], native=True)
    _, compiled = fly(system, 0.3, 0.1)
    _, python = fly(system, 0.3, 0.1, compiled=False)
    assert np.array_equal(compiled, python) and compiled[-1, 0] == 0.3


@pytest.mark.parametrize("coupling", ["ordered", "jacobi", "jacobi-ns"])
def test_a_slower_components_own_last_step_ends_on_the_stop_time(strict, coupling):
    """Multi-rate: the strict plant at 7 ms in a 1 ms system to 6 s; its steps start at
    points 0, 7, ..., 5999, the last of which would end past 6 s."""
    system = make_system("hover", replaces=[f"plant={strict[2]}"], native=True)
    master, rows = fly(system, 6.0, 0.001, coupling=coupling,
                       component_steps={"plant": 0.007})
    assert master.rates.every["plant"] == 7 and 5999 % 7 == 0
    assert len(rows) == 6001 and rows[-1, 0] == 6.0


def test_clocked_controllers_beside_the_strict_plant_end_on_the_stop_time(strict):
    """Our clocked FMI 3.0 controllers (ticking every 10 ms) in a 1 ms system to 6 s."""
    system = make_system("hover", replaces=[f"plant={strict[3]}"], native=True,
                         fmi_version=3, clocked=True)
    master, rows = fly(system, 6.0, 0.001)
    assert master._clocked and master.loop_used == "python"
    assert len(rows) == 6001 and rows[-1, 0] == 6.0


def test_openmodelica_fmus_run_6_s_at_1_ms_in_the_ordered_coupling():
    """The public case: OpenModelica 1.21's MassSpringSubSystem1/2 refuse a step past the
    stop time (before: 'doStep failed at t = 5.999 s'); both loops now end on 6 s."""
    from support.foreign import fmus
    from heli_cosim.system.system import Connection, System
    om = fmus("openmodelica")
    system = System({"s1": om["MassSpringSubSystem1"], "s2": om["MassSpringSubSystem2"]},
                    [Connection("s1", "x1", "s2", "x1"), Connection("s2", "x2", "s1", "x2")])
    outs = {}
    for compiled in (True, False):
        master, outs[compiled] = fly(system, 6.0, 0.001, compiled=compiled)
        assert master.loop_used == ("compiled" if compiled else "python")
        assert len(outs[compiled]) == 6001 and outs[compiled][-1, 0] == 6.0
    assert np.array_equal(outs[True], outs[False])
