"""A campaign's table kept as the runs finish, so that nothing done is lost and a campaign
killed in any way (kill -9, a lost SSH session, a reboot) can go on where it stopped.

Each finished run's row is appended to the table (runs.csv, sweep.csv, steps.csv) and
flushed to disk at once; a manifest beside it (``.<table>.manifest.json``) holds what the
campaign is (its kind, runs, seed, spread, flight ...). ``--resume`` on the same folder
checks the manifest against what is asked, reads the rows there are (a line torn by the
kill is dropped and that run flown again), and flies only the missing runs; at the end the
table is rewritten in run order from the rows' own text, so it is the table an
uninterrupted campaign writes, to the character (the draw of a run depends only on
(seed, run)). The rows read back are typed again (numbers, booleans) for the summaries.
"""
import csv
import io
import json
import math
import os
import time
from pathlib import Path

from ..errors import UsageError


def cell(value):
    """A row's value as the table writes it: floats by repr (exact), NaN and None empty."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return repr(value) if isinstance(value, float) else str(value)


def typed(text):
    """A cell read back: the number, boolean or text it was written from."""
    if text in ("True", "False"):
        return text == "True"
    try:
        number = int(text)
        return number
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


SYNC_EVERY = 1.0          # s: rows are flushed at once (a kill loses none), synced this often


class Journal:
    """``path``: the table; ``columns``: its header; ``manifest``: a JSON-able dict of
    what the campaign is; ``resume``: go on with the rows already there.

    What it keeps in memory is where each row's line starts in the file, not the row: a
    campaign's memory does not grow with its rows' text. Rows are flushed as they come, so
    a kill of the process loses none; they are synced to the disk at most every
    SYNC_EVERY seconds (and at the end), so a machine that goes down loses at most that
    last second's rows, which --resume flies again."""

    def __init__(self, path, columns, manifest, resume=False, key="run",
                 text_columns=("status", "error", "verdict")):
        self.path, self.columns, self.key = Path(path), list(columns), key
        self.text_columns = set(text_columns)
        self.manifest_path = self.path.with_name(f".{self.path.name}.manifest.json")
        self.offsets = {}                         # key -> where its line starts
        manifest = json.loads(json.dumps(manifest))
        if resume:
            self._resume(manifest)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.manifest_path.write_text(json.dumps(manifest, indent=2))
            with open(self.path, "w", newline="") as f:
                csv.writer(f).writerow(self.columns)
                _sync(f)
        self._file = open(self.path, "ab", buffering=0)
        self._synced = time.monotonic()

    def _resume(self, manifest):
        if not self.manifest_path.is_file() or not self.path.is_file():
            raise UsageError(f"--resume: {self.path.parent} holds no campaign to resume "
                             f"({self.path.name} and its manifest)")
        before = json.loads(self.manifest_path.read_text())
        differ = [k for k in sorted(set(before) | set(manifest))
                  if before.get(k) != manifest.get(k)]
        if differ:
            k = differ[0]
            raise UsageError(f"--resume: {self.path.parent} is another campaign: {k} was "
                             f"{before.get(k)!r}, now {manifest.get(k)!r}")
        whole = 0                                 # the end of the last whole line
        with open(self.path, "rb") as f:
            header = f.readline()
            if list(next(csv.reader([header.decode()]), [])) != self.columns:
                raise UsageError(f"--resume: {self.path} has other columns than this "
                                 f"campaign")
            whole = f.tell()
            for line in iter(f.readline, b""):
                if not line.endswith(b"\n"):      # a line torn by the kill: gone
                    break
                values = next(csv.reader([line.decode()]), [])
                if len(values) == len(self.columns):
                    self.offsets[typed(values[self.columns.index(self.key)])] = whole
                whole = f.tell()
        with open(self.path, "r+b") as f:          # without the torn line
            f.truncate(whole)

    def done(self):
        """The keys of the rows already in the table."""
        return set(self.offsets)

    def __len__(self):
        return len(self.offsets)

    def add(self, row):
        """A finished run's row, in the file at once (flushed; synced every second)."""
        line = io.StringIO()
        csv.writer(line).writerow([cell(row.get(c, "")) for c in self.columns])
        start, data = self._file.tell(), memoryview(line.getvalue().encode())
        try:
            done = 0
            while done < len(data):                # (unbuffered: a short write goes on)
                done += self._file.write(data[done:])
        except OSError as error:                   # a full disk: the table cut back to
            self._file.truncate(start)             # its last whole row, readable
            raise OSError(error.errno, f"{error.strerror}: run {row[self.key]}'s row not "
                          f"kept; the table ends at its last whole row (--resume goes on "
                          f"once there is room)", str(self.path)) from None
        self.offsets[row[self.key]] = start
        if time.monotonic() - self._synced >= SYNC_EVERY:
            os.fsync(self._file.fileno())
            self._synced = time.monotonic()

    def finish(self):
        """The table rewritten in key order, each row's own text copied; the manifest
        stays (a later --resume of a finished campaign flies nothing)."""
        _sync(self._file)
        self._file.close()
        partial = self.path.with_name(f".{self.path.name}.partial")
        offsets = {}
        try:
            with open(self.path, "rb") as source, open(partial, "wb") as f:
                f.write(source.readline())
                for key in sorted(self.offsets):
                    source.seek(self.offsets[key])
                    line = source.readline()
                    offsets[key] = f.tell()             # (where the row is from now on)
                    f.write(line)
                _sync(f)
            partial.replace(self.path)
            self.offsets = offsets
        finally:                     # (a full disk: the table as it was, whole, kept)
            partial.unlink(missing_ok=True)
            self._file = open(self.path, "ab", buffering=0)

    def close(self):
        if not self._file.closed:
            _sync(self._file)
            self._file.close()

    def typed_rows(self):
        """The rows in the table, typed again (a list)."""
        return list(self.rows())

    def rows(self, columns=None):
        """The rows in the table one at a time, typed again (only ``columns``, if given):
        what a summary of any number of runs reads."""
        if not self._file.closed:
            self._file.flush()
        with open(self.path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader)
            wanted = [(i, c) for i, c in enumerate(header) if columns is None or c in columns]
            for values in reader:
                if len(values) == len(header):
                    yield {c: self._typed(c, values[i]) for i, c in wanted}

    def _typed(self, column, text):
        if column in self.text_columns:
            return text
        return typed(text) if text != "" else math.nan


def _sync(f):
    f.flush()
    os.fsync(f.fileno())
