"""The spec of a flight of the paper's loop: the engine's run spec (running.spec) and the
helicopter's own keys, the mission flown, RCITA, and which of our FMUs fly."""
from dataclasses import dataclass

from ..blocks.python_fmus import FMI_VERSIONS
from ..running import kinds
from ..running.spec import RunSpec, option
from ..analysis.tracking import MISSIONS


@dataclass(frozen=True)
class FlightSpec(RunSpec):
    """A run of our loop (or of an archive of it): RunSpec's keys and these."""
    mission: str = option(None, kinds.Choice(*MISSIONS, optional=True), "the mission flown "
                          "(none: square, or the archive's)")
    rcita: bool = option(None, kinds.OptionalFlag(), "the travel channel's robust "
                         "compensating input (none: on, or the archive's)", cli="--no-rcita")
    native: bool = option(False, kinds.Flag(), "fly our native C FMUs (no Python at run "
                          "time)")
    fmi_version: int = option(2, kinds.Choice(*FMI_VERSIONS), "the FMI version of our "
                              "FMUs")
    clocked: bool = option(False, kinds.Flag(), "with native and fmi_version 3: the "
                           "controllers as clocked FMUs")
