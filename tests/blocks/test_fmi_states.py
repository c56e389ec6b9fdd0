"""The master honours FMI 2.0's error states (§2.1.3) with FMUs of other exporters.

pythonfmu's own binary (a plant built by plain pythonfmu, not our build step) reports
every Python exception as fmi2Fatal: after it no function of that FMU may be called, not
even fmi2FreeInstance (pythonfmu's binary then releases its objects a second time, which
crashed the process in the next import). After fmi2Error only fmi2FreeInstance or
fmi2Reset; after fmi2Discard the instance may still be terminated. A fatal run ends with
one line and exit 1, its results kept. Fatal runs go to subprocesses: the FMU is corrupt.
"""
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from pythonfmu import FmuBuilder

from heli_cosim.fmi.component import ERROR
from heli_cosim.fmi.failures import ComponentError
from heli_cosim.master.master import Master
from heli_cosim.cli.main import make_system

from support.helpers import spy_on_close

HERE = Path(__file__).parents[1]      # (tests/)


@pytest.fixture(scope="module")
def plain_plants(tmp_path_factory):
    """Plant stand-ins built by pythonfmu alone: one raising, one discarding."""
    folder = tmp_path_factory.mktemp("plain")
    return {name: Path(FmuBuilder.build_FMU(HERE / "fmus" / f"{name}.py", dest=folder))
            for name in ("raising_plant", "failing_plant")}


def heli_cosim(*args):
    return subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("fail_in, expected, last", [
    (1, "plant: doStep failed at t = 0.5 s (fmi2Fatal): RuntimeError: rotor model diverged "
        "at t = 0.5", 0.5),
    (2, "plant: exitInitializationMode failed (fmi2Fatal): RuntimeError: no calibration data",
     None),
    (3, "plant: fmi2GetReal failed at t = 0.5 s (fmi2Fatal): RuntimeError: elevation sensor "
        "lost at t = 0.5", 0.49),
], ids=["doStep", "exitInitializationMode", "getter"])
def test_a_fatal_fmu_ends_the_run_with_one_line(plain_plants, tmp_path, fail_in, expected, last):
    done = heli_cosim("run", "--mission", "hover", "--stop-time", 2, "--replace",
                      f"plant={plain_plants['raising_plant']}", "--set", f"plant.fail_in={fail_in}",
                      "--set", "plant.fail_at=0.5", "--out", tmp_path)
    assert done.returncode == 1, done.stderr             # not a crash (negative), not 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], done.stderr
    assert "Fatal py exception" not in done.stderr and "PyObject_" not in done.stderr
    if last is None:
        assert "failed before its first step" in lines[0]
    else:
        times = np.loadtxt(tmp_path / "results.csv", delimiter=",", skiprows=1)[:, 0]
        assert times[-1] == pytest.approx(last)


def test_a_pythonfmu_discard_is_the_fmus_end_of_the_run(plain_plants, tmp_path):
    """pythonfmu answers a do_step that returns False with fmi2Discard and fmi2Terminated
    true: the FMU ended the simulation, a completed run (as fmpy takes it); a Discard that
    is no end: tests/fmi/test_fmu_ends.py."""
    done = heli_cosim("run", "--mission", "hover", "--stop-time", 2, "--replace",
                      f"plant={plain_plants['failing_plant']}", "--set", "plant.fail_at=0.5",
                      "--out", tmp_path)
    assert done.returncode == 0, done.stderr
    assert ("plant ended the simulation in its doStep at t = 0.5 s (fmi2Discard, "
            "fmi2Terminated), before the stop time 2 s") in done.stdout


CALLS_AFTER_FATAL = textwrap.dedent('''
    import sys
    from heli_cosim.fmi.component import Component
    from heli_cosim.fmi.failures import ComponentError
    path = sys.argv[1]
    calls = []
    first, second = Component("first", path), Component("second", path)
    for c in (first, second):
        c.instantiate()
        c.set("fail_in", 1)
        c.set("fail_at", 0.0)
        c.start(0.0, 1.0)
        c.exit_initialization()
        for name in ("terminate", "freeInstance", "reset", "doStep", "getReal"):
            original = getattr(c.instance, name)
            setattr(c.instance, name, lambda *a, _n=name, _c=c.name, _o=original:
                    calls.append(f"{_c}.{_n}") or _o(*a))
    try:
        first.do_step(0.0, 0.01)
    except ComponentError as error:
        print("error:", error, "fatal:", error.fatal)
    calls.clear()                           # (the failing doStep itself)
    first.close()
    second.close()
    print("calls after fatal:", calls)
    try:
        Component("third", path).instantiate()
    except ComponentError as error:
        print("again:", error)
    # pythonfmu's fatal path released objects the other instance shares: the interpreter's
    # own finalisation may trip over them, so this host exits as heli-cosim does then
    sys.stdout.flush()
    import os
    os._exit(0)
''')


def test_after_fatal_no_function_of_that_fmu_is_called(plain_plants, tmp_path):
    """Neither the failed instance nor another instance of the same FMU gets a call,
    fmi2FreeInstance included, and the FMU cannot be instantiated again in the process."""
    script = tmp_path / "fatal.py"
    script.write_text(CALLS_AFTER_FATAL)
    done = subprocess.run([sys.executable, str(script), str(plain_plants["raising_plant"])],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "fatal: True" in done.stdout
    assert "calls after fatal: []" in done.stdout
    assert "again: third: RaisingPlant.fmu reported fmi2Fatal earlier" in done.stdout


def test_after_an_error_only_free_is_called(fmus, monkeypatch):
    """Our FMUs report fmi2Error (through the launcher): the failed instance is freed, not
    terminated; the others are terminated and freed."""
    system = make_system("hover")
    system.set_parameter("plant", "Vop", -1.0)      # fails exitInitializationMode
    master = Master(system)
    calls = spy_on_close(Master, monkeypatch)
    result = master.run(1.0)
    assert not result.completed and "Vop" in result.error and "(fmi2" not in result.error
    assert "plant.freeInstance" in calls and "plant.terminate" not in calls
    for name in ("reference", "position_ctrl", "attitude_ctrl"):
        assert f"{name}.freeInstance" in calls
    assert ComponentError("x").status == ERROR
