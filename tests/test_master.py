"""The master's instance reuse (keep_instances): fmi2Reset between runs of a campaign."""
import numpy as np

from heli_cosim.cli import make_system
from heli_cosim.master import Master
from heli_cosim.recorders import MemoryRecorder


def run(master, stop=3.0):
    memory = MemoryRecorder()
    result = master.run(stop, [memory])
    return result, memory.arrays()


def test_reset_instances_give_the_same_run_as_new_ones():
    system = make_system("square")
    fresh = run(Master(system))[1]
    master = Master(system, keep_instances=True)
    try:
        for _ in range(3):
            result, data = run(master)
            assert result.completed
            for name in fresh:
                assert np.array_equal(data[name], fresh[name]), name
        instances = {n: c.instance for n, c in master.components.items()}
        run(master)
        # the same fmpy instances, reset rather than loaded again
        assert {n: c.instance for n, c in master.components.items()} == instances
    finally:
        master.close()


def test_a_failed_run_frees_the_instances_and_the_next_one_loads_them_again():
    system = make_system("hover")
    master = Master(system, keep_instances=True)
    try:
        assert run(master, 0.5)[0].completed
        system.set_parameter("plant", "Vop", -1.0)
        result, _ = run(master, 0.5)
        assert not result.completed and "Vop" in result.error
        assert master.components == {}
        system.set_parameter("plant", "Vop", 14.9)
        result, data = run(master, 0.5)
        assert result.completed and len(data["time"]) == 51
    finally:
        master.close()
