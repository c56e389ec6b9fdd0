"""What every run of a campaign flies and where the runs go: the mission and its options
(``Flight``), the cluster (``Cluster``), both checked before a worker starts, and the cases
flown on Dask with Ctrl-C keeping what is done.
"""
import time
from dataclasses import dataclass, field

from ..analysis.tracking import MISSIONS
from ..building.runnable import prepare
from ..errors import UsageError
from ..master.interrupt import catching_sigint
from ..master.master import checked_coupling
from ..helicopter.runner import (chosen_implementations, given_ticks, isolated, make_system,
                                 multirate, run_times)
from .isolation import DEFAULT_RUN_TIMEOUT
from .worker import Settings


@dataclass
class Flight:
    """The mission every run flies, with the overrides of ``heli-cosim run``:
    ``parameters`` and ``replace`` are "component.variable=value" and "component=path.fmu"
    texts; ``stop_time``, ``step_size`` None for the mission's own; ``native``,
    ``fmi_version``: which of our FMUs fly; ``reuse_instances``: reset the instances
    between runs instead of loading the FMUs again; ``coupling``: "ordered", "jacobi" or "jacobi-ns"
    (master.master); ``allow_ignored_values``: a run goes on where an FMU does not hold
    a value set (otherwise that run is a failed row naming the value); ``isolate``,
    ``call_timeout``: as --isolate and --call-timeout, on every worker; ``clocked``,
    ``component_steps``, ``implementations``, ``ticks``: as --clocked, --step-size NAME=H,
    --implementation and --tick (texts or dicts), on every worker."""
    mission: str = "square"
    rcita: bool = True
    parameters: list = field(default_factory=list)
    replace: list = field(default_factory=list)
    stop_time: float = None
    step_size: float = None
    native: bool = False
    fmi_version: int = 2
    reuse_instances: bool = True
    coupling: str = "ordered"
    allow_ignored_values: bool = False
    isolate: object = None            # components in a process of their own (--isolate)
    call_timeout: float = None        # seconds a call there may take (--call-timeout)
    clocked: bool = False             # the controllers as clocked FMI 3.0 FMUs (--clocked)
    component_steps: dict = field(default_factory=dict)   # multi-rate (--step-size NAME=H)
    implementations: dict = field(default_factory=dict)   # interfaces (--implementation)
    ticks: dict = field(default_factory=dict)   # triggered clocks' ticks (--tick)


@dataclass
class Cluster:
    """Where the runs go: ``workers`` local processes (None: one per core), or the Dask
    scheduler at ``scheduler`` (e.g. tcp://host:8786) instead; ``run_timeout``: seconds of
    wall time a run may take before it is ended as ``timed out`` (isolation)."""
    workers: int = None
    scheduler: str = None
    run_timeout: float = DEFAULT_RUN_TIMEOUT
    tls: tuple = None          # (CA file, certificate, key) for a tls:// scheduler


def prepared(flight, cluster):
    """(Settings, the system's FMU files) for the runs of ``flight``: the mission, the
    overrides, the times and the connections checked before a cluster is started."""
    stop, step = run_times(flight.mission, flight.stop_time, flight.step_size)
    if cluster.workers is not None and cluster.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {cluster.workers}")
    if not cluster.run_timeout > 0:
        raise UsageError(f"--run-timeout must be positive, got {cluster.run_timeout:g}")
    system = make_system(flight.mission, flight.rcita, list(flight.parameters),
                         list(flight.replace), flight.native, flight.fmi_version,
                         clocked=flight.clocked)
    isolated(system, flight.isolate, flight.call_timeout)
    multirate(system, flight.component_steps, step)
    chosen_implementations(system, flight.implementations)
    given_ticks(system, flight.ticks)
    system.check()
    prepare(system)                  # an FMU that cannot run here: refused before the cluster
    settings = Settings(flight.mission, MISSIONS[flight.mission]["code"], stop, step,
                        system.parameters, reuse_instances=flight.reuse_instances,
                        coupling=checked_coupling(flight.coupling),
                        run_timeout=float(cluster.run_timeout),
                        allow_ignored_values=flight.allow_ignored_values,
                        isolated=sorted(system.isolated), call_timeout=flight.call_timeout,
                        component_steps=dict(system.step_sizes),
                        implementations=dict(system.implementations),
                        ticks={n: dict(c) for n, c in system.ticks.items()})
    return settings, system.components


def fly_cases(cases, settings, fmus, cluster, on_result=None, total=None):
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
            done, cpu, timed = run_cases(client, cases, fmus, settings,
                                         interrupted=interrupted, on_result=on_result,
                                         total=total)
        stopped = interrupted.name if interrupted() else False    # (SIGINT, SIGTERM)
    wall = time.perf_counter() - began
    return {"workers": workers, "wall_time_s": wall,
            "runs_per_minute": 60 * done / wall if wall else None,
            "run_cpu_s_mean": cpu / timed if timed else None,
            "interrupted": stopped, "runs_done": done}


