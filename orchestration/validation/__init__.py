"""Can an FMU take a block's place: the block's contract (``contract``), its reference
scenario run through the FMU (``references``) and the checks behind ``heli-cosim
validate`` (``validate``).

May import: errors, cache, version, fmi, building, system, ssp, master, realtime, output, running, analysis, blocks, helicopter
"""
