"""SSP archives in and out: an archive opened for a run (its FMUs extracted, its parameter
sets applied) and a system written as one (``archive``); a parameter set on its own, an
.ssv file written or read (``write``, ``read``).

May import: errors, cache, version, fmi, building, system
"""
