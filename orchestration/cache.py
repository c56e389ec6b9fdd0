"""The per-user cache (built FMUs, the launcher, unpacked FMUs), shared by any number of
processes at once.

Runs, builds, campaigns and validations started together on an empty cache all build the
same entries; with one fixed temporary name per entry they moved each other's half-written
files into place. So:

* every file or folder is written under a name of its own (pid and a random part) beside
  its target and moved into place by one rename, so a reader sees the whole entry or none;
* an entry is made under an exclusive lock of its own (``fcntl.flock``), so one process
  makes it while the others wait and then use it, instead of all making it at once;
* what a killed process left (its temporary files, a truncated or empty entry) is found
  by ``valid`` and replaced, under the lock, by the next process that needs the entry.

The cache is bounded (every FMU and archive unpacked or built stayed for ever, and a
campaign over many archives filled the disk): past ``size_limit()`` (4 GiB, or
HELI_COSIM_CACHE_SIZE, or the config file's ``[cache] size``) the least recently used
entries are evicted after a new one is made. An entry in use is never evicted: every
process holds a shared lock on each entry it used (the same lock file, ``flock`` with
LOCK_SH, for as long as it lives: a run, a Dask worker), and eviction takes the entry's
exclusive lock without waiting, skipping any entry it cannot have. Last use is the lock
file's modification time, set at every use. ``heli-cosim cache`` lists, prunes or clears.
A disk that fills while an entry is made is the machine's fault (ENOSPC, exit 1), named
with the entry and how to make room.
"""
import contextlib
import errno
import hashlib
import os
import pickle
import secrets
import shutil
import sys
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

from .errors import MACHINE_FAULTS, UsageError

try:
    import fcntl
except ImportError:          # not POSIX: no lock, the renames alone keep entries whole
    fcntl = None


CACHE_VARIABLE = "HELI_COSIM_CACHE"
SIZE_VARIABLE = "HELI_COSIM_CACHE_SIZE"
CONFIG_VARIABLE = "HELI_COSIM_CONFIG"
DEFAULT_SIZE = 4 * 1024 ** 3        # a few GiB: our FMUs take ~2 MB, an archive's a few
_UNITS = {"": 1, "K": 1024, "M": 1024 ** 2, "G": 1024 ** 3, "T": 1024 ** 4}
_HELD = {}                          # lock file path -> its open file, shared-locked


def parse_size(text, what):
    """Bytes of '2G', '500M', '64K' or '1048576' (powers of 1024); ``what`` names the
    option or variable in the error."""
    import re
    match = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([KMGT]?)i?B?\s*", str(text), re.IGNORECASE)
    if not match or float(match.group(1)) <= 0:
        raise UsageError(f"{what} {text}: a positive size in bytes, or with K, M, G or T")
    return int(float(match.group(1)) * _UNITS[match.group(2).upper()])


def config_file():
    """The user's settings: $HELI_COSIM_CONFIG, else $XDG_CONFIG_HOME/heli-cosim/
    config.toml (~/.config/... without it)."""
    given = os.environ.get(CONFIG_VARIABLE)
    if given:
        return Path(given)
    xdg = os.environ.get("XDG_CONFIG_HOME")
    return (Path(xdg) if xdg else Path.home() / ".config") / "heli-cosim" / "config.toml"


def _configured(key):
    """The config file's ``[cache] key``, or None (no file, no such key)."""
    path = config_file()
    try:
        text = path.read_text()
    except OSError:
        return None
    import tomllib
    try:
        value = tomllib.loads(text).get("cache", {}).get(key)
    except (tomllib.TOMLDecodeError, AttributeError) as error:
        raise UsageError(f"{path}: not a valid config file ({error})") from None
    return None if value is None else str(value)


def cache_dir():
    """Where built FMUs are cached: outside the installed package, per user
    ($HELI_COSIM_CACHE, else the config file's ``[cache] path``, else
    $XDG_CACHE_HOME/heli-cosim, ~/.cache/heli-cosim). Absolute, as the folders in it end
    up in file: URIs, and fmpy changes the working directory."""
    base = os.environ.get(CACHE_VARIABLE) or _configured("path")
    if base:
        return Path(base).expanduser().absolute()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "heli-cosim"


def size_limit():
    """The most the cache may hold before its least recently used entries go (bytes)."""
    given = os.environ.get(SIZE_VARIABLE)
    if given:
        return parse_size(given, SIZE_VARIABLE)
    configured = _configured("size")
    return parse_size(configured, f"{config_file()}: [cache] size") if configured \
        else DEFAULT_SIZE


def _remove(path):
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink(missing_ok=True)


