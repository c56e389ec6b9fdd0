"""Decimation that keeps what a line figure shows: per group of consecutive samples, the
first and last sample and where each signal is lowest and highest. At one group per pixel
column a line through those samples draws the pixels of the full line (M4 decimation)."""
import numpy as np

PLOT_BINS = 1000          # equal-time bins per line, more than the axes' ~650 px columns


def extremes(groups, signals):
    """Mask of the samples to keep: where a group (a run of equal values of ``groups``)
    starts or ends, and the first sample where each signal is lowest and highest in it."""
    starts = np.r_[True, groups[1:] != groups[:-1]]
    keep = starts | np.r_[starts[1:], True]
    first = np.flatnonzero(starts)
    group = np.cumsum(starts) - 1
    for signal in signals:
        for extreme in (np.minimum, np.maximum):
            hits = np.flatnonzero(signal == extreme.reduceat(signal, first)[group])
            keep[_first_of_each(hits, group[hits])] = True
    return keep


def _first_of_each(hits, groups):
    """The first of the hits of each group (hits in order, groups sorted)."""
    return hits[np.r_[True, groups[1:] != groups[:-1]]] if len(hits) else hits


def thinned(t, v, bins=PLOT_BINS):
    """The samples of the line (t, v) a figure needs: at most 4 per equal-time bin, so that
    a figure's memory and drawing time do not grow with the run's length."""
    if len(t) <= 4 * bins or not t[-1] > t[0]:
        return t, v
    bin_of = np.minimum(((t - t[0]) * (bins / (t[-1] - t[0]))).astype(np.int64), bins - 1)
    keep = extremes(bin_of, [v])
    return t[keep], v[keep]


def envelope(t, v, bins=PLOT_BINS):
    """(times, lows, highs): the range of v in each of ``bins`` equal-time bins, for a band
    that shows a quantised signal's extent without drawing every toggle."""
    if len(t) < 2 or not t[-1] > t[0]:
        return t, v, v
    bin_of = np.minimum(((t - t[0]) * (bins / (t[-1] - t[0]))).astype(np.int64), bins - 1)
    first = np.flatnonzero(np.r_[True, bin_of[1:] != bin_of[:-1]])
    return t[first], np.minimum.reduceat(v, first), np.maximum.reduceat(v, first)
