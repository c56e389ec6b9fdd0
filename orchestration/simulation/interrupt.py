"""Ctrl-C, or a scheduler's SIGTERM, during a run is a stop asked for, not an FMU's failure.

Python's own SIGINT handler raises KeyboardInterrupt wherever the main thread is, and
during a run that is mostly inside a Python FMU's doStep (pythonfmu runs the FMU's code in
this interpreter), which reports it as its own failure (``plant: doStep failed ...
KeyboardInterrupt()``) and may go into an error state in which its instance cannot be
freed. SIGTERM's default action is worse: the process dies at once, results.csv cut
anywhere, no summary, the real-time loop's priority and memory locks never given back by
our code. SIGTERM is what a batch scheduler, Kubernetes, systemd or ``timeout`` sends
before SIGKILL, so it is handled as Ctrl-C is: the command line installs, for the run, a
handler that only raises a flag; the master looks at it after every step of its Python
loop and after every chunk (500 rows) of its compiled loop, where a signal is only seen
once the chunk returns to Python, and ends the run there: results kept, summary written,
instances freed, the isolation context left, exit 128 + the signal's number (130 for
SIGINT, 143 for SIGTERM). A second SIGTERM is not caught: it ends the process at once, as
an operator who sends it twice expects. An FMU error that names KeyboardInterrupt (the
default handler, e.g. a script's run) counts as an interruption too.
"""
import contextlib
import signal
import threading

CAUGHT = (signal.SIGINT, signal.SIGTERM)


def is_interruption(message):
    """Whether an FMU's failure is a KeyboardInterrupt raised inside its Python code."""
    return "KeyboardInterrupt" in message


class Stop:
    """The stop request: called, whether a caught signal arrived; ``name`` its name
    ("SIGTERM"), ``number`` its number (None before one arrives)."""

    def __init__(self):
        self.number = None

    def __call__(self):
        return self.number is not None

    @property
    def name(self):
        return None if self.number is None else signal.Signals(self.number).name

    def exit_code(self):
        """The command's exit status: 128 + the signal's number, as a shell reports it."""
        return 128 + (self.number or signal.SIGINT)

    def caught(self, number, frame):
        if self.number is None:
            self.number = number
        if number == signal.SIGTERM:          # the next SIGTERM: the default, at once
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def catching_sigint():
    """``with catching_sigint() as interrupted:`` ``interrupted()`` tells whether SIGINT
    or SIGTERM arrived since (``interrupted.name`` which); the previous handlers are back
    afterwards. Off the main thread (where no handler can be installed) nothing is caught
    and ``interrupted()`` stays False."""
    stop = Stop()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = {number: signal.signal(number, stop.caught) for number in CAUGHT}
    try:
        yield stop
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
