"""FMI facade of the attitude controller (docs/model.md §3, §7): declarations only."""
from ..common.facade import BlockFacade, Input, Output, Param
from .model import AttitudeControllerModel

_INPUTS = ("elevation", "pitch", "elevation_ref", "elevation_ref_dot", "pitch_ref",
           "pitch_ref_dot")


class AttitudeController(BlockFacade):
    """Elevation and pitch tracking -> front and back motor voltages (direct feedthrough)."""

    description = ("Attitude controller of the robust hierarchical controller (Liu, Xi, "
                   "Zhong 2014, eqs. 11, 12): elevation and pitch to motor voltages.")
    model_class = AttitudeControllerModel
    inputs = (
        Input("elevation", "rad", "measured elevation angle"),
        Input("pitch", "rad", "measured pitch angle"),
        Input("elevation_ref", "rad", "elevation reference"),
        Input("elevation_ref_dot", "rad/s", "rate of the elevation reference"),
        Input("pitch_ref", "rad", "pitch reference"),
        Input("pitch_ref_dot", "rad/s", "rate of the pitch reference"),
    )
    outputs = (
        Output("Vf", "V", "front motor voltage, relative, clipped", _INPUTS),
        Output("Vb", "V", "back motor voltage, relative, clipped", _INPUTS),
        Output("u_rc_e", "V", "robust compensating input of the elevation channel",
               ("elevation", "elevation_ref")),
        Output("u_rc_p", "V", "robust compensating input of the pitch channel",
               ("pitch", "pitch_ref")),
    )
    parameters = (
        Param("b_e_nom", "rad/(s2.V)", "nominal elevation gain bN_e"),
        Param("b_p_nom", "rad/(s2.V)", "nominal pitch gain bN_p"),
        Param("k_e1", "1/s2", "nominal gain on the elevation error"),
        Param("k_e2", "1/s", "nominal gain on the elevation error rate"),
        Param("k_p1", "1/s2", "nominal gain on the pitch error"),
        Param("k_p2", "1/s", "nominal gain on the pitch error rate"),
        Param("f_e", "1/s", "robust filter parameter f_e"),
        Param("g_e", "1/s", "robust filter parameter g_e"),
        Param("f_p", "1/s", "robust filter parameter f_p"),
        Param("g_p", "1/s", "robust filter parameter g_p"),
        Param("tau_rate_e", "s", "time constant of the elevation rate filter"),
        Param("tau_rate_p", "s", "time constant of the pitch rate filter"),
        Param("v_min", "V", "lower limit of Vf and Vb (relative)"),
        Param("v_max", "V", "upper limit of Vf and Vb (relative)"),
    )
