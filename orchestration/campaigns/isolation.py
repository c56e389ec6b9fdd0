"""Each campaign run in a process of its own on the worker, so that an FMU that crashes its
process (SIGSEGV, abort, exit) or hangs costs one row, not the worker or the campaign.

The worker keeps one runner process (``python -m heli_cosim.campaigns.isolation``) with
the FMUs loaded and their instances kept between runs, and hands it one case at a time
over a pipe. A runner that dies is started again and the case tried once more (in case
it died of something else); a second death is a ``crashed`` row naming how it died and
the simulated time the run had reached. A case past ``run_timeout`` seconds of wall time
is a ``timed out`` row with the simulated time reached, and its runner is killed and
replaced. What was under way (the point, the component, the FMI call) the master keeps in
a stepper.Watch in a small file both processes map (SHARED), before every call, in its
Python loop and its compiled one alike; the runner writes the step and the components'
names and FMI versions beside it once.

Both live in one temporary folder per runner (in the Dask worker's folder), with the
FMUs the runner process writes: the worker removes it when it closes the runner; a
runner process whose worker has gone without closing it removes it itself before it
ends; where Dask's local cluster kills the workers and the runners at once, dask_client
removes the workers' folders, ours inside them.
"""
import math
import mmap
import os
import pickle
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from ..master.stepper import CALL_GET, CALL_SET, CALL_STEP, Watch, fmi_function
from .worker import Evaluator

DEFAULT_RUN_TIMEOUT = 600.0       # s of wall time: a hung run ends in minutes, not never
_HEADER = struct.Struct("<Q")
SHARED = 4096                     # the Watch (16 bytes), the step (double) at 16, names at 32
WATCH = "watch"                   # the shared file's name in the runner's folder


def _send(stream, message):
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(data)) + data)
    stream.flush()


def _receive(stream):
    head = stream.read(_HEADER.size)
    if len(head) < _HEADER.size:
        raise EOFError
    size = _HEADER.unpack(head)[0]
    data = stream.read(size)
    if len(data) < size:
        raise EOFError
    return pickle.loads(data)


class Runner:
    """The worker's side: ``run(case)`` -> (row, trajectory, seconds, fatal)."""

    def __init__(self, fmu_blobs, settings, run_timeout=DEFAULT_RUN_TIMEOUT):
        self.blobs, self.settings, self.run_timeout = fmu_blobs, settings, run_timeout
        self.process = None
        self.folder = Path(tempfile.mkdtemp(prefix="heli_cosim_runner_", dir=_scratch()))
        watch = self.folder / WATCH
        watch.write_bytes(bytes(SHARED))
        with open(watch, "r+b") as f:
            self.progress = mmap.mmap(f.fileno(), SHARED)
        self.watch = Watch.from_buffer(self.progress, 0)     # the runner's master writes it

    def _start(self):
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "heli_cosim.campaigns.isolation", str(self.folder)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, start_new_session=True)
        _send(self.process.stdin, (self.blobs, self.settings))

    def _reached(self):
        """What the run was doing: "in plant's fmi2DoStep at t = 0.5 s", or less."""
        k, component, call = self.watch.k, self.watch.component, self.watch.call
        h = struct.unpack_from("<d", self.progress, 16)[0]
        names = bytes(self.progress[32:]).split(b"\0\0")[0].decode(errors="replace")
        names = [n.split(":") for n in names.split("\0") if n]
        if k < 0 or not h:
            return "before the first communication point"
        where = f"at t = {k * h:g} s"
        if 0 <= component < len(names) and call in (CALL_GET, CALL_SET, CALL_STEP):
            name, version = names[component]
            where = f"in {name}'s {fmi_function(int(version), call)} {where}"
        return where

    def _end(self):
        if self.process is not None:
            if self.process.poll() is None:
                self.process.kill()
            self.process.wait()
            for stream in (self.process.stdin, self.process.stdout):
                try:
                    stream.close()
                except OSError:
                    pass
            self.process = None

    def close(self):
        self._end()
        del self.watch                       # (no view of the map may outlive it)
        self.progress.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def run(self, case):
        deaths = []
        while True:
            if self.process is None or self.process.poll() is not None:
                self._end()
                self._start()
            self.watch.k, self.watch.component, self.watch.call = -1, -1, 0
            began = time.monotonic()
            try:
                _send(self.process.stdin, case)
                ready, _, _ = select.select([self.process.stdout], [], [], self.run_timeout)
                if not ready:
                    reached = self._reached()
                    self._end()
                    return (dict(case.row(), status="timed out",
                                 error=f"no result within {self.run_timeout:g} s of wall time;"
                                       f" it hung {reached}"),
                            None, time.monotonic() - began, False)
                row, trajectory, seconds, fatal = _receive(self.process.stdout)
            except (EOFError, BrokenPipeError, OSError):
                reached = self._reached()
                code = self.process.wait()
                self._end()
                deaths.append(f"{_how(code)} {reached}")
                if len(deaths) == 2:
                    return (dict(case.row(), status="crashed",
                                 error=f"the run's process died, twice: {deaths[0]}; then "
                                       f"in a new process {deaths[1]}"),
                            None, math.nan, False)
                continue
            if fatal:                   # no FMU of that process may be called again
                self._end()
            return row, trajectory, seconds, False


