"""Real time: pacing a run to the wall clock (``pacing``), the loop's thread isolated
(``isolation``: priority, CPU, memory), the late periods' causes (``lateness``) and their
figure (``pacing_figure``).

May import: errors, cache, version, fmi, building, master
"""
