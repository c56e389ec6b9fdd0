"""The Python API for scripts and notebooks: ``simulate`` and ``validate`` (``runs``),
``compare``, ``montecarlo`` and ``sweep`` (``campaigns``), their tables as numpy
structured arrays (``tables``). Thin over the same calls the command line makes.

May import: errors, cache, version, fmi, building, system, ssp, master, realtime, output, running, analysis, blocks, helicopter, validation, campaigns, tuning, report
"""
