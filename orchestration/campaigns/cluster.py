"""Campaigns on Dask: a local cluster of worker processes, or an existing scheduler.

pythonfmu FMUs share one interpreter per process (and its GIL), so worker *threads* would
not run FMUs in parallel: the local cluster has one single-threaded worker process per
core by default. A scheduler address (``--scheduler tcp://host:8786``) moves the same
campaign to a cluster; its workers need heli-cosim installed, nothing else: the FMUs are
built once here and shipped in a worker plugin, which the scheduler hands to every worker,
also to one that joins later; each worker writes them to a temporary folder once and
keeps its instances between runs. (A broadcast ``scatter`` of the FMU bytes hung in the
workers' transfers here, in a process that had run a cluster before.)
"""
import hashlib
import itertools
import os
import shutil
import sys
import tempfile
import time
from concurrent.futures import CancelledError
from contextlib import contextmanager

from distributed.diagnostics.plugin import WorkerPlugin

from ..errors import HeliCosimError, UsageError
from .isolation import evaluate_batch, forget_fmus, receive_fmus


class ClusterLost(HeliCosimError, RuntimeError):
    """The scheduler went away part way: the runs not done are not rows (they are not
    the runs' failures), so that --resume flies them. A HeliCosimError for a script (the
    campaign failed part way); the command line says so in one line, exit 1."""


class ClusterUnreachable(HeliCosimError):
    """The scheduler given cannot be reached, or refused us (TLS)."""


class FmuPlugin(WorkerPlugin):
    """Carries one campaign's FMUs to every worker."""

    def __init__(self, blobs, key):
        self.blobs, self.key = blobs, key
        self.name = f"heli-cosim-fmus-{key}"

    def setup(self, worker):
        receive_fmus(self.key, self.blobs)

    def teardown(self, worker):
        forget_fmus(self.key)


def security_of(tls):
    """Dask's Security for ``tls`` = (CA file, certificate, key), all or none; None (no
    files given): Dask's own configuration, distributed.comm.tls.*, applies."""
    if tls is None or not any(tls):
        return None
    from distributed.security import Security
    names = ("--tls-ca-file", "--tls-cert", "--tls-key")
    if not all(tls):
        raise UsageError(f"{', '.join(names)} go together; missing: "
                         f"{', '.join(n for n, f in zip(names, tls) if not f)}")
    for name, path in zip(names, tls):
        if not os.path.isfile(path):
            raise UsageError(f"{name} {path}: no such file")
    ca, cert, key = map(str, tls)
    return Security(tls_ca_file=ca, tls_client_cert=cert, tls_client_key=key,
                    require_encryption=True)


@contextmanager
def dask_client(workers=None, scheduler=None, tls=None):
    """A distributed Client: to ``scheduler`` if given (a tls:// one with the
    certificates ``tls``, security_of), else on a new local cluster of ``workers``
    single-threaded processes (default: one per core). A scheduler that cannot be reached
    or refuses us is one line naming it, not Dask's traceback."""
    from dask.distributed import Client
    if scheduler:
        security = security_of(tls)
        try:
            client = Client(scheduler, timeout="20s",
                            **({"security": security} if security else {}))
        except (OSError, ValueError, TypeError) as error:
            hint = "" if security else ("; a tls:// scheduler needs --tls-ca-file, "
                                        "--tls-cert and --tls-key (or Dask's "
                                        "distributed.comm.tls.* configuration)")
            first = str(error).strip().splitlines()[0] if str(error).strip() else \
                type(error).__name__
            raise ClusterUnreachable(f"--scheduler {scheduler}: cannot connect: "
                                     f"{first}{hint}") from None
        cluster = None
    else:
        n = workers or os.cpu_count() or 1
        if n < 1:
            raise UsageError(f"--workers must be at least 1, got {n}")
        scratch = tempfile.mkdtemp(prefix="heli_cosim_cluster_")
        cluster = local_cluster(n, scratch)
        client = Client(cluster)
        try:
            client.wait_for_workers(n, timeout=WORKERS_START_S)
        except (TimeoutError, OSError) as error:
            client.close()
            cluster.close()
            shutil.rmtree(scratch, ignore_errors=True)
            raise HeliCosimError(
                f"local Dask workers: {len(client.nthreads())} of {n} started within "
                f"{WORKERS_START_S:g} s ({type(error).__name__}: {error}); each is "
                f"'{sys.executable} -m dask spec': run it to see why") from None
    try:
        yield client
    finally:
        with _quiet_close():
            client.close()
            if cluster is not None:
                cluster.close()              # (its processes killed, their children too)
                shutil.rmtree(scratch, ignore_errors=True)


@contextmanager
def _quiet_close():
    """Dask's own INFO lines while a cluster closes kept off the user's terminal: its
    scheduler logs each worker's connection closed by the close itself, with a
    traceback ("Batched Comm Closed ... CommClosedError"), when the close kills a worker
    before the connection ends."""
    import logging
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(max(level, logging.WARNING))
    try:
        yield
    finally:
        logger.setLevel(level)


def fmu_payload(paths):
    """{block: (file name, bytes)} and a key naming exactly these FMUs."""
    blobs = {block: (path.name, path.read_bytes()) for block, path in paths.items()}
    digest = hashlib.sha256()
    for block in sorted(blobs):
        digest.update(block.encode() + blobs[block][0].encode() + blobs[block][1])
    return blobs, digest.hexdigest()[:16]


