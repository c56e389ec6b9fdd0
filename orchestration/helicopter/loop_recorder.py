"""The paper's loop observed as it flies: a recorder that keeps the tracking summary and the
figures' series of the helicopter's columns, bounded in memory."""
from operator import itemgetter

import numpy as np

from ..analysis.tracking import MOTOR_COLUMNS, SummaryAccumulator
from .series import OPTIONAL_COLUMNS, FigureSeries


class LoopRecorder:
    """The summary and the figures' series of the paper's loop, in memory that does not grow
    with the run's length: it copies the loop's Real columns of each row (by name; other
    columns, of any type, are not read), and every ``chunk`` rows hands them as arrays to a
    SummaryAccumulator and a FigureSeries, so the per-row cost stays a tuple and an append.

    A system without the loop's columns is not analysable: nothing is recorded, and
    report() is empty. The motor saturation time needs v_limits and the voltage columns."""

    def __init__(self, mission, v_limits=None, chunk=5000, stops=None, rows=None):
        # (chunks of 5000 rows: a 200 s native run's summary and figure series in 5 calls,
        # 13 ms, where 1000-row chunks took 50 ms, as long as the run's loop itself)
        self.mission, self.v_limits, self.chunk, self.stops = mission, v_limits, chunk, stops
        self.expected_rows = rows                   # the rows to come, where known
        self.analysable = False
        self.summary = SummaryAccumulator(mission)
        self.series = FigureSeries()
        self._pick, self._rows = None, []
        self._blocks, self._block_rows = [], 0      # arrays from record_rows

    def open(self, columns):
        columns = list(columns)
        limits = self.v_limits if all(c in columns for c in MOTOR_COLUMNS) else None
        self.summary = SummaryAccumulator(self.mission, limits, self.stops)
        self.series = FigureSeries(extra=[c for c in OPTIONAL_COLUMNS if c in columns],
                                   rows=self.expected_rows)
        self._names = list(dict.fromkeys(self.summary.columns + self.series.columns))
        self.analysable = all(name in columns for name in self._names)
        self._indices = [columns.index(n) for n in self._names] if self.analysable else []
        self._pick = itemgetter(*self._indices) if self.analysable else None
        self._rows, self._blocks, self._block_rows = [], [], 0

    def record(self, row):
        if self._pick is None:
            return
        rows = self._rows
        rows.append(self._pick(row))
        if len(rows) >= self.chunk:
            self._flush()

    def record_rows(self, rows):
        """A block of rows (the compiled loop's chunk), as arrays, cut into the same chunks
        as row by row (so the figures are the same to the last bit)."""
        if self._pick is None:
            return
        picked = rows[:, self._indices]
        while len(picked):
            buffered = len(self._rows) + self._block_rows
            room = self.chunk - buffered
            if self._rows:                              # rows recorded one by one first
                self._blocks.insert(0, np.array(self._rows, dtype=float))
                self._block_rows, self._rows = buffered, []
            self._blocks.append(picked[:room])
            self._block_rows += len(picked[:room])
            picked = picked[room:]
            if self._block_rows >= self.chunk:
                self._flush()

    def close(self):
        if self.analysable:
            self._flush()

    def _flush(self):
        if self._rows or self._blocks:
            parts = self._blocks + ([np.array(self._rows, dtype=float)] if self._rows else [])
            table = parts[0] if len(parts) == 1 else np.concatenate(parts)
            self._rows, self._blocks, self._block_rows = [], [], 0
            chunk = {name: table[:, i] for i, name in enumerate(self._names)}
            self.summary.update(chunk)
            self.series.update(chunk)

    def report(self):
        """analysis.summary's dict of the rows recorded, or {} if there is nothing to
        summarise (no loop columns, no row)."""
        return self.summary.result() if self.analysable and self.summary.count else {}