@contextlib.contextmanager
def writing(target):
    """A unique temporary path beside ``target`` to write a file or a folder at; moved
    onto ``target`` in one rename if the block succeeds, removed otherwise. A folder
    cannot replace a folder: if one is there by then, it is kept and ours dropped."""
    target = Path(target)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.partial")
    try:
        yield tmp
        try:
            os.replace(tmp, target)
        except OSError:
            if not (tmp.is_dir() and target.is_dir()):
                raise
    finally:
        _remove(tmp)


def _lock_of(target):
    """The lock file of ``target``'s entry, beside it (never removed: removing it would
    let two processes hold two locks of one entry)."""
    return target.with_name(f".{target.name}.lock")


def _held(target):
    """This process's open lock file of ``target``'s entry (one per entry: two open
    files of one process would lock each other out)."""
    lock = _lock_of(target)
    f = _HELD.get(str(lock))
    if f is None:
        if len(_HELD) % 256 == 255:
            _more_files()
        f = _HELD[str(lock)] = open(lock, "a")
    return f


def _more_files():
    """A process that holds many entries (a worker of a campaign over many archives)
    raises its soft limit of open files to the hard one, as it nears it."""
    try:
        import resource
        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        if soft != resource.RLIM_INFINITY and len(_HELD) > soft // 2:
            resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
    except (ImportError, ValueError, OSError):
        pass


def _used(lock):
    try:
        os.utime(lock.fileno())              # last use: the lock file's mtime
    except OSError:
        pass


def _no_room(folder):
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < 1024 ** 2


def _made(make, path, target):
    """``make(path)``; a disk that fills meanwhile (ENOSPC, or a tool's failure with
    no room left) raised as ENOSPC naming the entry and how to make room."""
    try:
        make(path)
    except Exception as error:
        if isinstance(error, OSError) and error.errno in MACHINE_FAULTS or \
                _no_room(path.parent):
            cause = error.strerror if isinstance(error, OSError) and error.strerror else \
                "No space left on device"
            raise OSError(errno.ENOSPC if not isinstance(error, OSError) or error.errno
                          is None else error.errno,
                          f"{cause} while making it in the cache: make room (heli-cosim "
                          f"cache --prune or --clear), lower {SIZE_VARIABLE}, or move the "
                          f"cache ({CACHE_VARIABLE})", str(target)) from error
        raise


def ensure(target, make, valid):
    """``target``, made by ``make(path)`` (which writes a file or folder at ``path``)
    unless ``valid(target)`` already holds; made by one process at a time, then held
    (a shared lock) by every process that used it, for as long as it lives.

    Two locks per entry: the use lock, shared by every holder and taken exclusively only
    by eviction, without waiting; and the make lock, exclusive while one process makes
    the entry. A process that waited to make an entry another made took the use lock's
    exclusive lock before, and waited for ever: the maker held it shared for life."""
    target = Path(target)
    if fcntl is None:                    # not POSIX: no lock, no eviction
        if not valid(target):
            target.parent.mkdir(parents=True, exist_ok=True)
            with writing(target) as path:
                _made(make, path, target)
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    lock = _held(target)
    fcntl.flock(lock, fcntl.LOCK_SH)         # (waits only while another evicts it)
    if valid(target):
        _used(lock)
        return target
    made = False
    try:
        with open(_make_lock_of(target), "a") as making:
            fcntl.flock(making, fcntl.LOCK_EX)   # (waits while another makes it)
            if not valid(target):                # (else made by another while we waited)
                for leftover in target.parent.glob(f".{target.name}*.partial"):
                    _remove(leftover)            # under the lock, only the dead leave these
                _remove(target)                  # truncated or empty: made again
                with writing(target) as path:
                    _made(make, path, target)
                if not valid(target):
                    raise RuntimeError(f"{target}: made, but not valid")
                made = True
    except BaseException:
        # nothing made: let go, or eviction could never take the entry's place back
        fcntl.flock(lock, fcntl.LOCK_UN)
        raise
    _used(lock)
    if made:
        prune()
    return target


def _make_lock_of(target):
    """The lock held while ``target``'s entry is made (never removed, as the use lock;
    not named *.lock, so that entries() does not take it for an entry's)."""
    return target.with_name(f".{target.name}.making")


@dataclass
class Entry:
    """One entry of the cache: its path, bytes on disk, last use (epoch s), and whether a
    process holds it (in use: not evicted)."""
    path: Path
    size: int
    used: float
    lock: Path = None

    @property
    def held(self):
        return self.lock is not None and _try_exclusive(self.lock, lambda: None) is None


def _try_exclusive(lock, then):
    """``then()`` under the entry's exclusive lock, taken without waiting; None (and
    nothing done) where a process holds it."""
    try:
        f = open(lock, "a")
    except OSError:
        return None
    with f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return None
        try:
            then()
            return True
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _disk_bytes(path):
    try:
        if not path.is_dir() or path.is_symlink():
            return path.lstat().st_blocks * 512
        total = 0
        for top, _, names in os.walk(path):
            for name in names:
                with contextlib.suppress(OSError):
                    total += os.lstat(os.path.join(top, name)).st_blocks * 512
        return total
    except OSError:
        return 0


