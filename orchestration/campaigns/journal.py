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
import json
import math
import os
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


class Journal:
    """``path``: the table; ``columns``: its header; ``manifest``: a JSON-able dict of
    what the campaign is; ``resume``: go on with the rows already there."""

    def __init__(self, path, columns, manifest, resume=False, key="run",
                 text_columns=("status", "error", "verdict")):
        self.path, self.columns, self.key = Path(path), list(columns), key
        self.text_columns = set(text_columns)
        self.manifest_path = self.path.with_name(f".{self.path.name}.manifest.json")
        self.rows = {}                            # key -> {column: text}
        manifest = json.loads(json.dumps(manifest))
        if resume:
            self._resume(manifest)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.manifest_path.write_text(json.dumps(manifest, indent=2))
            with open(self.path, "w", newline="") as f:
                csv.writer(f).writerow(self.columns)
                _sync(f)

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
        with open(self.path, newline="") as f:
            text = f.read()
        lines = text.splitlines(keepends=True)
        whole = [line for line in lines if line.endswith("\n")]    # a torn last line: gone
        reader = csv.reader(whole)
        header = next(reader, None)
        if header != self.columns:
            raise UsageError(f"--resume: {self.path} has other columns than this campaign")
        for values in reader:
            if len(values) == len(self.columns):
                row = dict(zip(self.columns, values))
                self.rows[typed(row[self.key])] = row
        with open(self.path, "w", newline="") as f:           # without the torn line
            writer = csv.writer(f)
            writer.writerow(self.columns)
            writer.writerows([row[c] for c in self.columns] for row in self.rows.values())
            _sync(f)

    def done(self):
        """The keys of the rows already in the table."""
        return set(self.rows)

    def typed_rows(self):
        """The rows already there, typed again."""
        return [{c: v if c in self.text_columns else (typed(v) if v != "" else math.nan)
                 for c, v in row.items()} for row in self.rows.values()]

    def add(self, row):
        """A finished run's row, on disk at once."""
        text = {c: cell(row.get(c, "")) for c in self.columns}
        self.rows[row[self.key]] = text
        with open(self.path, "a", newline="") as f:
            csv.writer(f).writerow([text[c] for c in self.columns])
            _sync(f)

    def finish(self):
        """The table rewritten in key order; the manifest stays (a later --resume of a
        finished campaign flies nothing)."""
        ordered = sorted(self.rows.values(), key=lambda r: typed(r[self.key]))
        partial = self.path.with_name(f".{self.path.name}.partial")
        with open(partial, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(self.columns)
            writer.writerows([row[c] for c in self.columns] for row in ordered)
            _sync(f)
        partial.replace(self.path)


def _sync(f):
    f.flush()
    os.fsync(f.fileno())
