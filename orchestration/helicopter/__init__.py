"""The helicopter above the engine: the paper's loop as a system (``structure``), our FMUs
and the missions flown through them, one run as the command line and the API make it
(``runner``), the loop's recorder and figures (``loop_recorder``, ``series``, ``painter``).

May import: errors, cache, version, fmus, fmi, building, system, ssp, master, realtime, output, running, analysis, blocks
"""
