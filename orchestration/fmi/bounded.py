"""Zip members read and unpacked within a size limit (SSP archives, FMUs).

An archive from elsewhere may be a zip bomb: a member of a few MB that inflates to
gigabytes filled the disk (or the memory) before anything looked at it. Each member is
checked twice: its declared size before a byte is written (the common bomb), then the
bytes actually inflated, counted while streaming (a zip's declared size can lie). The
limit applies to each member and to the whole of what one archive unpacks; the default
is far above any real FMU, and HELI_COSIM_MAX_UNPACKED_SIZE (or the command line's
``--max-unpacked-size``, which sets it) raises or lowers it. A size limit alone let a
1.5 GB bomb of zeros (1.5 MB packed) through into the cache: so, by default, a member is
also held to a ratio (RATIO times its compressed size, past FLOOR), which no real FMU's
member comes near; an explicit limit is the user's word that the file is trusted and
lifts the ratio.

Errors name the archive and the member, ``square.ssp: resources/Plant.fmu: ...``, not
the temporary folder a member was unpacked into: ``shown`` gives the name an unpacked
file is known by.
"""
import os
import shutil
import zipfile
from pathlib import Path, PurePosixPath

from ..cache import parse_size as _parse_size
from ..errors import HeliCosimError

ENVIRONMENT = "HELI_COSIM_MAX_UNPACKED_SIZE"
DEFAULT_LIMIT = 2 * 1024 ** 3           # 2 GiB, per member and per archive
# A member larger than FLOOR may expand at most RATIO times its compressed size. Deflate
# reaches about 1000:1 on zeros (a bomb's payload); the members of the 25 FMUs at hand
# (ours, the Reference FMUs, OpenModelica's, vendors') expand 22:1 at most (a C header),
# binaries 3:1, and none is over 1.2 MB: so 100:1 past 4 MiB refuses a bomb and no real
# member. An explicit size limit (a trusted file) lifts the ratio.
FLOOR = 4 * 1024 ** 2
RATIO = 100
_CHUNK = 1 << 20
_SHOWN = {}                              # unpacked path -> "archive: member"


class ArchiveError(HeliCosimError):
    """An archive's member is too large, unsafe, or not there; names archive and member."""


def parse_size(text, what="--max-unpacked-size"):
    """Bytes of '2G', '500M', '64K' or '1048576' (powers of 1024)."""
    return _parse_size(text, what)


def limit():
    value = os.environ.get(ENVIRONMENT)
    return parse_size(value, ENVIRONMENT) if value else DEFAULT_LIMIT


def ratio_bounded():
    """Whether members are held to RATIO as well: unless the size limit was given (the
    user's word that the file is trusted)."""
    return not os.environ.get(ENVIRONMENT)


def _expansion(info, archive_size):
    """The most member ``info`` may inflate to by its ratio: FLOOR, or RATIO times its
    compressed size (no more than the archive holds: a compressed size can lie too)."""
    if not ratio_bounded():
        return None
    return max(FLOOR, RATIO * min(info.compress_size, archive_size))


def _expands_too_much(label, name, size, packed, most):
    return ArchiveError(f"{label}: {name}: expands to more than {most} bytes ({size}) "
                        f"from {packed}, over {RATIO} times its compressed size; refused "
                        f"as a likely zip bomb (a trusted file: give --max-unpacked-size "
                        f"or {ENVIRONMENT})")


def shown(path):
    """What a file unpacked from an archive is called in messages (else its path)."""
    return _SHOWN.get(str(Path(path)), str(path))


def _too_large(label, name, size, most):
    return ArchiveError(f"{label}: {name}: unpacks to more than {most} bytes ({size}); "
                        f"refused as a likely zip bomb (raise the limit with "
                        f"--max-unpacked-size or {ENVIRONMENT})")


def _copy(z, info, out, label, most, expansion=None):
    """Stream one member into ``out``, counting, within ``most`` bytes and the member's
    ``expansion`` (by ratio, or None); returns the bytes written."""
    count = 0
    with z.open(info) as member:
        while chunk := member.read(_CHUNK):
            count += len(chunk)
            if count > most:
                raise _too_large(label, info.filename, f"at least {count}", most)
            if expansion is not None and count > expansion:
                raise _expands_too_much(label, info.filename, f"at least {count}",
                                        info.compress_size, expansion)
            out.write(chunk)
    return count


def _check_declared(label, info, most, expansion):
    """Refuse a member by its declared size, before a byte of it is written."""
    if info.file_size > most:
        raise _too_large(label, info.filename, f"declared {info.file_size}", most)
    if expansion is not None and info.file_size > expansion:
        raise _expands_too_much(label, info.filename, f"declared {info.file_size}",
                                info.compress_size, expansion)


def read_member(z, name, label):
    """The bytes of member ``name`` (an SSD, SSV, SSM), within the limit."""
    import io
    info = z.getinfo(name)
    most = limit()
    expansion = _expansion(info, _size(z))
    _check_declared(label, info, most, expansion)
    buffer = io.BytesIO()
    _copy(z, info, buffer, label, most, expansion)
    return buffer.getvalue()


def _target(folder, name, label):
    parts = PurePosixPath(name.replace("\\", "/")).parts
    if not parts or name.startswith(("/", "\\")) or ".." in parts or ":" in parts[0]:
        raise ArchiveError(f"{label}: {name}: a member outside the archive's folder")
    return Path(folder, *parts)


def extract(archive, folder, label=None, members=None):
    """Unpack ``members`` (default: all) of the zip ``archive`` into ``folder``, each and
    all together within the limit; a refused archive leaves nothing behind in the files
    it wrote. Returns the paths written by member name."""
    label = label or shown(archive)
    most = limit()
    written, total = {}, 0
    try:
        with zipfile.ZipFile(archive) as z:
            infos = [z.getinfo(m) for m in members] if members is not None else z.infolist()
            declared = sum(i.file_size for i in infos)
            size = _size(z)
            expansions = {i.filename: _expansion(i, size) for i in infos}
            for info in infos:
                _check_declared(label, info, most, expansions[info.filename])
            if declared > most:
                raise ArchiveError(f"{label}: its members unpack to {declared} bytes, more "
                                   f"than {most}; refused (raise the limit with "
                                   f"--max-unpacked-size or {ENVIRONMENT})")
            for info in infos:
                target = _target(folder, info.filename, label)
                if info.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                written[info.filename] = target
                with open(target, "wb") as out:
                    total += _copy(z, info, out, label, most - total,   # all, so far
                                   expansions[info.filename])
                _SHOWN[str(target)] = f"{label}: {info.filename}"
    except zipfile.BadZipFile as error:
        _remove(written)
        raise ArchiveError(f"{label}: not a valid zip archive ({error})") from None
    except BaseException:
        _remove(written)
        raise
    return written


def _size(z):
    """The bytes of an open zip's file."""
    try:
        return os.fstat(z.fp.fileno()).st_size
    except (AttributeError, OSError, ValueError):      # (a zip in memory)
        z.fp.seek(0, os.SEEK_END)
        return z.fp.tell()


def _remove(written):
    for path in written.values():
        try:
            path.unlink()
        except OSError:
            pass


def remove_tree(folder):
    """A folder of unpacked members, and their names in messages."""
    prefix = str(Path(folder))
    for key in [k for k in _SHOWN if k.startswith(prefix)]:
        del _SHOWN[key]
    shutil.rmtree(folder, ignore_errors=True)
