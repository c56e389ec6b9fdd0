"""Recorders observe the run: each gets the column names once, then one row per recorded
communication point (``time`` and ``<component>.<variable>`` for every output, or for
what --record selects: selection.py)."""
import csv
import io
import os
import queue
import threading

import numpy as np

from ..realtime import isolation as realtime
from . import csvformat


FEED_BLOCKS = 512        # compiled-loop chunks (~90 kB each) queued for the writer at most


class CsvRecorder:
    """Streams rows to a CSV file, each written at once (no buffer of ours), so a run that
    dies keeps every row up to its last good step. The compiled loop's chunks are
    formatted and written by a thread of its own (csvformat.c, the GIL released), beside
    the loop.

    A write that fails (a full disk, a quota, an I/O error) is not raised into the loop:
    the file is cut back to its last whole row (a partial row would be a short last row
    to every reader), the rows after it are dropped, and ``failure`` holds the error,
    ``last_time`` the time of the last row kept; the runner sees ``failure`` at the next
    step and ends the run there as a failed run (runner.py)."""

    def __init__(self, path):
        self.path = path
        self._fd = None
        self._thread = None
        self.failure = None          # the OSError that stopped the writing, if any
        self.last_time = None        # the time of the last whole row in the file
        self._end = 0                # the bytes of whole rows written
        self._line = _Lines()

    def open(self, columns):
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        self._write(self._line(columns))

    def _write(self, data, times=None):
        """Write ``data`` (whole rows; ``times`` the time of each); on a failure, cut the
        file back to the last whole row (of a block of floats, the last whole one of the
        block) and keep the error."""
        if self.failure is not None:
            return
        view, done = memoryview(data), 0
        try:
            while done < len(view):
                done += os.write(self._fd, view[done:])
        except OSError as error:
            kept = 0
            if times is not None and len(times) > 1:     # floats: no newline in a cell
                whole = bytes(view[:done]).rfind(b"\n") + 1
                kept = bytes(view[:whole]).count(b"\n")
                done = whole
            else:
                done = 0
            if kept:
                self.last_time = float(times[kept - 1])
            self._end += done
            self.failure = error
            try:
                os.ftruncate(self._fd, self._end)        # (cutting needs no room)
            except OSError:
                pass
            return
        self._end += done
        if times is not None and len(times):
            self.last_time = float(times[-1])

    def record(self, row):
        """One row: a float as its repr (17 digits, exact), an int as its digits (exact,
        a UInt64 beyond 2^53 too), a String as its text, a Binary value as hex."""
        line = self._line([cell(v) for v in row])
        if self._thread is not None:             # after blocks: in their order
            self._blocks.put((line, row[:1]))
            return
        self._write(line, row[:1])

    def prepare_rows(self):
        """Start the writer thread now, before a paced loop's first period (and build the
        formatter, on first use), not between two periods."""
        self._start_rows()

    def _start_rows(self):
        if self._thread is None:
            csvformat.library()
            self._blocks = queue.Queue(maxsize=FEED_BLOCKS)
            self._thread = threading.Thread(target=self._write_blocks, daemon=True,
                                            name="results.csv writer")
            self._thread.start()

    def record_rows(self, rows):
        """A block of Real rows (the compiled loop's chunk), written with the same text as
        ``record`` by the writer thread; ``close`` waits for it."""
        self._start_rows()
        block = np.array(rows, dtype=np.float64)          # (the loop reuses its buffer)
        self._blocks.put((block, block[:, 0]))

    def _write_blocks(self):
        """The writer thread: each block's text to the file as it comes; after a failure
        (a full disk) the blocks that follow are taken and dropped."""
        realtime.background()                    # this thread: off a paced loop's CPU
        while True:
            item = self._blocks.get()
            if item is None:
                return
            block, times = item
            if self.failure is not None:
                continue
            try:
                text = block if isinstance(block, bytes) else csvformat.rows_text(block)
            except (OSError, ValueError) as error:      # (the formatter's own failure)
                self.failure = error
                continue
            self._write(text, times)

    def close(self):
        """Wait for the writer thread, close the file; ``failure`` says if rows were lost."""
        thread, self._thread = self._thread, None
        if thread is not None:
            self._blocks.put(None)
            thread.join()
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class _Lines:
    """CSV lines as bytes, as Python's csv module writes them (one writer reused)."""

    def __init__(self):
        self._text = io.StringIO(newline="")
        self._writer = csv.writer(self._text)

    def __call__(self, cells):
        self._text.seek(0)
        self._text.truncate()
        self._writer.writerow(cells)
        return self._text.getvalue().encode("utf-8")


def cell(value):
    """A recorded value as results.csv's text (see CsvRecorder.record)."""
    kind = type(value)
    if kind is str:
        return value
    if kind is bytes:
        return value.hex()
    return repr(value)


class MemoryRecorder:
    """Keeps every row in memory, for callers that want the whole run's arrays (campaigns,
    tests); memory grows with the run's length. The compiled loop's chunks stay arrays
    (copied, not turned into Python floats: that was most of a native run's time); rows
    recorded one by one stay lists; ``rows`` gives them all as lists, in order."""

    def __init__(self):
        self.columns = []
        self._parts, self._pending = [], []

    def open(self, columns):
        self.columns = list(columns)
        self._parts, self._pending = [], []

    def record(self, row):
        self._pending.append(row)

    def record_rows(self, rows):
        if self._pending:
            self._parts.append(self._pending)
            self._pending = []
        self._parts.append(np.array(rows, dtype=float))       # (the loop reuses its buffer)

    def close(self):
        pass

    @property
    def rows(self):
        out = []
        for part in self._parts + [self._pending]:
            out.extend(part.tolist() if isinstance(part, np.ndarray) else part)
        return out

    def arrays(self):
        if not self.columns:                 # the run failed before its first point
            return {"time": np.zeros(0)}
        parts = self._parts + ([self._pending] if self._pending else [])
        width = len(self.columns)
        if any(_inexact(p) for p in parts if not isinstance(p, np.ndarray)):
            rows = self.rows                 # each column on its own
            return {name: _column([row[i] for row in rows])
                    for i, name in enumerate(self.columns)}
        blocks = [p if isinstance(p, np.ndarray) else
                  np.array(p, dtype=float).reshape(-1, width) for p in parts]
        data = np.concatenate(blocks) if blocks else np.zeros((0, width))
        return {name: data[:, i] for i, name in enumerate(self.columns)}


def _inexact(rows):
    """Whether rows hold a value a float array would change: text, bytes, or an integer
    beyond 2^53 (a UInt64 or Int64 output)."""
    return any(type(v) in (str, bytes) or (type(v) is int and not -2**53 <= v <= 2**53)
               for row in rows for v in row)


def _column(values):
    """A float array of numbers; an array of str for a String output (hex text for a
    Binary one); int64 or uint64 for integers a double would round."""
    if any(isinstance(v, (str, bytes)) for v in values):
        return np.array([cell(v) if isinstance(v, bytes) else v for v in values], dtype=str)
    if any(type(v) is int and not -2**53 <= v <= 2**53 for v in values) and \
            all(type(v) is int for v in values):
        return np.array(values, dtype=np.uint64 if max(values) > 2**63 - 1 else np.int64)
    return np.array(values, dtype=float)
