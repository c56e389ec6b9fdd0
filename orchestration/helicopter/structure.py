"""The paper's loop as a system: its SSD (reference, position controller, attitude
controller, plant and their connections) beside this module."""
from pathlib import Path

from ..system.system import read_system

SYSTEM_STRUCTURE = Path(__file__).with_name("SystemStructure.ssd")


def read_loop(fmus=None):
    """The loop's System; ``fmus`` maps each block to its FMU (default: the SSD's sources)."""
    return read_system(SYSTEM_STRUCTURE, fmus)
