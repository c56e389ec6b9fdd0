"""An FMI 3.0 plant made by pythonfmu3 alone (tests/fmus/fmi3_plant.py over our plain
plant model): no output dependencies declared, so it forms an algebraic loop with the
attitude controller; the fixed-point loop resolves it and the run equals the FMI 2.0 run
bit for bit. A Python exception in its do_step is fmi3Fatal, and pythonfmu3 0.3.4's binary
has released its objects by then: the master calls nothing of that FMU again (calling
fmi3FreeInstance crashes the process, shown here under Python's debug allocator)."""
import json
import subprocess
import sys
import textwrap
import zipfile

import pytest

from heli_cosim.fmi.component import Component
from heli_cosim.master.master import Master, propagation_plan
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.helicopter.runner import make_system

from support.fmi3_fmus import STOP, build_pythonfmu3_plant
from support.helpers import spy_on_close
from support.cli import cli

@pytest.fixture(scope="module")
def plant3(tmp_path_factory):
    return build_pythonfmu3_plant(tmp_path_factory.mktemp("pythonfmu3"))


def test_pythonfmu3_declares_no_dependencies_so_the_plant_closes_a_loop(plant3):
    system = make_system("square", replaces=[f"plant={plant3}"])
    md = system.description("plant")
    assert md.fmiVersion == "3.0" and all(u.dependencies is None for u in md.outputs)
    time = next(v for v in md.modelVariables if v.name == "time")
    assert time.valueReference == 0 and time.causality == "independent"
    comps = {name: Component(name, path, system.description(name))
             for name, path in system.components.items()}
    plan, _ = propagation_plan(comps, system.connections)
    loops = [sorted(group) for group, is_loop in plan if is_loop]
    assert loops == [["attitude_ctrl", "plant"]]


def test_the_pythonfmu3_plant_converges_to_the_fmi2_run(plant3, fmi2_run, tmp_path, capsys):
    """``run --replace plant=HelicopterPlant3.fmu``: the plant's outputs do not move with
    its inputs within a point, so the iteration converges in its second pass and the
    results are the FMI 2.0 run's, the same text."""
    code, out, err = cli(capsys, "run", "--mission", "square", "--stop-time", STOP,
                         "--replace", f"plant={plant3}", "--out", tmp_path)
    assert code == 0, err
    ours = (tmp_path / "results.csv").read_text()
    assert len(ours.splitlines()) == 6002
    assert ours == (fmi2_run / "results.csv").read_text()


def test_a_loop_that_cannot_converge_in_one_pass_is_named(plant3):
    """With the iteration cap at 1 the loop cannot be shown converged: the error names it
    (the loop handling is really in the path)."""
    system = make_system("square", replaces=[f"plant={plant3}"])
    result = Master(system, loop_iterations=1).run(0.1)
    assert not result.completed
    assert "algebraic loop through" in result.error and "plant" in result.error


def test_an_exception_in_do_step_is_fmi3_fatal_and_nothing_is_called_after(plant3, tmp_path,
                                                                          monkeypatch):
    fmu = tmp_path / "Raising3.fmu"                    # (fatal for the rest of the process)
    fmu.write_bytes(plant3.read_bytes())
    system = make_system("hover", replaces=[f"plant={fmu}"])
    system.set_parameter("plant", "fail_at", 0.5)
    master = Master(system)
    calls = spy_on_close(Master, monkeypatch)
    recorder = MemoryRecorder()
    result = master.run(1.0, [recorder])
    assert not result.completed and result.fatal
    assert result.error == ("plant: doStep failed at t = 0.5 s (fmi3Fatal): plant: failing "
                            "at t = 0.5 as asked")
    assert result.last_time == pytest.approx(0.5) and len(recorder.rows) == 51
    assert not [c for c in calls if c.startswith("plant.")]
    assert "attitude_ctrl.terminate" in calls and "attitude_ctrl.freeInstance" in calls


