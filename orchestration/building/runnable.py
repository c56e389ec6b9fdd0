"""Each component's runnable FMU, prepared once before a run: the building step between a
system's description and the master that loads it.

A system names an FMU file per component and what it asks of it (its interface, whether
it runs in a process of its own, --isolate); whether that file runs here as it is, and if
not what is made of it, is this module's to find out and to build. ``runnable`` answers
for one FMU: as it is, in this process; compiled from the sources it carries where it
has no binary for this machine (``sources``); in a process of its own (isolated) or,
with only an x86_64 Windows binary, under wine (``out_of_process``). An FMU none of
these make runnable is refused (``NotRunnable``: one line naming it and what it
carries) before anything is instantiated. ``prepare`` does it for every component of a
system once and hands the system the answers, which ``System.route`` then gives: the
system describes, this builds.
"""
import platform
import zipfile
from pathlib import Path
from typing import NamedTuple

from ..fmi.clocks import has_clocks
from ..fmi.standards import standard
from .toolchain import BuildError

WINDOWS_FOLDER = {2: "win64", 3: "x86_64-windows"}

_NAMES = {}                # FMU file version -> its member names


class NotRunnable(BuildError, ValueError):
    """An FMU that nothing makes runnable on this machine (bad input, as a system that
    does not fit together); names it and why."""


class Runnable(NamedTuple):
    """The FMU file the master loads for a component, and how it runs: ``how`` None in
    this process as it is, else a phrase for the terminal and the summary (how_run)."""
    path: Path
    how: str = None


def zip_names(path):
    """The member names of an FMU file, read once per file version."""
    st = Path(path).stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    if key not in _NAMES:
        with zipfile.ZipFile(path) as z:
            _NAMES[key] = frozenset(z.namelist())
    return _NAMES[key]


def binary_platforms(path):
    """The binaries/ folders an FMU carries a library in (win64, x86_64-linux, ...)."""
    return sorted({n.split("/")[1] for n in zip_names(path)
                   if n.startswith("binaries/") and n.count("/") == 2
                   and n.rsplit(".", 1)[-1] in ("so", "dll", "dylib")})


def missing_binary(path, md, interface_name=None):
    """The path in the FMU of the binary this machine would load for that interface (its
    standard's platform folder), if the FMU lacks it; None if it has it. Remembered per
    file version."""
    binary = standard(md).binary(md, interface_name)
    return None if binary in zip_names(path) else binary


def runnable(component, path, md, interface, isolated):
    """The Runnable of ``component``'s FMU ``path`` (model description ``md``) run
    through ``interface``, in a process of its own if ``isolated``: built here where it
    must be (compiled, wrapped; each product cached), NotRunnable where nothing makes it
    run on this machine."""
    binary = missing_binary(path, md, interface)
    how = []
    if binary is not None:
        from .sources import ensure_compiled, why_not
        not_compiled = why_not(path, md, interface)
        if not_compiled is None:        # sources for this machine: compiled here
            path, binary = ensure_compiled(path, md, interface), None
            how.append("compiled from its sources")
    if binary is None and not isolated:
        return Runnable(path, ", ".join(how) or None)
    if has_clocks(md):          # (the proxy forwards no clock calls: refused here)
        raise NotRunnable(
            f"{component}: the FMU {Path(path).name} has clocks, and an FMU in a process "
            "of its own (--isolate, or a Windows binary under wine) gets no clock calls "
            "forwarded; run it in this process")
    from .out_of_process import out_of_process, wine
    if binary is None:
        how.append("in its own process (--isolate)")
        return Runnable(out_of_process(path, "native"), ", ".join(how))
    carried = binary_platforms(path)
    windows = Path(binary).parent.with_name(WINDOWS_FOLDER[standard(md).version]).as_posix()
    if f"{windows}/{Path(binary).stem}.dll" in zip_names(path) and \
            platform.system() == "Linux" and platform.machine() in ("x86_64", "AMD64"):
        if wine() is None:
            raise NotRunnable(
                f"{component}: the FMU {Path(path).name} carries binaries for "
                f"{', '.join(carried)} only; this machine runs its x86_64 Windows binary "
                "under wine, which is not installed (Debian: apt-get install wine64)")
        return Runnable(out_of_process(path, "wine"),
                        "Windows binary, under wine, in its own process")
    raise NotRunnable(
        f"{component}: the FMU {Path(path).name} has no binary for this platform "
        f"({binary}); it carries {', '.join(carried) or 'no binary'}, and its sources "
        f"are not compiled: {not_compiled}")


def prepare(system):
    """Every component of ``system`` made runnable, once per FMU file, interface and
    isolation asked (a campaign's many runs of one system build nothing again), and
    handed to the system (``System.run_as``); returns {component: Runnable}. Called
    after ``System.check``, so that what does not fit is named before anything is
    built."""
    for name in system.components:
        if system.prepared(name) is None:
            system.run_as(name, runnable(name, system.components[name],
                                         system.description(name), system.interface(name),
                                         system.is_isolated(name)))
    return {name: system.route(name) for name in system.components}


__all__ = ["Runnable", "NotRunnable", "runnable", "prepare", "missing_binary",
           "binary_platforms", "zip_names"]
