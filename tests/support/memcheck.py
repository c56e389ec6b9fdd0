"""valgrind memcheck around one process, its findings read from valgrind's XML report.

Used on Python processes (our master with Python and C FMUs, the compiled stepper), so:
* CPython's allocator is bypassed (PYTHONMALLOC=malloc): every object is a malloc block
  memcheck can check and attribute;
* uninitialised-value tracking is off (--undef-value-errors=no): in CPython 3.11
  medium_value() multiplies the size 0 of the int zero by its never-written digit, which
  memcheck cannot see is 0, so every later use of the small int 0 (the eval loop, the
  GC, dicts) is reported; what is checked is what corrupts a heap: invalid reads and
  writes, invalid and mismatched frees, overlapping copies, and definite leaks;
* CPython's own false reports are suppressed by tests/valgrind/cpython.supp (each
  explained there), nothing else;
* --keep-debuginfo=yes: fmpy unloads an FMU's binary at fmi2FreeInstance, and the stacks
  of its leaks would lose their names without it.
A definite leak is ours when the frame that made it (the innermost outside valgrind,
the C and C++ runtimes and libpython) is in one of our binaries.
"""
import os
import subprocess
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from .system import need_program

SUPPRESSIONS = Path(__file__).parents[1] / "valgrind" / "cpython.supp"
# where an allocation is only passed through: valgrind's replacements, the runtimes, Python
RUNTIMES = ("vgpreload_", "/libc.so", "/libstdc++.so", "/libpython3", "/ld-linux")


@dataclass
class Finding:
    kind: str               # valgrind's: InvalidRead, InvalidFree, Leak_DefinitelyLost, ...
    what: str
    frames: list            # (function, object file) from the innermost out

    def made_in(self):
        """The object file of the innermost frame outside the runtimes (None: none)."""
        return next((obj for _, obj in self.frames
                     if obj and not any(r in obj for r in RUNTIMES)), None)

    def __str__(self):
        stack = "\n".join(f"    {fn or '?'} ({obj or '?'})" for fn, obj in self.frames[:12])
        return f"{self.kind}: {self.what}\n{stack}"


def memcheck(command, xml_file, env=None, timeout=600):
    """Run ``command`` under memcheck; (completed process, [Finding]), suppressed ones
    left out. The XML report must be complete (valgrind finished)."""
    valgrind = need_program("valgrind")
    env = dict(os.environ if env is None else env, PYTHONMALLOC="malloc")
    done = subprocess.run(
        [valgrind, "--tool=memcheck", "--undef-value-errors=no", "--leak-check=full",
         "--show-leak-kinds=definite", "--errors-for-leak-kinds=definite",
         "--keep-debuginfo=yes", "--num-callers=40", f"--suppressions={SUPPRESSIONS}",
         "--xml=yes", f"--xml-file={xml_file}", *map(str, command)],
        capture_output=True, text=True, env=env, timeout=timeout)
    root = ET.parse(xml_file).getroot()
    assert root.find("status[state='FINISHED']") is not None, "valgrind did not finish"
    findings = []
    for error in root.findall("error"):
        what = error.findtext("xwhat/text") or error.findtext("what") or ""
        frames = [(f.findtext("fn"), f.findtext("obj")) for f in error.find("stack")]
        findings.append(Finding(error.findtext("kind"), what, frames))
    return done, findings


def memory_errors(findings):
    """Everything but leaks: invalid reads/writes/frees, mismatched frees, overlaps."""
    return [f for f in findings if not f.kind.startswith("Leak_")]


def our_leaks(findings, ours):
    """The definite leaks made in an object file for which ``ours(path)`` is true."""
    return [f for f in findings if f.kind == "Leak_DefinitelyLost"
            and f.made_in() and ours(f.made_in())]
