"""What a run's arrays say: tracking errors, peaks and steady-state figures, saturation
(``tracking``), the paper's figures (``figures``) and the decimation that keeps a long
run's figure true to its peaks (``decimate``).

Works on numpy arrays and column names only (and writes their figures as JSON takes them, ``jsonable``): no FMU, no FMI.

May import: errors
"""
