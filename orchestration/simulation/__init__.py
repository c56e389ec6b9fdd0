"""The system and its run: the system (components, connections, parameters: ``system``),
SSP archives in and out (``ssp``), the master that steps it (``master``, its compiled hot
path ``stepper``), the recorders that observe it (``recorders``, ``series``,
``csvformat``, ``painter``), real-time pacing, Ctrl-C, and one run put together the way
the command line and the API both do it (``runner``).

May import: errors, cache, version, fmi, analysis, building
"""
