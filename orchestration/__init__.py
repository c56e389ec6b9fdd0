"""heli-cosim: robust hierarchical control of a 3-DOF helicopter as FMI 2.0 co-simulation.

This package (the repository's ``orchestration`` folder) is the co-simulation side: the
build step for the FMUs, the fmpy master, recorders, the command line. The FMU sources are
the subpackage ``heli_cosim.fmus`` (the repository's ``fmus`` folder).
"""
__version__ = "0.1.0"
