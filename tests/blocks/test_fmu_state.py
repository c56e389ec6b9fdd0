"""fmi2Get/SetFMUstate and their serialised form restore the *internal* states (integrator,
compensators, filters, previous samples): a restored run repeats exactly."""
import math

import numpy as np
import pytest

from support.helpers import STEP, open_block

INPUTS = {
    "plant": lambda t: {"Vf": 0.3 + 0.2 * math.sin(0.7 * t), "Vb": 0.2 + 0.1 * math.cos(t)},
    "position_ctrl": lambda t: {"travel": 0.05 * math.sin(0.4 * t), "travel_ref": 0.01 * t,
                                "travel_ref_dot": 0.01},
    "attitude_ctrl": lambda t: {"elevation": 0.02 * math.sin(t), "pitch": 0.05 * math.cos(t),
                                "elevation_ref": 0.01, "pitch_ref": 0.02 * math.sin(0.3 * t)},
    "reference": lambda t: {},
}


def steps(c, block, k0, n):
    """Outputs after each of n steps from step k0 (the reference is stepped across an edge)."""
    rows = []
    for k in range(k0, k0 + n):
        t = k * STEP
        for name, value in INPUTS[block](t).items():
            c.set(name, value)
        rows.append([c.get(name) for name in c.names("output")])
        c.do_step(t, STEP)
    return np.array(rows)


@pytest.mark.parametrize("block", list(INPUTS))
@pytest.mark.parametrize("serialised", [False, True])
def test_restored_state_repeats_the_run(fmus, block, serialised):
    parameters = {"period": 5.0} if block == "reference" else {}   # edges inside the run
    with open_block(fmus, block, name=f"{block}_state", **parameters) as c:
        steps(c, block, 0, 300)
        fmu = c.instance
        state = c.get_state()
        if serialised:
            data = fmu.serializeFMUstate(state)
            c.free_state(state)
            state = fmu.deSerializeFMUstate(data)
        first = steps(c, block, 300, 400)
        c.set_state(state)
        second = steps(c, block, 300, 400)
        c.free_state(state)
    assert np.ptp(first, axis=0).max() > 0, "the outputs should move"
    assert np.array_equal(first, second)


def test_state_belongs_to_its_instance(fmus):
    """Restoring one instance's state into another of the same FMU carries its history."""
    with open_block(fmus, "position_ctrl", name="a") as a, \
            open_block(fmus, "position_ctrl", name="b") as b:
        steps(a, "position_ctrl", 0, 200)
        state = a.get_state()
        b.set_state(state)
        a.free_state(state)
        assert np.array_equal(steps(a, "position_ctrl", 200, 100),
                              steps(b, "position_ctrl", 200, 100))
