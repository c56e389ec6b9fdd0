"""Ctrl-C sent to a run of the command line under way (once results.csv has rows): for the
tests of interrupted runs, plain and paced."""
import signal
import subprocess
import sys
import time


def rows_written(path):
    try:
        return path.read_text().count("\n") - 1
    except FileNotFoundError:
        return 0


def interrupt_a_run(folder, *options):
    """Start ``heli-cosim run``, send SIGINT once results.csv has rows (the run is under
    way; the stop time is long enough for it not to end first), return (exit, stderr)."""
    run = subprocess.Popen([sys.executable, "-m", "heli_cosim.cli.main", "run", "--mission",
                            "square", "--stop-time", "5000", *options, "--out", folder],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300          # a guard against a hung test only
    while rows_written(folder / "results.csv") < 2 and run.poll() is None:
        assert time.monotonic() < deadline, "the run wrote no rows"
        time.sleep(0.05)
    run.send_signal(signal.SIGINT)
    _, err = run.communicate(timeout=300)
    return run.returncode, err
