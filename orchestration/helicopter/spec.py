"""The spec of a flight of the paper's loop: the engine's run spec (running.spec) and the
helicopter's own keys, the mission flown, RCITA, and which of our FMUs fly."""
from dataclasses import dataclass

from ..blocks.python_fmus import FMI_VERSIONS
from ..running import kinds
from ..running.spec import RunSpec, option
from ..analysis.tracking import MISSIONS

DEFAULT_STEP = 0.01          # s, the communication step of our missions

# the command line writes these options per command, each saying what that command flies
OURS = "helicopter"


@dataclass(frozen=True)
class FlightSpec(RunSpec):
    """A run of our loop (or of an archive of it): RunSpec's keys and these; the times'
    --help says our missions' defaults."""
    usage = {"stop_time": "seconds (default: hover 50, square 200)",
             "step_size": f"communication step in seconds (default: {DEFAULT_STEP}); NAME=H: "
                          "that component's own step, a whole multiple of it (multi-rate: "
                          "stepped every H, its outputs held between); repeatable"}
    mission: str = option(None, kinds.Choice(*MISSIONS, optional=True), "the mission flown "
                          "(none: square, or the archive's)", group=OURS)
    rcita: bool = option(None, kinds.OptionalFlag(), "the travel channel's robust "
                         "compensating input (none: on, or the archive's)", cli="--no-rcita",
                         group=OURS, reads=lambda no: False if no else None)
    native: bool = option(False, kinds.Flag(), "fly our native C FMUs (no Python at run "
                          "time)", group=OURS)
    fmi_version: int = option(2, kinds.Choice(*FMI_VERSIONS), "the FMI version of our "
                              "FMUs", group=OURS)
    clocked: bool = option(False, kinds.Flag(), "with native and fmi_version 3: the "
                           "controllers as clocked FMUs", group=OURS)
    live_view: int = option(None, kinds.Integer(low=0, high=65535), "a paced run's "
                            "page on the loopback at this port (0: a free one) drawing the "
                            "run as it flies, its report after", cli="--live", metavar="PORT",
                            const=0, usage="with --real-time: serve a live view of the run "
                            "on 127.0.0.1:PORT (default 0: a free port; its address on "
                            "stderr): the three angles and their references as they come, "
                            "each period's lateness and the deadline figures; the page "
                            "becomes the run's report (report.html) when it ends")
