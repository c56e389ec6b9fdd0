"""heli-cosim: robust hierarchical control of a 3-DOF helicopter as FMI 2.0 co-simulation.

This package (the repository's ``orchestration`` folder) is the co-simulation side: the
build step for the FMUs, the fmpy master, recorders, the command line. The FMU sources are
the subpackage ``heli_cosim.fmus`` (the repository's ``fmus`` folder).

For scripts and notebooks: ``heli_cosim.simulate(...)`` runs what ``heli-cosim run`` runs
and returns its arrays and summary, ``heli_cosim.validate(path, block)`` checks an FMU
as ``heli-cosim validate`` does; ``compare``, ``montecarlo`` and ``sweep`` run those
commands and return their tables as numpy structured arrays; bad input raises
``heli_cosim.HeliCosimError``. The
API is imported on first use, so that ``import heli_cosim`` (and the CLI's start) stays
cheap.
"""
from .errors import HeliCosimError

__version__ = "0.1.0"
__all__ = ["HeliCosimError", "simulate", "validate", "compare", "montecarlo", "sweep"]


def __getattr__(name):
    if name in ("simulate", "validate"):
        from . import api
        return getattr(api, name)
    if name in ("compare", "montecarlo", "sweep"):
        from . import api_campaigns
        return getattr(api_campaigns, name)
    raise AttributeError(f"module 'heli_cosim' has no attribute '{name}'")
