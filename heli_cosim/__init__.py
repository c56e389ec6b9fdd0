"""heli-cosim: robust hierarchical control of a 3-DOF helicopter as FMI 2.0 co-simulation."""
__version__ = "0.1.0"
