"""Our master's process under valgrind memcheck (tests/support/memcheck.py): no invalid read,
write or free anywhere in it, and no definite leak made by our code, for the three kinds
of runs that put foreign and compiled code in one Python process: the mixed FMI 2.0 / 3.0
typed archive (a C FMU, a plain pythonfmu3 FMU, our values code), a mission of our Python
FMUs (our launcher in front of pythonfmu) through the compiled stepper, and a mission of
the native FMUs through the compiled stepper.

The archive run is the one that aborted once with "corrupted double-linked list": a plain
pythonfmu3 binary writes into its freed interpreter keeper at exit unless our master
empties that keeper (heli_cosim/fmi/keeper.py); memcheck shows that write on every run
("Invalid read" in finalizePythonInterpreter, its lock xadd), so this test fails
deterministically without the fix.

The missions are short (the first MISSION_STOP s of the square mission, not its 200 s):
under memcheck a simulated second of the Python FMUs costs about a second of CPU, and
every FMI call of a run and every path of the stepper is taken in its first steps."""
import subprocess
import sys
from pathlib import Path

import pytest

from heli_cosim.blocks.python_fmus import BLOCKS
from heli_cosim.blocks.native import native_identifier
from heli_cosim.ssp.archive import Experiment, export_ssp

from support.fmi3_fmus import HERE, pythonfmu3_build
from support.memcheck import memcheck, memory_errors, our_leaks
from support.typed import STEP, STOP, build_typed_source, expected_rows, mixed

MISSION = Path(__file__).parents[1] / "support" / "memcheck_mission.py"
MISSION_STOP = 5.0


def report(findings):
    return "\n".join(map(str, findings[:5]))


def test_the_mixed_archive_is_clean_under_memcheck(tmp_path):
    """The archive of test_fmi3_typed.py through ``heli-cosim run --system``: the run
    completes with every row, and memcheck finds no memory error in the whole process,
    exit included, and no definite leak made by the C typed source."""
    source = build_typed_source(tmp_path)
    (tmp_path / "ctr").mkdir()
    counter3 = pythonfmu3_build(HERE / "typed_counter3.py", tmp_path / "ctr", "TypedCounter3")
    archive = export_ssp(mixed(source, counter3), tmp_path / "mixed.ssp",
                         Experiment(0.0, STOP, STEP))
    done, findings = memcheck([sys.executable, "-m", "heli_cosim.cli.main", "run", "--system",
                               archive, "--out", tmp_path / "out"], tmp_path / "memcheck.xml")
    assert done.returncode == 0, done.stderr[-3000:]
    rows = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert len(rows) == len(expected_rows()) + 1
    errors = memory_errors(findings)
    assert not errors, report(errors)
    leaks = our_leaks(findings, lambda obj: obj.endswith("/TypedSource.so"))
    assert not leaks, report(leaks)


def _ours(identifiers):
    """Our binaries in a mission: the FMUs' own (our launcher, or the native FMU; not
    pythonfmu's beside the launcher) and the compiled stepper."""
    names = {f"/{identifier}.so" for identifier in identifiers}
    return lambda obj: any(obj.endswith(n) for n in names) or "/stepper-" in obj


@pytest.mark.parametrize("kind", ["python", "native"])
def test_a_mission_through_the_compiled_stepper_is_clean_under_memcheck(
        fmus, native_fmus, tmp_path, kind):
    """MISSION_STOP s of the square mission in our master, through the compiled stepper
    (memcheck_mission.py exits 1 if the run fell back to the Python loop): our Python FMUs
    (launcher and its fast path, pythonfmu behind it), or the four native FMUs. No memory
    error in the process, no definite leak from our launcher, native FMUs or stepper."""
    paths = fmus if kind == "python" else native_fmus
    identifiers = [BLOCKS[b] if kind == "python" else native_identifier(b) for b in BLOCKS]
    done, findings = memcheck(
        [sys.executable, MISSION, "square", MISSION_STOP, "compiled",
         *(f"{block}={path}" for block, path in paths.items())], tmp_path / "memcheck.xml")
    assert done.returncode == 0, done.stdout + done.stderr[-3000:]
    assert f"loop compiled rows {int(MISSION_STOP / 0.01) + 1}" in done.stdout
    errors = memory_errors(findings)
    assert not errors, report(errors)
    leaks = our_leaks(findings, _ours(identifiers))
    assert not leaks, report(leaks)
