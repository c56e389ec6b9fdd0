"""Recorders observe the run: each gets the column names once, then one row per recorded
communication point (``time`` and ``<component>.<variable>`` for every output)."""
import csv

import numpy as np


class CsvRecorder:
    """Streams rows to a CSV file and flushes each one, so a run that dies keeps every row
    up to its last good step."""

    def __init__(self, path):
        self.path = path
        self._file = None

    def open(self, columns):
        self._file = open(self.path, "w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(columns)
        self._file.flush()

    def record(self, row):
        self._writer.writerow([v if type(v) is str else repr(v) for v in row])
        self._file.flush()

    def close(self):
        if self._file:
            self._file.close()
            self._file = None


class MemoryRecorder:
    """Keeps the rows in memory for the summary and the figures."""

    def __init__(self):
        self.columns = []
        self.rows = []

    def open(self, columns):
        self.columns = list(columns)

    def record(self, row):
        self.rows.append(row)

    def close(self):
        pass

    def arrays(self):
        if not self.columns:                 # the run failed before its first point
            return {"time": np.zeros(0)}
        try:
            data = np.array(self.rows, dtype=float).reshape(-1, len(self.columns))
        except ValueError:                   # a String column: each column on its own
            return {name: _column([row[i] for row in self.rows])
                    for i, name in enumerate(self.columns)}
        return {name: data[:, i] for i, name in enumerate(self.columns)}


def _column(values):
    """A float array of numbers; an array of str for a String output."""
    if any(isinstance(v, str) for v in values):
        return np.array(values, dtype=str)
    return np.array(values, dtype=float)
