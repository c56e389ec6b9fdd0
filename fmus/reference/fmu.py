"""FMI facade of the mission reference generator (docs/model.md §5, §7): declarations only."""
from ..common.facade import BlockFacade, Output, Param
from .model import MissionReferenceModel


class MissionReference(BlockFacade):
    """Elevation and travel references of the paper's missions (hover, square wave)."""

    description = ("Mission references of Liu, Xi, Zhong 2014, Section 5: hover, or a "
                   "square wave through 1/(tau s + 1)^2, with their rates.")
    model_class = MissionReferenceModel
    outputs = (
        Output("elevation_ref", "rad", "elevation reference"),
        Output("elevation_ref_dot", "rad/s", "rate of the elevation reference"),
        Output("travel_ref", "rad", "travel reference"),
        Output("travel_ref_dot", "rad/s", "rate of the travel reference"),
    )
    parameters = (
        Param("mission", "", "mission code: 0 hover, 1 square wave"),
        Param("amplitude_e", "rad", "square wave amplitude of the elevation reference"),
        Param("amplitude_t", "rad", "square wave amplitude of the travel reference"),
        Param("period", "s", "square wave period"),
        Param("tau", "s", "time constant of the reference filter 1/(tau s + 1)^2"),
    )
