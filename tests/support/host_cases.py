"""What the tests of the C hosts share (tests/harness; the plain host, its FMI 3.0 runs,
the sanitized and the cross-platform builds): our master's run to compare the host's with,
every output of the four blocks, and the bad input each block must refuse."""
from heli_cosim.helicopter.runner import make_system
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder


def fmpy_run(system, stop):
    memory = MemoryRecorder()
    result = Master(system).run(stop, [memory])
    assert result.completed, result.error
    return memory.arrays()


ALL_OUTPUTS = [f"{block}.{name}" for block, names in {
    "plant": ["elevation", "pitch", "travel", "elevation_true", "pitch_true", "travel_true",
              "elevation_rate", "pitch_rate", "travel_rate"],
    "position_ctrl": ["pitch_ref", "pitch_ref_dot", "pitch_cmd", "u_rc"],
    "attitude_ctrl": ["Vf", "Vb", "u_rc_e", "u_rc_p"],
    "reference": ["elevation_ref", "elevation_ref_dot", "travel_ref", "travel_ref_dot"],
}.items() for name in names]


def square_system(paths):
    """The square mission's system with ``paths`` {block: FMU} in place of our blocks."""
    system = make_system("square")
    for block, path in paths.items():
        system.replace(block, path)
    return system


# block -> (input, parameter set out of range, its message, an output)
BAD_INPUT = {
    "plant": ("Vf", "Vop", "0.0", "parameter 'Vop' = 0.0 is invalid: must be > 0", "pitch"),
    "position_ctrl": ("travel", "g_t", "0", "parameter 'g_t' = 0.0 is invalid: must be > 0",
                      "pitch_ref"),
    "attitude_ctrl": ("pitch_ref", "v_max", "-20",
                      "parameters 'v_min' = -16.55 and 'v_max' = -20.0 are out of order: "
                      "v_min must be below v_max", "Vf"),
    "reference": (None, "period", "-1", "parameter 'period' = -1.0 is invalid: must be > 0",
                  "travel_ref"),
}
