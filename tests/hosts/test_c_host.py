"""Our FMUs in a plain C host (tests/harness/host.c), loaded with dlopen as a tool does."""
import subprocess

import numpy as np
import pytest

from heli_cosim.blocks.python_fmus import BLOCKS, build_fmu
from heli_cosim.cli.main import make_system

from support.helpers import open_block, run
from support.chost import build_errors_host, build_host, clean_environment, fmu_argument
from support.chost import python_environment, run_host, write_plan
from support.host_cases import ALL_OUTPUTS, BAD_INPUT, fmpy_run
from support.system import need_program

COLUMNS = ["plant.elevation", "plant.pitch", "plant.travel", "plant.travel_true",
           "attitude_ctrl.Vf", "attitude_ctrl.Vb", "position_ctrl.pitch_ref"]


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    return build_host(tmp_path_factory.mktemp("host"))


@pytest.fixture(scope="module")
def square(fmus):
    system = make_system("square")
    for block, path in fmus.items():
        system.replace(block, path)
    return system


def test_host_links_no_python(host):
    needed = subprocess.run(["ldd", str(host)], capture_output=True, text=True).stdout
    assert "libpython" not in needed


@pytest.fixture(scope="module")
def square_in_fmpy(square):
    return fmpy_run(square, 200.0)


@pytest.mark.parametrize("preloaded", [False, True], ids=["no Python", "libpython preloaded"])
def test_closed_loop_in_the_c_host_matches_fmpy(host, square, square_in_fmpy, tmp_path,
                                                preloaded):
    """The 200 s square mission through the four FMUs. With no Python in the host's
    environment the launcher loads libpython; with it preloaded (LD_PRELOAD, PYTHONHOME)
    it uses that one. Same values as fmpy's run, bit for bit."""
    plan = write_plan(square, tmp_path, 200.0, record=COLUMNS)
    env = python_environment() if preloaded else clean_environment()
    done, timing, data = run_host(host, plan, tmp_path / "out.csv", env=env)
    assert done.returncode == 0, done.stderr
    assert timing["libpython_loaded_by_fmu"] == 1
    assert timing["libpython_mapped"] == 1         # what the native run must not show
    reference = square_in_fmpy
    assert len(data) == 20001
    for column in COLUMNS:
        assert np.array_equal(data[column], reference[column]), column
    print("C host, per call [us]:", {k: v for k, v in timing.items() if isinstance(v, dict)})


URI_FORMS = {
    "file:///path": lambda path: path.as_uri(),
    "file:/path": lambda path: f"file:{path}",
    "file://localhost/path": lambda path: f"file://localhost{path}",
    "bare path": str,
    "percent-encoded": lambda path: path.as_uri().replace("/resources", "/%72esources"),
}


def single_block_plan(fmu, block, folder, stop=0.1, record=(), parameters=None):
    system = make_system("hover")
    system.components = {block: fmu}
    system.connections = []
    system.parameters = {block: parameters or {}}
    return write_plan(system, folder, stop, record=record)


def test_four_native_fmus_fly_the_mission_with_no_python_in_the_process(
        host, native_fmus, square_in_fmpy, tmp_path):
    """The 200 s square mission, the four native FMUs in the plain C host: no libpython is
    mapped into the process at any point (checked in /proc/self/maps after the run), and
    every output of every block equals our master's run of the Python FMUs, to the bit."""
    system = make_system("square")
    for block, path in native_fmus.items():
        system.replace(block, path)
    plan = write_plan(system, tmp_path, 200.0, record=ALL_OUTPUTS)
    done, timing, data = run_host(host, plan, tmp_path / "out.csv", env=clean_environment())
    assert done.returncode == 0, done.stderr
    assert timing["libpython_mapped"] == 0 and timing["libpython_loaded_by_fmu"] == 0
    assert len(data) == 20001
    for column in COLUMNS:
        assert np.array_equal(data[column], square_in_fmpy[column]), column
    native_in_master = fmpy_run(system, 200.0)
    for column in ALL_OUTPUTS:
        assert np.array_equal(data[column], native_in_master[column]), column
    print("C host, native FMUs, loop [s]:", timing["loop_s"], "per call [us]:",
          {k: v for k, v in timing.items() if isinstance(v, dict)})


def test_native_plant_runs_without_libpython(host, fmus, native_fmus, tmp_path):
    """The native plant alone, open loop: no libpython is ever loaded in the process, and
    the result equals the Python plant's under fmpy."""
    native = native_fmus["plant"]
    columns = ["plant.elevation", "plant.pitch", "plant.travel"]
    voltages = {"Vf": 2.5, "Vb": 0.5}
    plan = single_block_plan(native, "plant", tmp_path / "run", 5.0, columns, voltages)
    done, timing, data = run_host(host, plan, tmp_path / "out.csv", env=clean_environment())
    assert done.returncode == 0, done.stderr
    assert timing["libpython_loaded_by_fmu"] == 0 and timing["libpython_mapped"] == 0
    with open_block(fmus, "plant") as c:
        _, python = run(c, 5.0, lambda t: voltages, [col.split(".")[1] for col in columns])
    for column in columns:
        assert np.array_equal(data[column], python[column.split(".")[1]]), column
    assert data["plant.elevation"][-1] > 0.01               # it flew


@pytest.mark.parametrize("form", URI_FORMS)
def test_resource_location_forms(host, fmus, tmp_path, form):
    """Every local form of the resource URI works (pythonfmu alone crashes on some)."""
    plan = single_block_plan(fmus["reference"], "reference", tmp_path,
                             record=["reference.elevation_ref"])
    resources = tmp_path / "reference" / "resources"
    plan.write_text(plan.read_text().replace(resources.as_uri(), URI_FORMS[form](resources)))
    done, _, data = run_host(host, plan, tmp_path / "out.csv", env=clean_environment())
    assert done.returncode == 0, done.stderr
    assert len(data) == 11


