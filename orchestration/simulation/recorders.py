"""Recorders observe the run: each gets the column names once, then one row per recorded
communication point (``time`` and ``<component>.<variable>`` for every output)."""
import csv
import subprocess
import sys
from operator import itemgetter

import numpy as np

from ..analysis.tracking import MOTOR_COLUMNS, SummaryAccumulator
from .csvwriter import HEADER as FRAME_HEADER, csv_text
from .series import OPTIONAL_COLUMNS, FigureSeries


class CsvRecorder:
    """Streams rows to a CSV file and flushes each one, so a run that dies keeps every row
    up to its last good step."""

    def __init__(self, path):
        self.path = path
        self._file = None
        self._process, self._process_failed = None, False

    def open(self, columns):
        self._file = open(self.path, "w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(columns)
        self._file.flush()

    def record(self, row):
        self._writer.writerow([v if type(v) is str else repr(v) for v in row])
        self._file.flush()

    def record_rows(self, rows):
        """A block of Real rows (the compiled loop's chunk), to be written with the same
        text as ``record`` by a process of its own (csvwriter), beside the run; ``close``
        waits for it. Where that process cannot run, written here."""
        if self._process is None:
            self._file.flush()
            self._process = _start_writer(self.path)
        if self._process is not None and not self._process_failed:
            try:
                self._process.stdin.write(FRAME_HEADER.pack(*rows.shape) + rows.tobytes())
                return
            except OSError:                       # the writer died: it says why at close
                self._process_failed = True
        self._file.write(csv_text(rows.tolist()))
        self._file.flush()

    def close(self):
        writer, self._process = self._process, None
        if writer is not None:
            try:
                writer.stdin.close()
            except OSError:
                pass
            if writer.wait() != 0 or self._process_failed:
                raise OSError(f"{self.path}: the CSV writer process failed: "
                              f"{writer.stderr.read().decode(errors='replace').strip()}")
        if self._file:
            self._file.close()
            self._file = None


def _start_writer(path):
    try:
        # a session of its own: a terminal's Ctrl-C goes to the run, which ends the
        # writer by closing its input once every row is sent
        return subprocess.Popen([sys.executable, "-m", "heli_cosim.simulation.csvwriter", str(path)],
                                stdin=subprocess.PIPE, stderr=subprocess.PIPE,
                                start_new_session=True)
    except OSError:
        return None


class MemoryRecorder:
    """Keeps every row in memory, for callers that want the whole run's arrays (campaigns,
    tests); memory grows with the run's length."""

    def __init__(self):
        self.columns = []
        self.rows = []

    def open(self, columns):
        self.columns = list(columns)

    def record(self, row):
        self.rows.append(row)

    def record_rows(self, rows):
        self.rows.extend(rows.tolist())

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


class LoopRecorder:
    """The summary and the figures' series of the paper's loop, in memory that does not grow
    with the run's length: it copies the loop's Real columns of each row (by name; other
    columns, of any type, are not read), and every ``chunk`` rows hands them as arrays to a
    SummaryAccumulator and a FigureSeries, so the per-row cost stays a tuple and an append.

    A system without the loop's columns is not analysable: nothing is recorded, and
    report() is empty. The motor saturation time needs v_limits and the voltage columns."""

    def __init__(self, mission, v_limits=None, chunk=1000, stops=None):
        self.mission, self.v_limits, self.chunk, self.stops = mission, v_limits, chunk, stops
        self.analysable = False
        self.summary = SummaryAccumulator(mission)
        self.series = FigureSeries()
        self._pick, self._rows = None, []
        self._blocks, self._block_rows = [], 0      # arrays from record_rows

    def open(self, columns):
        columns = list(columns)
        limits = self.v_limits if all(c in columns for c in MOTOR_COLUMNS) else None
        self.summary = SummaryAccumulator(self.mission, limits, self.stops)
        self.series = FigureSeries(extra=[c for c in OPTIONAL_COLUMNS if c in columns])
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