def test_the_command_line_ends_cleanly_after_the_fatal(plant3, tmp_path):
    done = subprocess.run([sys.executable, "-X", "dev", "-m", "heli_cosim.cli.main", "run",
                           "--mission", "hover", "--stop-time", "1", "--replace",
                           f"plant={plant3}", "--set", "plant.fail_at=0.3", "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 1, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines == ["heli-cosim: run stopped: plant: doStep failed at t = 0.3 s "
                     "(fmi3Fatal): plant: failing at t = 0.3 as asked; results up to "
                     f"t = 0.3 s kept in {tmp_path / 'results.csv'}; summary: "
                     f"{tmp_path / 'summary.json'}"]
    assert json.loads((tmp_path / "summary.json").read_text())["completed"] is False
    assert len((tmp_path / "results.csv").read_text().splitlines()) == 32


AFTER_FATAL = textwrap.dedent('''
    import gc, sys, weakref
    from heli_cosim.fmi.component import Component
    from heli_cosim.fmi.failures import ComponentError
    c = Component("plant", sys.argv[1])
    c.instantiate(); c.set("fail_at", 0.0); c.start(0.0, 1.0); c.exit_initialization()
    cls = sys.modules["fmi3_plant"].HelicopterPlant3
    slave = weakref.ref(next(o for o in gc.get_objects() if type(o) is cls))
    try:
        c.do_step(0.0, 0.01)
    except ComponentError as error:
        print("status", error.status)
    gc.collect()
    print("slave alive after the exception:", slave() is not None, flush=True)
    before = sys.getrefcount(cls)
    if sys.argv[2] == "free":
        c.instance.fmi3FreeInstance(c.instance.component)
    print("class released again:", before - sys.getrefcount(cls), flush=True)
    print("done", flush=True)
''')


@pytest.mark.parametrize("free", [False, True])
def test_pythonfmu3_releases_its_objects_twice_after_an_exception(plant3, tmp_path, free):
    """What the master's rule avoids: pythonfmu3 0.3.4's error handler releases the slave,
    its class and its log queue (cleanPyObject) and leaves the pointers set, so the slave
    is gone right after the exception and fmi3FreeInstance releases them again: the class
    first (its reference count one lower), then the freed slave, which is undefined: a
    crash under the debug allocator, mostly, or nothing visible where the freed memory
    happens to hold up (seen once in a full run of the suite). Without that call the
    process ends normally and the class keeps its count."""
    script = tmp_path / "after_fatal.py"
    script.write_text(AFTER_FATAL)
    done = subprocess.run([sys.executable, "-X", "dev", str(script), str(plant3),
                           "free" if free else "keep"], capture_output=True, text=True,
                          timeout=120)
    assert "status 4" in done.stdout
    assert "slave alive after the exception: False" in done.stdout
    if free:
        crashed = done.returncode != 0 and "done" not in done.stdout
        assert crashed or "class released again: 1\ndone" in done.stdout, done.stdout
    else:
        assert done.returncode == 0 and "class released again: 0\ndone" in done.stdout, \
            done.stderr


def test_with_its_dependencies_declared_it_runs_in_the_compiled_loop(plant3, tmp_path):
    """The same FMU with ``dependencies=""`` written on its outputs (what they are): no
    loop, so the compiled loop calls pythonfmu3's binary from C, with the same results."""
    fmu = tmp_path / "DeclaredPlant3.fmu"
    with zipfile.ZipFile(plant3) as zin, zipfile.ZipFile(fmu, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                for vr in sorted({u.split('"')[1] for u in text.split("<Output ")[1:]}):
                    text = text.replace(f'<Output valueReference="{vr}"/>',
                                        f'<Output valueReference="{vr}" dependencies=""/>')
                assert text.count('dependencies=""') == 9
                data = text.encode()
            zout.writestr(item, data)
    master = Master(make_system("square", replaces=[f"plant={fmu}"]))
    recorder = MemoryRecorder()
    assert master.run(float(STOP), [recorder]).completed
    assert master.loop_used == "compiled"
    fmi2 = MemoryRecorder()
    assert Master(make_system("square")).run(float(STOP), [fmi2]).completed
    assert recorder.rows == fmi2.rows
