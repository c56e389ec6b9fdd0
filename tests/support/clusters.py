"""Dask clusters of processes of their own (``dask scheduler``, ``dask worker``) and the
command line's campaigns sent to them, for the tests of external and authenticated
clusters: each process in a session of its own, ended with its group."""
import os
import signal
import subprocess
import sys

WAIT = 120                     # s: generous, for a slow machine; the test takes far less


def _session(*args, log):
    return subprocess.Popen([sys.executable, *map(str, args)], stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


def _end(process):
    """The process and its group (a worker's nanny, its worker), TERM then KILL."""
    for sig, grace in ((signal.SIGTERM, 10), (signal.SIGKILL, 10)):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            return
        try:
            process.wait(timeout=grace)
            return
        except subprocess.TimeoutExpired:
            pass


def heli_cosim(*args):
    return subprocess.Popen([sys.executable, "-m", "heli_cosim.cli", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def finished(process):
    out, err = process.communicate(timeout=WAIT)
    assert process.returncode == 0, err
    return out
