"""Tuning the controllers for a plant: the design variables and the paper's structure as
constraints (``design``), the requirements on a run's figures (``requirements``), the
nominal gains estimated from an experiment (``identify``), the optimizer behind one
interface (``search``), and the search flown on the campaign machinery (``tune``).

May import: errors, cache, version, fmi, building, system, ssp, master, realtime, output, running, analysis, blocks, helicopter, campaigns
"""
