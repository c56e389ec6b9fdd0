"""The files of an SSP archive, for the reader (``ssd.py``): an .ssp zip, an unpacked
archive folder or the folder of a bare .ssd, and the relative URIs its SSD names them by.
Apart from the XML, because where a file may be (inside a zip only; beside a folder's SSD,
'..' included) and what a source URI may say are the archive's rules, not an element's.
"""
import posixpath
import zipfile
from pathlib import Path
from urllib.parse import unquote, urlsplit

from ..fmi import bounded
from .ssd_units import SsdError


class Archive:
    """Files of an .ssp zip, an unpacked folder, or the folder of a bare .ssd.

    In a zip a source names a member: nothing outside it exists. A folder or a bare .ssd
    is on the user's disk, and other engines (libcosim) resolve its sources relative to
    the SSD, '..' included (SSP 1.0 and 2.0, chapter 3: files are referenced by relative
    URIs; a folder's FMUs may lie beside it, ``../fmi2/X.fmu``); ``folder`` is where."""

    def __init__(self, source):
        self.path = Path(source)
        self.zip = self.bare = self.folder = None
        if self.path.is_dir():
            self.folder = self.path
            self.names = {p.relative_to(self.path).as_posix() for p in self.path.rglob("*")
                          if p.is_file()}
        elif self.path.is_file() and zipfile.is_zipfile(self.path):
            self.zip = zipfile.ZipFile(self.path)
            self.names = set(self.zip.namelist())
        elif self.path.is_file() and self.path.suffix.lower() == ".ssd":
            self.bare, self.names, self.folder = self.path.name, {self.path.name}, \
                self.path.parent
        elif self.path.is_file():
            raise SsdError(f"{self.path}: neither an SSP archive (zip) nor an .ssd file")
        else:
            raise SsdError(f"{self.path}: not found")

    def has(self, name):
        return name in self.names or (self.folder is not None
                                      and (self.folder / name).is_file())

    def read(self, name, where):
        if not self.has(name):
            raise SsdError(f"{where}: '{name}' is not in {self.path.name}")
        if self.zip:
            return bounded.read_member(self.zip, name, self.path.name)
        return (self.folder / name).read_bytes()


def resolve(base, uri, where, inside=True):
    """A relative URI as a path relative to the archive's root; ``inside`` (a zip): it
    must stay in the archive. URI schemes, absolute paths, queries and fragments are
    refused everywhere: a system on disk that names other machines' files is not run."""
    parts = urlsplit(uri)
    path = posixpath.normpath(posixpath.join(base, unquote(parts.path)))
    if parts.scheme or parts.netloc or parts.query or parts.fragment or uri.startswith("/"):
        raise SsdError(f"{where}: source=\"{uri}\": only relative paths are read (no URI "
                       "scheme, absolute path or fragment)")
    if inside and (path.startswith("../") or path == ".."):
        raise SsdError(f"{where}: source=\"{uri}\": only relative paths inside the archive "
                       "are read (no '..' out of it)")
    return path
