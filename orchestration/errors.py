"""The one exception type of heli-cosim, and the one line an error is reported in.

Every error a user can cause (bad input, a missing or corrupt FMU, a system that does not
fit together, a failed build) is a ``HeliCosimError``, so that a script catches one type;
the command line prints the same message as its one-line error. This module imports
nothing of ours, so that ``import heli_cosim`` stays cheap.
"""
import difflib
import errno


class HeliCosimError(Exception):
    """Something the user gave cannot be run; the message names what and why."""


class UsageError(HeliCosimError, ValueError):
    """A command-line option or API argument is wrong (an unknown mission, a bad value)."""


# a disk full, a quota reached, a device failing: the machine's fault, not the input's
MACHINE_FAULTS = {errno.ENOSPC, errno.EDQUOT, errno.EIO}


def error_line(error):
    """The one line that reports an error: its message; for a file error, the file and
    the reason (an OSError's str() has its errno in front)."""
    if isinstance(error, OSError) and not isinstance(error, HeliCosimError):
        if error.filename is None:
            return error.strerror or str(error)
        return f"{error.filename}: {error.strerror or error}"
    return str(error)


def is_machine_fault(error):
    """Whether an error is the machine's (a full disk, an I/O error): a failed run, exit 1,
    not bad input; the same input runs once there is room."""
    return isinstance(error, OSError) and error.errno in MACHINE_FAULTS



def did_you_mean(name, known):
    """"; did you mean 'x'?" where one of the names ``known`` is close to ``name`` (a
    misspelling), else "": the tail of an error line naming something unknown."""
    near = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f"; did you mean '{near[0]}'?" if near else ""