def run_cases(client, cases, fmu_paths, settings, progress=True, interrupted=None,
              on_result=None, batch=None, total=None):
    """Run every case (any iterable, read as it goes) on the cluster; ``on_result(result)``
    is told of each (row, trajectory, seconds) as it finishes (the journal writes its
    row); nothing of a run is kept here after that, so the client's memory does not grow
    with the runs. Returns (runs done, their CPU seconds summed, how many had a time).

    The cases go in tasks of ``batch`` runs (default: one at first, then as many as take
    about TASK_SECONDS by the runs' mean time so far, at most BATCH, fewer where few cases
    are left a worker: a short native run is then not dwarfed by a task's cost, nor a long
    run's campaign slowed at its end); at most IN_FLIGHT tasks a worker thread are in
    flight (the threads counted again every RECOUNT seconds, for workers that join or
    leave), the next submitted as one finishes. A case that fails is a row with status
    'failed' and its message; the others go on. ``interrupted()``, if given, is asked
    after every finished task: True cancels the tasks not yet done (the runs done are
    kept). A scheduler lost part way raises ClusterLost. At the end the FMU plugin is
    unregistered: a cluster that outlives the campaign keeps none of its FMUs.
    ``total``: the number of cases, for the progress bar and the batch size, where
    ``cases`` has no len()."""
    from dask.distributed import as_completed
    blobs, key = fmu_payload(fmu_paths)
    plugin = FmuPlugin(blobs, key)
    client.register_plugin(plugin)
    slots = [threads(client), time.monotonic() + RECOUNT]
    total = len(cases) if total is None else total
    size = [batch or 1]
    batches = _batches(cases, size)
    bar = _bar(total) if progress else None
    done, cpu_s, timed = 0, 0.0, 0
    pending = as_completed()
    futures = {}

    def submit():
        """Tasks submitted until IN_FLIGHT a worker thread are in flight."""
        if time.monotonic() >= slots[1]:
            slots[:] = threads(client), time.monotonic() + RECOUNT
        while len(futures) < IN_FLIGHT * slots[0]:
            group = next(batches, None)
            if group is None:
                return
            future = client.submit(evaluate_batch, group, settings, key, pure=False)
            futures[future] = group
            pending.add(future)

    submit()
    try:
        for future in pending:
            group = futures.pop(future)
            try:
                results = future.result()
                future.release()              # held here now: no recomputation if lost
            except CancelledError as error:   # not by us: the scheduler was lost
                raise ClusterLost(f"the campaign lost its Dask cluster ({error}); the runs "
                                  f"done are kept: --resume flies the rest") from None
            except Exception as error:        # the task broke, or its workers kept dying
                message = " ".join(f"{type(error).__name__}: {error}".split())
                results = [(dict(case.row(), status="failed", error=message), None,
                            float("nan")) for case in group]
            for result in results:
                if on_result is not None:
                    on_result(result)
                done += 1
                if result[2] == result[2]:
                    cpu_s, timed = cpu_s + result[2], timed + 1
            if not batch and timed:
                left = max(0, total - done) // (IN_FLIGHT * slots[0])
                size[0] = max(1, min(BATCH, int(TASK_SECONDS * timed / cpu_s) if cpu_s else BATCH,
                                     left))
            if bar is not None:
                bar.update(len(results))
            if interrupted is not None and interrupted():
                client.cancel(list(futures))
                break
            submit()
    finally:
        if bar is not None:
            bar.close()
        try:
            client.unregister_worker_plugin(plugin.name)
        except Exception:                     # (the cluster gone, or already without it)
            pass
    return done, cpu_s, timed


def threads(client):
    """The worker threads of the cluster now (at least 1: tasks wait for a worker)."""
    return max(1, sum(client.nthreads().values()))


WORKERS_START_S = 60   # s: local workers that have not joined by then will not
BATCH = 16           # runs a task at most
TASK_SECONDS = 0.5   # what a task's runs should take: Dask's cost a task is ~1-5 ms
IN_FLIGHT = 3        # tasks a worker thread submitted at once: queued ahead, bounded
RECOUNT = 2.0        # s: how often the worker threads are counted again


def _batches(cases, size):
    """Groups of ``size[0]`` cases (read when each group is made)."""
    cases = iter(cases)
    while True:
        group = list(itertools.islice(cases, size[0]))
        if not group:
            return
        yield group


def _bar(total):
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc="runs", unit="run")


def local_cluster(n, scratch):
    """A scheduler in this process and ``n`` single-threaded workers, each in a process
    started as a command of its own (``python -m dask spec``), not by multiprocessing from
    this one: a spawned process re-imports the caller's main module, which, in a script
    without an ``if __name__ == "__main__":`` guard, starts the campaign again inside the
    worker (Dask's "bootstrapping phase" error, "Nanny failed to start"). Each worker
    keeps its nanny, which restarts it where an FMU kills it. The workers' folders (Dask's
    and our runners', isolation.Runner) lie in ``scratch``, which the caller removes
    after the cluster's close: that kills the workers and their children outright, so
    that none of them can clean up after itself."""
    from distributed import Scheduler, SpecCluster
    from distributed.deploy.subprocess import SubprocessWorker
    worker = {"cls": SubprocessWorker,
              "options": {"worker_kwargs": {"nthreads": 1, "silence_logs": 40,
                                            "local_directory": str(scratch)}}}
    return SpecCluster(workers={i: worker for i in range(n)}, worker=worker,
                       scheduler={"cls": Scheduler, "options": {"dashboard_address": ":0"}},
                       silence_logs=40)
