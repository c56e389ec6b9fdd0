"""The tuning's journal, ``tuning.jsonl``: its settings on the first line, then one line a
generation flown (its candidates' points, gains, scores and figures), written and synced
as each generation ends. ``--resume`` reads it back: the optimizer, replayed with the same
seed, asks the same points, is told the journal's scores without a run, and the search
goes on where it was killed (a generation under way when it was is flown again; a line
torn by the kill is dropped).
"""
import json
import os
from pathlib import Path

from ..analysis.jsonable import jsonable
from ..errors import UsageError


class TuneJournal:
    def __init__(self, path, manifest, resume=False):
        self.path = Path(path)
        self.generations = []
        manifest = json.loads(json.dumps(jsonable(manifest)))
        if resume:
            self._read(manifest)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(json.dumps(manifest) + "\n")
        self._file = open(self.path, "a")

    def _read(self, manifest):
        if not self.path.exists():
            raise UsageError(f"--resume: {self.path} does not exist (no tuning to go on with)")
        lines = self.path.read_text().split("\n")
        try:
            first = json.loads(lines[0])
        except ValueError:
            raise UsageError(f"--resume: {self.path}: its first line is not a tuning's "
                             f"settings") from None
        if first != manifest:
            changed = sorted(k for k in set(first) | set(manifest)
                             if first.get(k) != manifest.get(k))
            raise UsageError(f"--resume: {self.path} is a tuning of other settings "
                             f"(differs in {', '.join(changed)}): resume it with its own")
        kept = [lines[0]]
        for line in lines[1:]:
            try:
                self.generations.append(json.loads(line))
            except ValueError:
                break                          # (torn by the kill, or the file's end)
            kept.append(line)
        self.path.write_text("\n".join(kept) + "\n")

    def add(self, generation):
        self._file.write(json.dumps(jsonable(generation)) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.generations.append(json.loads(json.dumps(jsonable(generation))))

    def close(self):
        self._file.close()
