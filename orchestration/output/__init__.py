"""What a run writes: recorders that observe it (``recorders``: results.csv streamed, rows
in memory) and the compiled CSV formatter (``csvformat``).

May import: errors, cache, version, fmi, building, realtime
"""
