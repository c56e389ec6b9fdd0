"""The figures' series of a run of any length, in bounded memory: a decimated subset of the
loop's rows that keeps every bucket's peaks, so a figure of a 24 h run still shows them."""
import numpy as np

from ..analysis.tracking import LOOP_COLUMNS, TRUE_ANGLES, errors, true_errors
from ..analysis.decimate import PLOT_BINS, extremes

COLUMNS = ("time",) + LOOP_COLUMNS
OPTIONAL_COLUMNS = tuple(TRUE_ANGLES.values())   # kept too where the run has them
MAX_BUCKETS = 2 * PLOT_BINS   # after a doubling at least PLOT_BINS: as fine as a figure's bins
CONSOLIDATE = 32          # closed blocks kept apart before they are joined into one


class FigureSeries:
    """The rows the figures need, at most ``max_buckets`` × 20 of them, whatever the run's
    length. The run is cut into buckets of consecutive rows; each bucket keeps its first
    and last row and, for each angle, reference and tracking error, the (first) row where
    it is lowest and the one where it is highest. Every kept row is a recorded row, so
    errors computed from the kept rows are exact, and each bucket's extremes are there.
    The bucket size starts at one row (a short run keeps every row) and doubles whenever
    there would be more than ``max_buckets`` buckets, so the stop time need not be known;
    where it is (``rows``, the rows to come), it starts at the size those doublings
    reach, which keeps the same rows without reducing them again at every doubling.

    update() takes chunks (dicts of equal-length arrays with ``COLUMNS`` and the ``extra``
    columns, in time order); arrays() gives the kept rows as a dict of arrays, as the
    figures take them. ``extra`` are those of OPTIONAL_COLUMNS (the true angles) a run
    has: their extremes and errors are kept as well."""

    def __init__(self, max_buckets=MAX_BUCKETS, extra=(), rows=None):
        self.columns = COLUMNS + tuple(extra)
        self.max_buckets = max_buckets
        self.bucket_size = 1
        while rows and (rows - 1) // self.bucket_size >= max_buckets:
            self.bucket_size *= 2      # the size the doublings would reach: the same rows
        self.count = 0                                   # rows seen
        self._closed = []                                # (row numbers, values) blocks
        self._open = (np.zeros(0, dtype=np.int64), np.zeros((0, len(self.columns))))

    def update(self, chunk):
        values = np.column_stack([np.asarray(chunk[c], dtype=float) for c in self.columns])
        if not len(values):
            return
        rows = np.arange(self.count, self.count + len(values))
        self.count += len(values)
        self._reduce(np.concatenate([self._open[0], rows]),
                     np.concatenate([self._open[1], values]))
        while (self.count - 1) // self.bucket_size >= self.max_buckets:
            self.bucket_size *= 2
            rows, values = self._kept()
            self._closed = []
            self._reduce(rows, values)

    def __len__(self):
        return sum(len(rows) for rows, _ in self._closed) + len(self._open[0])

    def arrays(self):
        _, values = self._kept()
        return {name: values[:, i] for i, name in enumerate(self.columns)}

    def _kept(self):
        """All kept rows (row numbers, values), in time order."""
        blocks = self._closed + [self._open]
        return (np.concatenate([rows for rows, _ in blocks]),
                np.concatenate([values for _, values in blocks]))

    def _reduce(self, rows, values):
        """Keep each bucket's extremes of rows, which follow the closed blocks; all buckets
        but the last are closed."""
        table = dict(zip(self.columns, values.T))
        signals = ([table[c] for c in self.columns[1:]] + list(errors(table).values())
                   + list(true_errors(table).values()))
        keep = extremes(rows // self.bucket_size, signals)
        rows, values = rows[keep], values[keep]
        last = np.searchsorted(rows, rows[-1] // self.bucket_size * self.bucket_size)
        if last:
            self._closed.append((rows[:last], values[:last]))
        self._open = (rows[last:], values[last:])
        if len(self._closed) > CONSOLIDATE:
            self._closed = [tuple(np.concatenate(part) for part in zip(*self._closed))]
