"""FMI facade of the position controller (docs/model.md §2, §7): declarations only."""
from ..common.facade import BlockFacade, Input, Output, Param
from .model import PositionControllerModel


class PositionController(BlockFacade):
    """Travel error -> pitch reference: nominal PD law plus robust compensator (RCITA)."""

    description = ("Position controller of the robust hierarchical controller (Liu, Xi, "
                   "Zhong 2014, eqs. 5, 6, 10): travel tracking error to pitch reference.")
    model_class = PositionControllerModel
    inputs = (
        Input("travel", "rad", "measured travel angle"),
        Input("travel_ref", "rad", "travel reference"),
        Input("travel_ref_dot", "rad/s", "rate of the travel reference"),
    )
    outputs = (
        Output("pitch_ref", "rad", "pitch reference, after the prefilter"),
        Output("pitch_ref_dot", "rad/s", "rate of the pitch reference, from the prefilter"),
        Output("pitch_cmd", "rad", "virtual control p^ = uN + uRC of the last sample"),
        Output("u_rc", "rad", "robust compensating input uRC of the last sample"),
    )
    parameters = (
        Param("b_t_nom", "1/s2", "nominal travel gain bN_t"),
        Param("k_t1", "1/s2", "nominal controller gain on the travel error"),
        Param("k_t2", "1/s", "nominal controller gain on the travel error rate"),
        Param("f_t", "1/s", "robust filter parameter f_t"),
        Param("g_t", "1/s", "robust filter parameter g_t"),
        Param("rcita", "", "robust compensating input in the travel channel (RCITA) on"),
        Param("tau_prefilter", "s", "time constant of the pitch reference prefilter"),
        Param("tau_rate", "s", "time constant of the travel rate filter"),
    )
