"""The ``heli-cosim`` command line (``main``; the campaign commands in ``campaigns``):
parses the arguments, calls the layers below, prints, and turns every error into one line
and a non-zero exit.

May import: errors, cache, version, fmi, building, system, ssp, master, realtime, output, running, analysis, blocks, helicopter, validation, campaigns, tuning, report
"""
