"""The version of heli-cosim: one place, read by the package, its build and the FMUs
descriptions (generationTool)."""
__version__ = "0.1.0"
