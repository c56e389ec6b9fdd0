"""Every native FMU (FMI 2.0 and 3.0) and both launchers built with
-fsanitize=address,undefined (sanitized.py), in the C test hosts built the same way: the
square mission and the bad-input cases run with no sanitizer report (LeakSanitizer's at
exit included where no Python is in the process: sanitized.py says why), and the mission's results are those of our master's run of the same
FMUs (the sanitized build computes what the plain one does)."""
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description

from heli_cosim.blocks.native import ensure_native
from heli_cosim.blocks.python_fmus import ensure_built
from heli_cosim.fmi.standards import standard

from support import sanitized
from support.chost import ERRORS_SOURCE, HOST_SOURCE, clean_environment, fmu_argument, run_host
from support.chost import write_plan
from support.host_cases import ALL_OUTPUTS, BAD_INPUT, fmpy_run, square_system

STOP = 200.0


@pytest.fixture(scope="module")
def hosts(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sanitized")
    sanitized.need_sanitizers(folder)
    return {"host": sanitized.build_host(HOST_SOURCE, folder),
            "errors": sanitized.build_host(ERRORS_SOURCE, folder, ("dl", "m"))}


def sanitize_extracted(folder, paths):
    """Replace each extracted FMU's binary with its sanitized build."""
    for name, fmu in paths.items():
        md = read_model_description(str(fmu))
        binary = folder / name / standard(md).binary(md)
        if md.coSimulation.modelIdentifier.endswith("Native"):
            sanitized.sanitize_native(binary)
        else:
            sanitized.sanitize_launcher(binary, standard(md).version)
        assert b"__asan_init" in binary.read_bytes(), binary      # the sanitized one


FMU_SETS = {"native FMI 2.0": lambda: ensure_native(),
            "native FMI 3.0": lambda: ensure_native(fmi_version=3),
            "python FMI 2.0": lambda: ensure_built(),
            "python FMI 3.0": lambda: ensure_built(fmi_version=3)}


@pytest.mark.parametrize("kind", FMU_SETS)
def test_the_square_mission_has_no_sanitizer_report(hosts, tmp_path, kind):
    """The whole 200 s mission in the sanitized C host; every output of every block
    equals our master's run of the same (unsanitized) FMUs, to the bit."""
    paths = FMU_SETS[kind]()
    system = square_system(paths)
    plan = write_plan(system, tmp_path, STOP, record=ALL_OUTPUTS)
    sanitize_extracted(tmp_path, paths)
    env = sanitized.environment(clean_environment(), python=kind.startswith("python"))
    done, _, data = run_host(hosts["host"], plan, tmp_path / "out.csv", env=env)
    assert not sanitized.reports(done.stderr), done.stderr[-4000:]
    assert done.returncode == 0, done.stderr[-4000:]
    assert len(data) == int(STOP / 0.01) + 1
    reference = fmpy_run(system, STOP)
    for column in ALL_OUTPUTS:
        assert np.array_equal(data[column], reference[column]), column


@pytest.mark.parametrize("kind", ["native FMI 2.0", "python FMI 2.0"])
@pytest.mark.parametrize("block", BAD_INPUT)
def test_bad_input_has_no_sanitizer_report(hosts, tmp_path, kind, block):
    """tests/harness/native_errors.c's cases (wrong GUID, bad resource locations, doStep
    before initialisation, a NaN input, a parameter out of range, reset, a fixed
    parameter set, a zero step, free) on the sanitized FMU, to the end ("freed output")
    with no sanitizer report. A native FMU answers every case as FMI 2.0 says (exit 0);
    a Python one does not, which is no memory matter and not checked here (pythonfmu
    accepts a wrong GUID: test_c_host.py's cases are the native FMUs')."""
    fmu = FMU_SETS[kind]()[block]
    binary, _, guid, uri = fmu_argument(fmu, tmp_path / block).split(",")
    sanitize_extracted(tmp_path, {block: fmu})
    variables = {v.name: v.valueReference
                 for v in read_model_description(str(fmu)).modelVariables}
    name, parameter, bad, _, output = BAD_INPUT[block]
    python = kind.startswith("python")
    done = subprocess.run(
        [str(hosts["errors"]), binary, guid, uri, str(variables[name]) if name else "-",
         str(variables[parameter]), bad, str(variables[output])], capture_output=True,
        text=True, timeout=300, env=sanitized.environment(clean_environment(), python))
    assert not sanitized.reports(done.stderr), done.stderr[-4000:]
    assert "case zero-step status 3" in done.stdout and "freed output" in done.stdout, \
        done.stdout + done.stderr[-3000:]
    assert done.returncode in ((0, 1) if python else (0,)), done.stdout + done.stderr[-3000:]


# The clocked controllers have no C host (tests/harness knows no clocks): fmpy drives the
# sanitized binaries through all three interfaces in a Python process with the sanitizers'
# runtimes preloaded (no leak detection: Python is in the process), with the refusals'
# messages formatted; their outputs are those of the plain binaries.
CLOCKED_DRIVER = """
import json, math, sys, tempfile, pathlib
sys.path.insert(0, sys.argv[1])                 # (the tests' folder: its support package)
from fmpy.fmi3 import fmi3Float64, fmi3ValueReference
from support.clocked import CLOCK_NAME, INTERFACES, Instance, clocked_rows, scenario_inputs
folder, out = pathlib.Path(tempfile.mkdtemp()), {}
for block, fmu in json.loads(sys.argv[2]).items():
    for interface in INTERFACES:
        out[f"{block} {interface}"] = clocked_rows(fmu, folder / (block + interface), interface,
                                                   scenario_inputs(block), ticks=100)
    c = Instance(fmu, folder / (block + "bad"), "cs")
    clock = c.vr[CLOCK_NAME]
    c.fmu.enterInitializationMode()
    for call, args in ((c.fmu.setIntervalDecimal, ((fmi3ValueReference * 1)(clock),
                                                   (fmi3Float64 * 1)(math.nan))),
                       (c.fmu.setClock, ([clock + 1], [True])), (c.fmu.getClock, ([clock],))):
        try:
            call(*args)
        except Exception:
            pass
    c.fmu.exitInitializationMode()
    c.fmu.enterStepMode()
    try:
        c.fmu.setFloat64([c.vr[[v.name for v in c.md.modelVariables
                                if v.causality == "input"][0]]], [1.0])
    except Exception:
        pass
    out[f"{block} messages"] = [m for _, m in c.messages]
    c.free()
print(json.dumps(out))
"""


def test_clocked_controllers_have_no_sanitizer_report(hosts, tmp_path):
    import json
    import sys
    import zipfile
    from pathlib import Path
    from heli_cosim.building.toolchain import compiler
    from support.clocked import INTERFACES, clocked_rows, scenario_inputs
    plain = ensure_native(fmi_version=3, clocked=True)
    sanitized_fmus = {}
    for block, fmu in plain.items():
        folder = tmp_path / block
        with zipfile.ZipFile(fmu) as z:
            z.extractall(folder)
        md = read_model_description(str(fmu))
        sanitized.sanitize_native(folder / standard(md).binary(md))
        assert b"__asan_init" in (folder / standard(md).binary(md)).read_bytes()
        target = tmp_path / f"{block}-sanitized.fmu"
        with zipfile.ZipFile(target, "w") as z:
            for item in sorted(folder.rglob("*")):
                if item.is_file():
                    z.write(item, item.relative_to(folder).as_posix())
        sanitized_fmus[block] = str(target)
    runtimes = [subprocess.run([compiler(), f"-print-file-name={name}"], capture_output=True,
                               text=True, check=True).stdout.strip()
                for name in ("libasan.so", "libubsan.so")]
    env = sanitized.environment(clean_environment(), python=True)
    env["LD_PRELOAD"] = " ".join(runtimes)
    done = subprocess.run([sys.executable, "-c", CLOCKED_DRIVER, str(Path(__file__).parents[1]),
                           json.dumps(sanitized_fmus)], capture_output=True, text=True,
                          timeout=300, env=env)
    assert not sanitized.reports(done.stderr), done.stderr[-4000:]
    assert done.returncode == 0, done.stderr[-4000:]
    out = json.loads(done.stdout.splitlines()[-1])
    for block, fmu in plain.items():
        for interface in INTERFACES:
            assert out[f"{block} {interface}"] == clocked_rows(
                fmu, tmp_path / "plain" / (block + interface), interface,
                scenario_inputs(block), ticks=100), (block, interface)
        assert len(out[f"{block} messages"]) == 4, out[f"{block} messages"]
