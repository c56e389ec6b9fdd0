"""The command line for the tests of every group that drive it: called in the test's
process (exit code, stdout, stderr, with no traceback in either), or started as a process
of its own session, which a test can kill with its group (its Dask workers too)."""
import subprocess
import sys

from heli_cosim.cli.main import main


def cli(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def started(*args, **kw):
    """``heli-cosim ARGS`` started in a session of its own, its output piped as text."""
    return subprocess.Popen([sys.executable, "-m", "heli_cosim.cli", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kw)
