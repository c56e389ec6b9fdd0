"""FMI facade of the helicopter plant (docs/model.md §1, §7): declarations only, math in model.py."""
from ..common.facade import BlockFacade, Input, Local, Output, Param
from .model import HelicopterPlantModel

_AXES = {"e": "elevation", "p": "pitch", "t": "travel"}


def _disturbance_params():
    for axis, name in _AXES.items():
        yield Param(f"d_{axis}_bias", "rad/s2", f"{name} disturbance: bias")
        yield Param(f"d_{axis}_amp", "rad/s2", f"{name} disturbance: amplitude (0 = off)")
        yield Param(f"d_{axis}_freq", "rad/s", f"{name} disturbance: angular frequency")
        yield Param(f"d_{axis}_phase", "rad", f"{name} disturbance: phase")


class HelicopterPlant(BlockFacade):
    """Nonlinear 3-DOF laboratory helicopter (Liu, Xi, Zhong 2014, eq. 1)."""

    description = ("Nonlinear 3-DOF laboratory helicopter (Liu, Xi, Zhong 2014, eq. 1) "
                   "with amplifier limit, mechanical stops and optical encoders; RK4.")
    model_class = HelicopterPlantModel
    inputs = (
        Input("Vf", "V", "front motor voltage, relative to the quiescent voltage"),
        Input("Vb", "V", "back motor voltage, relative to the quiescent voltage"),
    )
    outputs = (
        Output("elevation", "rad", "elevation angle, encoder reading", of_state="elevation_true"),
        Output("pitch", "rad", "pitch angle, encoder reading", of_state="pitch_true"),
        Output("travel", "rad", "travel angle, encoder reading", of_state="travel_true"),
        Output("elevation_true", "rad", "true elevation angle"),
        Output("pitch_true", "rad", "true pitch angle"),
        Output("travel_true", "rad", "true travel angle"),
        Output("elevation_rate", "rad/s", "true elevation rate"),
        Output("pitch_rate", "rad/s", "true pitch rate"),
        Output("travel_rate", "rad/s", "true travel rate"),
    )
    # Model exchange: the state x = [xi, xi', p, p', psi, psi'] and the stops' events
    continuous_states = ("elevation_true", "elevation_rate", "pitch_true", "pitch_rate",
                         "travel_true", "travel_rate")
    indicators = tuple(
        Local(f"{axis}_stop_{side}", "rad", f"event indicator of the {side} {axis} stop: "
              "the distance to it while free; while resting against it, the acceleration "
              "into it times 1 s^2")
        for axis in ("elevation", "pitch") for side in ("upper", "lower"))
    parameters = (
        Param("a1_e", "rad/(s2.V)", "elevation input gain a1e"),
        Param("a2_e", "1/s", "elevation damping a2e"),
        Param("a3_e", "rad/s2", "elevation restoring coefficient a3e"),
        Param("a1_p", "rad/(s2.V)", "pitch input gain a1p"),
        Param("a2_p", "1/s", "pitch damping a2p"),
        Param("a3_p", "rad/s2", "pitch restoring coefficient a3p"),
        Param("b_t", "rad/s2", "travel gain bt = a1t Vop"),
        Param("a2_t", "1/s", "travel damping a2t"),
        Param("Vop", "V", "sum of the quiescent motor voltages"),
        *_disturbance_params(),
        Param("counts_e", "", "elevation encoder counts per revolution (0 = ideal)"),
        Param("counts_p", "", "pitch encoder counts per revolution (0 = ideal)"),
        Param("counts_t", "", "travel encoder counts per revolution (0 = ideal)"),
        Param("v_abs_max", "V", "amplifier limit on each motor's absolute voltage"),
        Param("elevation_min", "rad", "lower mechanical stop of the elevation"),
        Param("elevation_max", "rad", "upper mechanical stop of the elevation"),
        Param("pitch_min", "rad", "lower mechanical stop of the pitch"),
        Param("pitch_max", "rad", "upper mechanical stop of the pitch"),
        Param("elevation_0", "rad", "initial elevation (at rest)"),
        Param("pitch_0", "rad", "initial pitch (at rest)"),
        Param("travel_0", "rad", "initial travel (at rest)"),
        Param("substeps", "", "RK4 steps per communication step"),
    )
