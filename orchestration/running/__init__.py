"""One run of any SSP system, specified once: the run spec (``spec``, its value kinds
``kinds``, the command line's spellings ``texts``), the system set up from it once
(``setup``) and the generic run (``run``: master, recorders, pacing, summary.json with
the spec). It names no block of ours; the helicopter adds its own above.

May import: errors, cache, version, fmi, building, system, ssp, master, realtime, output
"""
