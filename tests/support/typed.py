"""Typed connections between two FMUs of ours (the hand-written C TypedSource and the
pythonfmu TypedCounter, FMI 2.0; TypedCounter3, FMI 3.0): Integer, Enumeration, Boolean,
String and Real values in both directions, and the rows the master must record, for the
tests of typed connections, of FMI 3.0's types and of memory (valgrind)."""
import shutil
import zipfile

from heli_cosim.building.toolchain import compile_shared
from heli_cosim.system.system import Connection, System

from . import TESTS

HERE = TESTS
STEP, STOP = 0.01, 0.2


def build_typed_source(folder):
    """TypedSource.fmu, the C FMI 2.0 FMU of tests/fmus/typed_source, built into folder."""
    source = HERE / "fmus" / "typed_source"
    tree = folder / "TypedSource"
    (tree / "binaries" / "linux64").mkdir(parents=True)
    compile_shared([source / "model.c", source.parent / "fmi2_unsupported.c"],
                   tree / "binaries" / "linux64" / "TypedSource.so")
    shutil.copy(source / "modelDescription.xml", tree)
    c_fmu = folder / "TypedSource.fmu"
    with zipfile.ZipFile(c_fmu, "w") as z:
        for path in tree.rglob("*"):
            z.write(path, path.relative_to(tree).as_posix())
    return c_fmu


CONNECTIONS = [Connection("src", "phase", "ctr", "increment"),     # Enumeration -> Integer
               Connection("src", "high", "ctr", "enabled"),        # Boolean
               Connection("src", "label", "ctr", "prefix"),        # String
               Connection("src", "x", "ctr", "u"),                 # Real
               Connection("ctr", "count", "src", "offset")]        # Integer, fed back


def expected_rows(level=0.5, stop=STOP):
    """The two FMUs' documented behaviour under the master's step semantics: the counter
    (whose undeclared dependencies make it direct feedthrough) is fed first, then the
    source gets the counter's count; then both step."""
    n, offset, t = 0, 0, 0.0
    count, odd, label, y = 0, 0, "n0", 0.0
    rows = []
    for k in range(int(round(stop / STEP)) + 1):
        t = k * STEP
        steps = n + offset
        src = [steps, n % 3 + 1, int(steps % 4 >= 2), f"s{steps}", (k * STEP if k else 0.0)
               + level]
        increment, enabled, prefix, u = src[1], src[2], src[3], src[4]
        rows.append([t, *src, count, odd, label, y])
        if enabled:
            count += increment
        odd, label, y = int(count % 2 == 1), f"{prefix}{count}", 2.0 * u
        offset = rows[-1][6]            # the count fed to the source at t_k
        n += 1
    return rows


MODE = Connection("src", "phase", "ctr", "mode")        # FMI 2.0 -> FMI 3.0 Enumeration


def mixed(source, counter3, connections=CONNECTIONS + [MODE]):
    return System({"src": source, "ctr": counter3}, list(connections))
