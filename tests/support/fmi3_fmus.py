"""FMI 3.0 FMUs for the tests, made from sources under tests/fmus: the hand-written C
mission reference (fmi3_reference/), a plain pythonfmu3 plant (fmi3_plant.py), and
modelDescription-only fakes for the checks made before any binary is loaded."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy

from heli_cosim.building.toolchain import compile_shared

HERE = Path(__file__).parents[1] / "fmus"
STOP = "60"            # past the square wave's first edge (50 s)
C_REFERENCE = HERE / "fmi3_reference"
TEST_VARIABLES = """<Float64 name="fail_at" valueReference="10" causality="parameter" \
variability="fixed" unit="s" start="1e308" description="(test build) fail from this time on"/>
    <Int32 name="fail_with" valueReference="11" causality="parameter" variability="fixed" \
start="0" description="(test build) 2 discard, 3 error, 4 fatal, 5 terminateSimulation"/>"""


def zip_tree(tree, fmu):
    with zipfile.ZipFile(fmu, "w") as z:
        for path in sorted(Path(tree).rglob("*")):
            z.write(path, path.relative_to(tree).as_posix())
    return Path(fmu)


def model_description(failures=False, edit=None):
    """The C reference's modelDescription.xml text; with the test build's two parameters,
    and ``edit(text)`` applied (to make a broken one)."""
    text = (C_REFERENCE / "modelDescription.xml").read_text()
    if failures:
        text = text.replace("<!--TEST-VARIABLES-->", TEST_VARIABLES)
    return edit(text) if edit else text


def build_c_reference(out_dir, failures=False, edit=None, name="MissionReference3"):
    """MissionReference3.fmu compiled with the system C compiler against fmpy's FMI 3.0
    headers; ``failures`` builds the test variant (fail_at, fail_with)."""
    out_dir = Path(out_dir)
    tree = out_dir / f"{name}.tree"
    shutil.rmtree(tree, ignore_errors=True)
    binaries = tree / "binaries" / fmpy.platform_tuple
    binaries.mkdir(parents=True)
    flags = ["-DHELI_TEST_FAILURES"] if failures else []
    compile_shared([C_REFERENCE / "model.c"], binaries / "MissionReference3.so",
                   flags=flags, libraries=["m"])
    (tree / "modelDescription.xml").write_text(model_description(failures, edit))
    return zip_tree(tree, out_dir / f"{name}.fmu")


def fake_fmu(out_dir, name, text):
    """An FMU holding only a modelDescription.xml (no binary)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", text)
    return fmu


PLANT_SCRIPT = HERE / "fmi3_plant.py"
FMU_SOURCES = Path(__file__).parents[2] / "fmus"


def build_pythonfmu3_plant(out_dir):
    """HelicopterPlant3.fmu, built by ``python -m pythonfmu3 build`` from fmi3_plant.py
    with our plain plant model beside it as the package ``heli_fmi3_plant`` (a private
    name: pythonfmu3 imports it into the host's one interpreter)."""
    out_dir = Path(out_dir)
    package = out_dir / "stage" / "heli_fmi3_plant"
    for sub in ("common", "plant"):
        (package / sub).mkdir(parents=True, exist_ok=True)
        (package / sub / "__init__.py").write_text("")
        shutil.copy(FMU_SOURCES / sub / "model.py", package / sub / "model.py")
    (package / "__init__.py").write_text("")
    return pythonfmu3_build(PLANT_SCRIPT, out_dir, "HelicopterPlant3", [package])


def pythonfmu3_build(script, out_dir, model, project_files=()):
    """``python -m pythonfmu3 build -f script -d out_dir project_files...`` in a process of
    its own (the builder imports the script); returns the FMU, named after its class."""
    done = subprocess.run([sys.executable, "-m", "pythonfmu3", "build", "-f", str(script),
                           "-d", str(out_dir), *map(str, project_files)],
                          capture_output=True, text=True, cwd=out_dir)
    if done.returncode != 0:
        raise RuntimeError(f"pythonfmu3 build of {script} failed: {done.stderr.strip()}")
    return Path(out_dir) / f"{model}.fmu"


def run_fmi2_square(out_dir):
    """The all-FMI-2.0 square mission to STOP through the command line, into out_dir."""
    from heli_cosim.cli.main import main
    assert main(["run", "--mission", "square", "--stop-time", STOP, "--out",
                 str(out_dir)]) == 0
    return Path(out_dir)
