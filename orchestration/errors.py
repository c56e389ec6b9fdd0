"""The one exception type of heli-cosim, and the one line an error is reported in.

Every error a user can cause (bad input, a missing or corrupt FMU, a system that does not
fit together, a failed build) is a ``HeliCosimError``, so that a script catches one type;
the command line prints the same message as its one-line error. This module imports
nothing, so that ``import heli_cosim`` stays cheap.
"""


class HeliCosimError(Exception):
    """Something the user gave cannot be run; the message names what and why."""


class UsageError(HeliCosimError, ValueError):
    """A command-line option or API argument is wrong (an unknown mission, a bad value)."""


def error_line(error):
    """The one line that reports an error: its message; for a file error, the file and
    the reason (an OSError's str() has its errno in front)."""
    if isinstance(error, OSError) and not isinstance(error, HeliCosimError):
        return f"{error.filename or ''}: {error.strerror or error}"
    return str(error)

