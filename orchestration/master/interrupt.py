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
SIGINT, 143 for SIGTERM). A second SIGTERM ends the process at once, by its default
action, as an operator who sends it twice expects (a watcher thread sees it at once, even
while the main thread is inside a compiled chunk). An FMU error that names KeyboardInterrupt (the
default handler, e.g. a script's run) counts as an interruption too.
"""
import contextlib
import os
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


def _watch(read_end, stop):
    """The watcher thread: Python runs a signal's handler only between bytecodes of the
    main thread, which may be inside a compiled chunk or an FMU's call for a while; the
    interpreter's C handler writes each signal's number to the wakeup pipe at once, so a
    second SIGTERM ends the process here, by the default action, without waiting."""
    terms = 0
    while True:
        try:
            data = os.read(read_end, 64)
        except OSError:
            return
        if not data:
            return
        for number in data:
            if number in CAUGHT and stop.number is None:
                stop.number = number
            if number == signal.SIGTERM:
                terms += 1
                if terms > 1:
                    _die(signal.SIGTERM)


def _die(number):
    """The default action of ``number`` now, from any thread (libc's signal(), as
    Python's own may only be called from the main thread)."""
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    libc.signal.restype = ctypes.c_void_p
    libc.signal.argtypes = [ctypes.c_int, ctypes.c_void_p]
    libc.signal(number, None)                    # SIG_DFL
    os.kill(os.getpid(), number)


@contextlib.contextmanager
def catching_sigint(then_ignore=False):
    """``with catching_sigint() as interrupted:`` ``interrupted()`` tells whether SIGINT
    or SIGTERM arrived since (``interrupted.name`` which); the previous handlers are back
    afterwards, or with ``then_ignore`` (a command whose work is done, that only exits)
    SIGTERM ignored from then on: a SIGTERM after the results are whole changes nothing.
    Off the main thread (where no handler can be installed) nothing is caught and
    ``interrupted()`` stays False."""
    stop = Stop()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)
    try:
        wakeup = signal.set_wakeup_fd(write_end, warn_on_full_buffer=False)
    except ValueError:                           # (an embedding that forbids it)
        wakeup = None
    watcher = threading.Thread(target=_watch, args=(read_end, stop), daemon=True,
                               name="signal watcher")
    watcher.start()
    previous = {number: signal.signal(number, stop.caught) for number in CAUGHT}
    try:
        yield stop
    finally:
        if then_ignore:
            previous[signal.SIGTERM] = signal.SIG_IGN
        for number, handler in previous.items():
            signal.signal(number, handler)
        if wakeup is not None:
            signal.set_wakeup_fd(wakeup)
        os.close(write_end)                      # the watcher reads its end and ends
        watcher.join()
        os.close(read_end)