_FMUS = {}            # on a worker: campaign key -> FMU blobs (from the worker plugin)
_RUNNERS = {}         # (worker thread, campaign key, settings) -> isolation.Runner


def receive_fmus(key, blobs):
    _FMUS[key] = blobs


def forget_fmus(key):
    """The campaign's plugin unregistered: its FMUs no longer kept (a runner that has
    them goes on until the next campaign on its thread replaces it)."""
    _FMUS.pop(key, None)


def evaluate_batch(cases, settings, key):
    """Entry point on a worker: one runner process per campaign and worker thread, kept
    between runs and tasks, which runs the cases one after the other (isolation.Runner: a
    crash or a hang of an FMU costs a row, not this worker nor the rest of the batch).
    A worker of several threads (``dask worker``'s default is one a core) has a runner for
    each: a runner's pipe carries one case at a time. Returns [(row, trajectory,
    seconds)]; a runner whose FMU went fatal is replaced by the Runner itself."""
    thread = threading.get_ident()
    runner = _RUNNERS.get((thread, key, repr(settings)))
    if runner is None:
        if key not in _FMUS:
            raise RuntimeError(f"this worker has not received the FMUs of campaign {key}")
        for old in [old for old in _RUNNERS if old[0] == thread]:
            _RUNNERS.pop(old).close()
        runner = Runner(_FMUS[key], settings, settings.run_timeout)
        _RUNNERS[(thread, key, repr(settings))] = runner
    return [runner.run(case)[:3] for case in cases]


def _scratch():
    """The Dask worker's own folder (None: not on a worker: the system's temporary one):
    removed with the worker's other files, by Dask or by dask_client for a local cluster."""
    try:
        from distributed import get_worker
        return get_worker().local_directory
    except (ImportError, ValueError, AttributeError):
        return None


def _how(code):
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


def main(folder):
    """The runner process (in the runner's ``folder``): the FMUs and settings, then
    cases, one result each."""
    import faulthandler
    faulthandler.enable()                    # a crash's Python traceback on stderr
    parent, folder = os.getppid(), Path(folder)

    def orphaned():                          # the worker gone (killed, shut down): end too,
        while os.getppid() == parent:        # even inside an FMU that hangs, and leave
            time.sleep(1.0)                  # nothing behind
        shutil.rmtree(folder, ignore_errors=True)
        os._exit(0)
    threading.Thread(target=orphaned, daemon=True).start()
    stdin = sys.stdin.buffer
    stdout = os.fdopen(os.dup(1), "wb")      # the pipe; file descriptor 1 goes to stderr,
    os.dup2(2, 1)                            # so that an FMU's prints (C or Python) cannot
    sys.stdout = sys.stderr                  # corrupt it
    with open(folder / WATCH, "r+b") as f:
        shared = mmap.mmap(f.fileno(), SHARED)
    watch = Watch.from_buffer(shared, 0)
    blobs, settings = _receive(stdin)
    evaluator = Evaluator(blobs, settings, watch, folder=folder / "fmus")
    names = "\0".join(f"{name}:{str(evaluator.system.description(name).fmiVersion)[0]}"
                      for name in evaluator.system.components).encode()
    shared[32:32 + len(names) + 2] = names + b"\0\0"

    try:
        while True:
            try:
                case = _receive(stdin)
            except EOFError:
                return
            struct.pack_into("<d", shared, 16, case.step_size or settings.step_size)
            row, trajectory, seconds = evaluator(case)
            _send(stdout, (row, trajectory, seconds, evaluator.fatal))
            if evaluator.fatal:
                return
    finally:
        evaluator.close()


if __name__ == "__main__":
    main(sys.argv[1])