@pytest.mark.parametrize("uri", ["http://example.org/resources", "file://otherhost/x",
                                 "file:///nonexistent/resources"])
def test_bad_resource_location_fails_instantiate_with_a_message(host, fmus, tmp_path, uri):
    plan = single_block_plan(fmus["reference"], "reference", tmp_path)
    resources = (tmp_path / "reference" / "resources").as_uri()
    plan.write_text(plan.read_text().replace(resources, uri))
    done, _, _ = run_host(host, plan, tmp_path / "out.csv", env=clean_environment())
    assert done.returncode == 1                  # a clean failure, not a crash (< 0)
    assert "resource location" in done.stderr and "fmi2Instantiate failed" in done.stderr


def test_plain_pythonfmu_binary_needs_a_python_host(host, tmp_path):
    """What the launcher fixes: pythonfmu's own binary does not load in a C host."""
    plain = build_fmu("reference", tmp_path / "plain", launcher=False)
    plan = single_block_plan(plain, "reference", tmp_path / "run")
    done, _, _ = run_host(host, plan, tmp_path / "out.csv", env=clean_environment())
    assert done.returncode == 1 and "undefined symbol" in done.stderr
    done, _, _ = run_host(host, plan, tmp_path / "out.csv", env=python_environment())
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("frees", [True, False], ids=["frees instances", "exits without"])
def test_no_memory_error_at_exit(host, square, tmp_path, frees):
    """pythonfmu's binary frees its interpreter keeper twice at exit; with the launcher the
    whole run, exit included, has no invalid read or free (valgrind memcheck), also when
    the host exits without freeing its instances."""
    plan = write_plan(square, tmp_path, 0.05, record=["plant.elevation"])
    env = clean_environment()
    if not frees:
        env["HOST_EXIT_WITHOUT_FREEING"] = "1"
    valgrind = need_program("valgrind")
    done = subprocess.run([valgrind, "--error-exitcode=99", "--quiet", str(host), str(plan),
                           str(tmp_path / "out.csv")], capture_output=True, text=True,
                          env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Invalid" not in done.stderr


def test_pythonfmu_binary_alone_has_the_exit_defect(host, tmp_path):
    """The defect the launcher removes, shown on pythonfmu's own binary."""
    plain = build_fmu("reference", tmp_path / "plain", launcher=False)
    plan = single_block_plan(plain, "reference", tmp_path / "run", 0.05)
    valgrind = need_program("valgrind")
    done = subprocess.run([valgrind, "--quiet", str(host), str(plan),
                           str(tmp_path / "out.csv")], capture_output=True, text=True,
                          env=python_environment(), timeout=600)
    assert "Invalid read" in done.stderr and "finalizePythonInterpreter" in done.stderr


@pytest.mark.parametrize("valgrind", [False, True], ids=["plain", "valgrind"])
@pytest.mark.parametrize("block", BAD_INPUT)
def test_bad_input_to_native_fmus_in_a_c_host(native_fmus, tmp_path, block, valgrind):
    """Wrong GUID and non-local resource locations: fmi2Instantiate returns NULL with a
    message; doStep before initialisation, a NaN input, a parameter out of range, a fixed
    parameter set, a zero step: fmi2Error and the Python FMU's message, through the FMI
    logger; the instance goes on after fmi2Reset and is freed (valgrind: no error)."""
    if valgrind:
        need_program("valgrind")
    from fmpy import read_model_description
    exe = build_errors_host(tmp_path)
    binary, _, guid, uri = fmu_argument(native_fmus[block], tmp_path / "fmu").split(",")
    variables = {v.name: v.valueReference
                 for v in read_model_description(str(native_fmus[block])).modelVariables}
    name, parameter, bad, message, output = BAD_INPUT[block]
    command = [str(exe), binary, guid, uri, str(variables[name]) if name else "-",
               str(variables[parameter]), bad, str(variables[output])]
    if valgrind:
        command = ["valgrind", "--error-exitcode=99", "--leak-check=full", "--quiet", *command]
    done = subprocess.run(command, capture_output=True, text=True, env=clean_environment(),
                          timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    cases = {line.split()[1]: line.split(" message ", 1)[1] for line in done.stdout.splitlines()
             if line.startswith("case ") and " status " in line}
    status = {line.split()[1]: int(line.split()[3]) for line in done.stdout.splitlines()
              if line.startswith("case ")}
    where = f"bad ({BLOCKS[block]}): "
    assert status["wrong-guid"] == -1 and "GUID '{not-this-guid}' does not match" in \
        cases["wrong-guid"]
    for location in ("http-location", "remote-host-location", "relative-location"):
        assert status[location] == -1
        assert "resource location" in cases[location] and "not a local file URI" in \
            cases[location]
    assert status["doStep-before-initialisation"] == 3
    assert cases["doStep-before-initialisation"] == (
        where + "doStep called before the end of initialisation")
    if name:
        assert cases["nan-input"] == where + f"input '{name}' = nan is not finite"
    assert cases["parameter-out-of-range"] == where + message
    assert status["initialised-after-reset"] == 0
    assert cases["parameter-fixed"] == (
        where + f"parameter '{parameter}' is fixed; set it before the end of initialisation")
    assert cases["zero-step"] == where + "communication step 0.0 at t = 1.0 must be positive"
    assert "freed output" in done.stdout
