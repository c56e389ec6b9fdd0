"""The system C compiler, for the two binaries our build step makes itself: the launcher
in front of pythonfmu's binary (fmus/common/launcher) and the native plant."""
import os
import shutil
import subprocess
from pathlib import Path

import fmpy

from ..cache import cache_dir, ensure, is_elf_whole
from ..errors import HeliCosimError


class BuildError(HeliCosimError, RuntimeError):
    """A build step failed; the message names the block or the file."""


def fmi_headers():
    """The FMI 2.0 headers that ship with fmpy (its c-code folder)."""
    folder = Path(fmpy.__file__).parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise BuildError(f"FMI 2.0 headers not found in {folder} (fmpy's c-code folder)")
    return folder


def compiler():
    """$CC, else cc or gcc on the PATH; None if there is none."""
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def compile_shared(sources, output, include_dirs=(), flags=(), libraries=()):
    """Compile C sources into a shared library; errors name the compiler's complaint."""
    cc = compiler()
    if not cc:
        raise BuildError("no C compiler found (set CC, or install gcc)")
    command = [cc, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", *flags,
               f"-I{fmi_headers()}", *(f"-I{d}" for d in include_dirs),
               *map(str, sources), "-o", str(output), *(f"-l{lib}" for lib in libraries)]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"compiling {', '.join(Path(s).name for s in sources)} failed:\n"
                           f"{done.stderr.strip()}")
    return Path(output)


def cached_library(name, sources, libraries=(), file_name="lib.so", include_dirs=()):
    """A shared library compiled from ``sources`` once into the cache folder ``name``,
    by one process at a time (cache.ensure)."""
    return ensure(cache_dir() / name / file_name,
                  lambda path: compile_shared(sources, path, include_dirs,
                                              libraries=libraries),
                  is_elf_whole)