def entries(folder=None):
    """The cache's entries (each made by ``ensure``, or a remembered value), oldest use
    first."""
    folder = Path(folder) if folder else cache_dir()
    found = []
    locks = [Path(top, name) for top, _, names in os.walk(folder)   # (folders that go
             for name in names if name.startswith(".") and name.endswith(".lock")]  # meanwhile: skipped)
    for lock in locks:
        target = lock.with_name(lock.name[1:-len(".lock")])
        if target.exists():
            try:
                used = lock.stat().st_mtime
            except OSError:
                continue
            found.append(Entry(target, _disk_bytes(target), used, lock))
    for memo in _listed(folder / "remembered", 2):
        try:
            found.append(Entry(memo, memo.lstat().st_blocks * 512, memo.stat().st_mtime))
        except OSError:
            pass
    return sorted(found, key=lambda e: e.used)


def _listed(folder, depth):
    """The paths ``depth`` levels below ``folder`` (none of a folder that went)."""
    paths = [Path(folder)]
    for _ in range(depth):
        paths = [p / name for p in paths for name in _names(p)]
    return paths


def _names(folder):
    try:
        return os.listdir(folder)
    except OSError:
        return []


def _evict(entry):
    """Remove an entry not in use (under its exclusive lock); whether it went."""
    if fcntl is None or entry.lock is None:
        _remove(entry.path)
        return True
    return bool(_try_exclusive(entry.lock, lambda: _remove(entry.path)))


def prune(limit=None, folder=None):
    """Evict the least recently used entries not in use until the cache holds at most
    ``limit`` bytes (default: size_limit()); returns those evicted."""
    limit = size_limit() if limit is None else limit
    found = entries(folder)
    total = sum(e.size for e in found)
    evicted = []
    for entry in found:
        if total <= limit:
            break
        if _evict(entry):
            total -= entry.size
            evicted.append(entry)
    return evicted


def clear(folder=None):
    """Evict every entry not in use; returns (evicted, kept in use)."""
    evicted, kept = [], []
    for entry in entries(folder):
        (evicted if _evict(entry) else kept).append(entry)
    return evicted, kept


def is_elf_whole(path):
    """A 64-bit ELF file with a section table (a compiler's output has one) and no shorter
    than its header says (the table is at its end, so a truncated file has lost it)."""
    try:
        with open(path, "rb") as f:
            head = f.read(64)
            size = os.fstat(f.fileno()).st_size
    except OSError:
        return False
    if len(head) < 64 or head[:4] != b"\x7fELF" or head[4] != 2:    # 64-bit ELF
        return False
    order = "little" if head[5] == 1 else "big"
    shoff = int.from_bytes(head[0x28:0x30], order)
    entsize = int.from_bytes(head[0x3A:0x3C], order)
    count = int.from_bytes(head[0x3C:0x3E], order)
    return count > 0 and entsize > 0 and size >= shoff + entsize * count


def is_fmu_whole(path):
    """A zip archive whose directory (at its end, so a truncated file has none) lists a
    modelDescription.xml."""
    try:
        with zipfile.ZipFile(path) as z:
            return "modelDescription.xml" in z.namelist()
    except (OSError, zipfile.BadZipFile):
        return False


def _file_state(path):
    st = os.stat(path)
    return f"{os.path.abspath(path)}\0{st.st_ino}\0{st.st_size}\0{st.st_mtime_ns}\0{st.st_ctime_ns}"


def remembered(kind, files, compute, extra=""):
    """``compute()``, kept in the cache (pickled, under ``kind``) for as long as ``extra``
    (a text: versions, options, a content digest) is the same and ``files`` keep their
    inode, size and modification and change times, the way Python trusts a source's
    mtime and size for its bytecode: a run's checks stat those files instead of reading
    and parsing them again. A value that cannot be kept (or read back) is computed each
    time."""
    try:
        state = "\n".join([kind, extra, sys.version, *map(_file_state, files)])
    except OSError:
        return compute()
    memo = cache_dir() / "remembered" / kind / hashlib.sha256(state.encode()).hexdigest()[:32]
    try:
        with open(memo, "rb") as f:
            value = pickle.load(f)
        with contextlib.suppress(OSError):
            os.utime(memo)                       # last use, for the cache's eviction
        return value
    except Exception:               # (none yet, or one a killed process left unreadable)
        pass
    value = compute()
    try:
        memo.parent.mkdir(parents=True, exist_ok=True)
        with writing(memo) as tmp, open(tmp, "wb") as f:
            pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        pass
    return value
