"""What every run of a campaign flies and where the runs go: the spec of the run (a
FlightSpec, the same as ``heli-cosim run``'s) made into the Runs the workers are given,
the cluster (``Cluster``), both checked before a worker starts, and the cases flown on
Dask with Ctrl-C keeping what is done.
"""
import time
from dataclasses import dataclass, replace

from ..errors import UsageError
from ..master.interrupt import catching_sigint
from ..running.run import checked
from ..running.setup import Setup, prepared as set_up, values_given
from ..helicopter.runner import make_system, run_times
from ..helicopter.spec import FlightSpec
from .isolation import DEFAULT_RUN_TIMEOUT
from .worker import Runs

# what one run of ``heli-cosim run`` can be that a campaign's runs are not: (the key, why)
NOT_IN_A_CAMPAIGN = (("system", "a campaign flies our loop, not an archive"),
                     ("real_time", "a campaign's runs are not paced"),
                     ("live_view", "a campaign's runs are not served live"),
                     ("record", "a campaign keeps figures per run, not rows"),
                     ("solve_together", "a campaign's workers integrate each FMU alone"))


@dataclass(frozen=True)
class Cluster:
    """Where the runs go: ``workers`` local processes (None: one per core), or the Dask
    scheduler at ``scheduler`` (e.g. tcp://host:8786) instead; ``run_timeout``: seconds of
    wall time a run may take before it is ended as ``timed out`` (isolation);
    ``reuse_instances``: reset a worker's instances between runs instead of loading the
    FMUs again."""
    workers: int = None
    scheduler: str = None
    run_timeout: float = DEFAULT_RUN_TIMEOUT
    tls: tuple = None          # (CA file, certificate, key) for a tls:// scheduler
    reuse_instances: bool = True


def prepared(spec, cluster):
    """(Runs, the system's FMU files) for the runs of ``spec`` (a FlightSpec; its
    output_dir is the campaign's folder): the mission, the overrides, the times and the
    connections checked, the system set up once, before a cluster is started."""
    for key, why in NOT_IN_A_CAMPAIGN:
        value = getattr(spec, key)
        if value is not None and value is not False and value != ():   # (live_view 0 too)
            raise UsageError(f"{key}: {why}")
    mission = spec.mission or "square"
    stop, step = run_times(mission, spec.stop_time, spec.step_size)
    if cluster.workers is not None and cluster.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {cluster.workers}")
    if not cluster.run_timeout > 0:
        raise UsageError(f"--run-timeout must be positive, got {cluster.run_timeout:g}")
    checked(spec)
    system = make_system(mission, spec.rcita is not False, values_given(spec), spec.replace,
                         spec.native, spec.fmi_version, clocked=spec.clocked)
    set_up(system, spec, step)
    runs = Runs(replace(spec, mission=mission, stop_time=stop, step_size=step),
                Setup.of(system), cluster.reuse_instances, float(cluster.run_timeout))
    return runs, system.components


def manifest_of(spec, cluster):
    """What a campaign's journal keeps of its runs, for --resume to check."""
    keys = {k: v for k, v in spec.as_dict().items() if k != "output_dir"}   # (a copy moves)
    return {"spec": keys, "reuse_instances": cluster.reuse_instances}


def fly_cases(cases, runs, fmus, cluster, on_result=None, total=None):
    """The cases (any iterable; ``total`` their number where it has no len()) on the
    cluster, each result told to ``on_result(result)`` as it finishes (the journal), none
    kept here: returns the timing. Ctrl-C (or SIGTERM) cancels the runs not yet done: the
    runs done are kept, the cluster is shut down as always, and ``interrupted`` in the
    timing names the signal (False where none came)."""
    began = time.perf_counter()
    from .cluster import dask_client, run_cases      # (Dask only where it is used)
    with catching_sigint() as interrupted:
        with dask_client(cluster.workers, cluster.scheduler, cluster.tls) as client:
            workers = len(client.nthreads())
            done, cpu_s, timed = run_cases(client, cases, fmus, runs,
                                         interrupted=interrupted, on_result=on_result,
                                         total=total)
        stopped = interrupted.name if interrupted() else False    # (SIGINT, SIGTERM)
    wall = time.perf_counter() - began
    return {"workers": workers, "wall_time_s": wall,
            "runs_per_minute": 60 * done / wall if wall else None,
            "run_cpu_s_mean": cpu_s / timed if timed else None,
            "interrupted": stopped, "runs_done": done}


