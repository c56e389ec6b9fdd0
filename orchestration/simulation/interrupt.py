"""Ctrl-C during a run is the user's stop, not an FMU's failure.

Python's own SIGINT handler raises KeyboardInterrupt wherever the main thread is, and
during a run that is mostly inside a Python FMU's doStep (pythonfmu runs the FMU's code in
this interpreter), which reports it as its own failure (``plant: doStep failed ...
KeyboardInterrupt()``) and may go into an error state in which its instance cannot be
freed. So the command line installs, for the run, a handler that only raises a flag; the
master looks at it after every step of its Python loop and after every chunk (500 rows) of
its compiled loop, where a signal is only seen once the chunk returns to Python, and ends
the run there: results kept, instances freed, exit 130. An FMU error that names
KeyboardInterrupt (the default handler, e.g. a script's run) counts as an interruption too.
"""
import contextlib
import signal
import threading


def is_interruption(message):
    """Whether an FMU's failure is a KeyboardInterrupt raised inside its Python code."""
    return "KeyboardInterrupt" in message


@contextlib.contextmanager
def catching_sigint():
    """``with catching_sigint() as interrupted:`` ``interrupted()`` tells whether SIGINT
    arrived since; Python's handler is back afterwards. Off the main thread (where no
    handler can be installed) nothing is caught and ``interrupted()`` stays False."""
    flag = []
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    previous = signal.signal(signal.SIGINT, lambda number, frame: flag.append(number))
    try:
        yield lambda: bool(flag)
    finally:
        signal.signal(signal.SIGINT, previous)
