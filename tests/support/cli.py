"""The command line called in the test's process, for the tests of every group that
drive it: (exit code, stdout, stderr), with no traceback in either."""
from heli_cosim.cli.main import main


def cli(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err
