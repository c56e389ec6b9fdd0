"""A fault of ours, told apart from the user's: an exception that no check of the input
raised (not a HeliCosimError, not the machine's OSError) is a bug of heli-cosim. The
command ends with exit 70 (EX_SOFTWARE) and one line, "internal error", that names the
file its traceback was written to: the run's output folder where there is one, else a
file in the temporary folder. Never "bad input": the user is not sent to look for a
mistake that is not theirs.
"""
import os
import platform
import sys
import tempfile
import traceback
from pathlib import Path

from ..version import __version__

EXIT_INTERNAL = 70                   # sysexits.h EX_SOFTWARE: an internal software error
TRACEBACK_FILE = "internal-error.txt"


def internal_error_line(error, folder=None, argv=None):
    """Write the traceback of ``error`` (being handled) and return the one line that
    reports it; ``folder``: the command's output folder, used if it exists."""
    text = (f"heli-cosim {__version__}, Python {platform.python_version()} on "
            f"{platform.platform()}\n"
            f"command: heli-cosim {' '.join(sys.argv[1:] if argv is None else argv)}\n\n"
            + "".join(traceback.format_exception(type(error), error, error.__traceback__)))
    written = _written(text, folder)
    what = " ".join(f"{type(error).__name__}: {error}".split())
    where = (f"traceback in {written}" if written else
             "the traceback could not be written to a file")
    return (f"internal error (a fault of heli-cosim, not of the input): {what}; {where}; "
            "please report it")


def _written(text, folder):
    """The path the text was written to: the folder's TRACEBACK_FILE, else a new file in
    the temporary folder; None where neither can be written."""
    if folder is not None and Path(folder).is_dir():
        path = Path(folder) / TRACEBACK_FILE
        try:
            path.write_text(text)
            return path
        except OSError:
            pass
    try:
        handle, name = tempfile.mkstemp(prefix="heli-cosim-internal-error-", suffix=".txt")
        with os.fdopen(handle, "w") as f:
            f.write(text)
        return Path(name)
    except OSError:
        return None
