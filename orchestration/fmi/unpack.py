"""Each FMU unpacked once, into the cache, and that folder shared by all its instances.

Unpacking every instance into a new temporary folder made each load map a new copy of
the FMU's binaries (a new path is a new library to the dynamic loader), about 1 MB of
native memory per instance that freeing did not give back. Unpacked by content digest
instead, every instance of one FMU, in this process or another, loads the same files.
The folder is shared, so nobody deletes it after use.
"""
import hashlib
import os
from pathlib import Path

from ..cache import cache_dir, ensure
from . import bounded

_DIGESTS = {}     # (path, inode, size, mtime) -> content digest: hashed once per file version


def content_digest(fmu):
    """sha256 of the FMU file's bytes (hex, shortened), computed once per file version."""
    path = Path(fmu).resolve()
    st = path.stat()
    key = (str(path), st.st_ino, st.st_size, st.st_mtime_ns)
    digest = _DIGESTS.get(key)
    if digest is None:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        digest = _DIGESTS[key] = h.hexdigest()[:16]
    return digest


def _is_unpacked(folder):
    return (folder / "modelDescription.xml").is_file()


def unpacked(fmu):
    """The folder holding the FMU's unpacked files, made on first use (atomically: by one
    process, under a temporary name, renamed into place when complete), within
    bounded.limit(): a zip bomb is refused naming the FMU and its member."""
    folder = cache_dir() / "unpacked" / content_digest(fmu)
    label = bounded.shown(fmu)
    return ensure(folder, lambda path: bounded.extract(os.fspath(fmu), path, label),
                  _is_unpacked)
