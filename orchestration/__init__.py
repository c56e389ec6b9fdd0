"""heli-cosim: the robust hierarchical controller of a 3-DOF helicopter (Liu, Xi, Zhong,
2014) as FMI 2.0 and FMI 3.0 co-simulation FMUs, and the master that flies them.

This package (the repository's ``orchestration`` folder) is the co-simulation side; the
FMU sources are the subpackage ``heli_cosim.fmus`` (the repository's ``fmus`` folder).
Its subpackages, each importing only those below it (checked by tests/project/test_layers.py):

    cli, api            the command line and the Python API, side by side on top
    validation          can an FMU take a block's place
    campaigns           many runs: Monte Carlo, the gain sweep, compare, Dask
    simulation          the system, SSP, the master, its recorders, one run
    fmi, analysis, building
                        FMU instances of both standards; a run's numbers and figures;
                        building FMUs (ours, others' from sources) and the C toolchain
    errors, cache, version, fmus
                        the one error type, the per-user cache, the version; the blocks

For scripts and notebooks: ``heli_cosim.simulate(...)`` runs what ``heli-cosim run`` runs
and returns its arrays and summary, ``heli_cosim.validate(path, block)`` checks an FMU
as ``heli-cosim validate`` does; ``compare``, ``montecarlo`` and ``sweep`` run those
commands and return their tables as numpy structured arrays; bad input raises
``heli_cosim.HeliCosimError``. The API is imported on first use, so that ``import
heli_cosim`` (and the CLI's start) stays cheap.
"""
from .errors import HeliCosimError
from .version import __version__

__all__ = ["HeliCosimError", "simulate", "validate", "compare", "montecarlo", "sweep",
           "steps", "tune"]


def __getattr__(name):
    if name in ("simulate", "validate"):
        from .api import runs
        return getattr(runs, name)
    if name in ("compare", "montecarlo", "sweep", "steps"):
        from .api import campaigns
        return getattr(campaigns, name)
    if name == "tune":
        from .api import tuning
        return tuning.tune
    raise AttributeError(f"module 'heli_cosim' has no attribute '{name}'")
