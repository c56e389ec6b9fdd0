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
import os
import sys
import time
from contextlib import contextmanager

from distributed.diagnostics.plugin import WorkerPlugin

from .isolation import evaluate, receive_fmus


class FmuPlugin(WorkerPlugin):
    """Carries one campaign's FMUs to every worker."""

    def __init__(self, blobs, key):
        self.blobs, self.key = blobs, key
        self.name = f"heli-cosim-fmus-{key}"

    def setup(self, worker):
        receive_fmus(self.key, self.blobs)


@contextmanager
def dask_client(workers=None, scheduler=None):
    """A distributed Client: to ``scheduler`` if given, else on a new local cluster of
    ``workers`` single-threaded processes (default: one per core)."""
    from dask.distributed import Client, LocalCluster
    if scheduler:
        client = Client(scheduler, timeout="20s")
        cluster = None
    else:
        n = workers or os.cpu_count() or 1
        if n < 1:
            raise ValueError(f"--workers must be at least 1, got {n}")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=40)
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def fmu_payload(paths):
    """{block: (file name, bytes)} and a key naming exactly these FMUs."""
    blobs = {block: (path.name, path.read_bytes()) for block, path in paths.items()}
    digest = hashlib.sha256()
    for block in sorted(blobs):
        digest.update(block.encode() + blobs[block][0].encode() + blobs[block][1])
    return blobs, digest.hexdigest()[:16]


def run_cases(client, cases, fmu_paths, settings, progress=True, interrupted=None,
              on_result=None):
    """Run every case on the cluster; returns [(row, trajectory, seconds)] in run order;
    ``on_result(result)`` is told of each as it finishes (the journal writes its row).
    A case that fails is a row with status 'failed' and its message; the others go on.
    ``interrupted()``, if given, is asked after every finished run: True cancels the runs
    not yet done, and only the runs done are returned (in run order)."""
    from dask.distributed import as_completed
    blobs, key = fmu_payload(fmu_paths)
    client.register_plugin(FmuPlugin(blobs, key))
    futures = {client.submit(evaluate, case, settings, key, pure=False): case
               for case in cases}
    bar = _bar(len(cases)) if progress else None
    results = {}
    try:
        for future in as_completed(list(futures)):
            case = futures.pop(future)
            try:
                row, trajectory, seconds, retire = future.result()
                results[case.run] = (row, trajectory, seconds)
                future.release()              # held here now: no recomputation if lost
                if retire:                    # an FMU went fatal in that process: end it
                    _forgotten(client, future.key)
                    client.run(_end_process, workers=[retire], wait=False)
            except Exception as error:        # the worker itself died or the task broke
                row = dict(case.row(), status="failed",
                           error=" ".join(f"{type(error).__name__}: {error}".split()))
                results[case.run] = (row, None, float("nan"))
            if on_result is not None:
                on_result(results[case.run])      # (it keeps the trajectory, on disk)
                row, _, seconds = results[case.run]
                results[case.run] = (row, None, seconds)
            if bar is not None:
                bar.update(1)
            if interrupted is not None and interrupted():
                client.cancel(list(futures))
                break
    finally:
        if bar is not None:
            bar.close()
    return [results[case.run] for case in cases if case.run in results]


def _forgotten(client, key, seconds=10.0):
    """Wait until the scheduler has forgotten ``key`` (released above): a worker that ends
    while it still holds the key would make the scheduler compute it again elsewhere,
    and so run the fatal case on a second process."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if not client.run_on_scheduler(_knows, key):
            return
        time.sleep(0.02)


def _knows(key, dask_scheduler=None):
    return key in dask_scheduler.tasks


async def _end_process():
    """Run on a worker whose FMU went fatal: the process ends; its nanny starts anew."""
    os._exit(70)


def _bar(total):
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc="runs", unit="run")
