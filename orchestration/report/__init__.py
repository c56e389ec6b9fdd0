"""The report of a run's or a campaign's folder: one self-contained HTML page beside the
results (``write``: ``heli-cosim report OUT``, ``--report``, ``Result.report()``), read
from the files the run wrote (``folders``), laid out as the model and data blobs of the
page with uPlot inlined (``page``, ``assets/``), and the live view of a paced run
(``live``, whose threads keep off an isolated loop's CPU). docs/usage.md, "The report".

May import: errors, cache, version, analysis, realtime
"""
