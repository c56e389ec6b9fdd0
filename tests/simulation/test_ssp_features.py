"""What other tools write in an SSP archive, run by our master: SSP 2.0, an unpacked
folder, another SSD of the archive, inline ParameterBindings on a component, connection
transformations; what we do not carry out is refused in one line (tests/simulation/test_ssd.py
covers the reader itself)."""
import re
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from heli_cosim.cli.main import main

STOP = "60"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """Our square-mission archive (native FMUs, 60 s), its SSD and its flat run."""
    folder = tmp_path_factory.mktemp("ssp_features")
    archive = folder / "ours.ssp"
    assert main(["export-ssp", str(archive), "--native", "--stop-time", STOP]) == 0
    with zipfile.ZipFile(archive) as z:
        files = {name: z.read(name) for name in z.namelist()}
    assert main(["run", "--system", str(archive), "--out", str(folder / "flat")]) == 0
    return files, load(folder / "flat")


def load(folder, name="results.csv"):
    return np.genfromtxt(folder / name, delimiter=",", names=True, deletechars="")


def write(path, files, **changed):
    with zipfile.ZipFile(path, "w") as z:
        for name, data in {**files, **changed}.items():
            z.writestr(name, data)
    return path


def run(*args):
    return subprocess.run([sys.executable, "-m", "heli_cosim.cli", "run", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def ssd(files):
    return files["SystemStructure.ssd"].decode()


def test_an_ssp_2_0_archive_runs_as_its_1_0_twin(exported, tmp_path):
    files, flat = exported
    text = ssd(files).replace('version="1.0" name="heli_cosim"', 'version="2.0" name="heli_cosim"')
    assert 'version="2.0"' in text
    archive = write(tmp_path / "v2.ssp", files, **{"SystemStructure.ssd": text})
    done = run("--system", archive, "--out", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    assert (load(tmp_path / "out") == flat).all()


def test_an_unpacked_folder_and_another_ssd_of_the_archive(exported, tmp_path):
    files, flat = exported
    folder = tmp_path / "unpacked"
    for name, data in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)
    done = run("--system", folder, "--out", tmp_path / "a")
    assert done.returncode == 0, done.stderr
    assert (load(tmp_path / "a") == flat).all()
    hover = ssd(files).replace('name="helicopter"', 'name="hovering"')
    archive = write(tmp_path / "two.ssp", files, **{"Hover.ssd": hover})
    done = run("--system", archive, "--ssd", "Hover.ssd", "--out", tmp_path / "b")
    assert done.returncode == 0, done.stderr
    done = run("--system", archive, "--ssd", "Other.ssd", "--out", tmp_path / "c")
    assert done.returncode == 2
    assert "no Other.ssd" in done.stderr and "Hover.ssd" in done.stderr
    done = run("--mission", "square", "--ssd", "Hover.ssd", "--out", tmp_path / "d")
    assert done.returncode == 2 and "--ssd Hover.ssd" in done.stderr


def beside(files, tmp_path):
    """The archive as a folder whose SSD names its FMUs ../fmi2/X.fmu, as libcosim's test
    systems lie: the FMUs beside the folder, not in it."""
    folder, fmi2 = tmp_path / "system", tmp_path / "fmi2"
    for name, data in files.items():
        inside = name.startswith("resources/") and name.endswith(".fmu")
        target = fmi2 / name[len("resources/"):] if inside else folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    text = re.sub(r'source="resources/([^"]+\.fmu)"', r'source="../fmi2/\1"', ssd(files))
    assert text.count('source="../fmi2/') == 4
    (folder / "SystemStructure.ssd").write_text(text)
    return folder


def test_a_folder_whose_fmus_lie_beside_it_and_the_ssd_named_without_ssd(exported, tmp_path):
    """Sources relative to the SSD, '..' out of the folder: the run is the archive's, bit
    for bit, given the folder, the bare SSD, or --ssd SystemStructure (no .ssd)."""
    files, flat = exported
    folder = beside(files, tmp_path)
    for n, given in enumerate(([folder], [folder / "SystemStructure.ssd"],
                               [folder, "--ssd", "SystemStructure"])):
        done = run("--system", *given, "--out", tmp_path / f"out{n}")
        assert done.returncode == 0, done.stderr
        assert (load(tmp_path / f"out{n}") == flat).all()
    zipped = write(tmp_path / "zipped.ssp", files, **{
        "SystemStructure.ssd": (folder / "SystemStructure.ssd").read_text()})
    done = run("--system", zipped, "--out", tmp_path / "refused")
    assert done.returncode == 2 and "only relative paths inside the archive" in done.stderr


def test_libcosim_runs_the_folder_whose_fmus_lie_beside_it_as_we_do(exported, tmp_path):
    """libcosim (libcosimpy) resolves the folder's sources as we now do: its table and our
    --coupling jacobi-ns run of the same folder agree to the last bit, every column."""
    from support.chost import libcosim_process
    files, _ = exported
    folder = beside(files, tmp_path)
    done = libcosim_process(folder, tmp_path / "libcosim.csv", float(STOP), 0.01)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    theirs = load(tmp_path, "libcosim.csv")
    done = run("--system", folder, "--coupling", "jacobi-ns", "--out", tmp_path / "ours")
    assert done.returncode == 0, done.stderr
    ours = load(tmp_path / "ours")
    assert len(theirs.dtype.names) == 22 and set(theirs.dtype.names) <= set(ours.dtype.names)
    assert len(ours) == len(theirs) == 6001
    for name in theirs.dtype.names:
        assert (ours[name] == theirs[name]).all(), name


def test_a_components_own_parameter_binding_is_carried_out(exported, tmp_path):
    """Not ignored (a silently wrong result): plant.a1_e bound inline on the component
    gives the run that --set gives."""
    files, _ = exported
    binding = ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
               '<ssv:ParameterSet version="1.0" name="mine" '
               'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">'
               '<ssv:Parameters><ssv:Parameter name="a1_e"><ssv:Real value="0.9"/>'
               '</ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
               '</ssd:ParameterBinding></ssd:ParameterBindings>')
    text = ssd(files)
    plant = re.search(r'<ssd:Component name="plant".*?</ssd:Connectors>', text, re.S)
    connectors = plant.group(0).replace(
        "</ssd:Connectors>", '<ssd:Connector name="a1_e" kind="parameter"><ssc:Real />'
        '</ssd:Connector></ssd:Connectors>' + binding)
    archive = write(tmp_path / "bound.ssp", files, **{
        "SystemStructure.ssd": text.replace(plant.group(0), connectors)})
    assert run("--system", archive, "--out", tmp_path / "bound").returncode == 0
    plain = tmp_path / "plain.ssp"
    write(plain, files)
    assert run("--system", plain, "--set", "plant.a1_e=0.9",
               "--out", tmp_path / "set").returncode == 0
    bound, by_set = load(tmp_path / "bound"), load(tmp_path / "set")
    assert (bound == by_set).all()
    assert run("--system", plain, "--out", tmp_path / "default").returncode == 0
    assert (load(tmp_path / "default")["plant.elevation"] != bound["plant.elevation"]).any()


def test_a_parameter_connection_overrides_the_binding_of_its_target(exported, tmp_path):
    """The top system's parameter connector A1 (bound 0.9) is connected to plant.a1_e,
    which the same parameter set binds to 0.5 (OMSimulator's own test system has this
    shape): the connection gives the value, the run is the one --set plant.a1_e=0.9
    gives, and validate --system says which value won and why."""
    files, _ = exported
    text = ssd(files)
    text = text.replace("<ssd:ParameterBindings>", '<ssd:Connectors><ssd:Connector name="A1" '
                        'kind="parameter"><ssc:Real /></ssd:Connector></ssd:Connectors>'
                        "<ssd:ParameterBindings>", 1)
    plant = re.search(r'<ssd:Component name="plant".*?</ssd:Connectors>', text, re.S).group(0)
    text = text.replace(plant, plant.replace("</ssd:Connectors>", '<ssd:Connector name="a1_e" '
                        'kind="parameter"><ssc:Real /></ssd:Connector></ssd:Connectors>'))
    text = text.replace("</ssd:Connections>", '<ssd:Connection startElement="" '
                        'startConnector="A1" endElement="plant" endConnector="a1_e" />'
                        "</ssd:Connections>")
    ssv = files["resources/parameters.ssv"].decode().replace(
        "</ssv:Parameters>", '<ssv:Parameter name="A1"><ssv:Real value="0.9" /></ssv:Parameter>'
        '<ssv:Parameter name="plant.a1_e"><ssv:Real value="0.5" /></ssv:Parameter>'
        "</ssv:Parameters>")
    archive = write(tmp_path / "connected.ssp", files, **{"SystemStructure.ssd": text,
                                                           "resources/parameters.ssv": ssv})
    done = run("--system", archive, "--out", tmp_path / "connected")
    assert done.returncode == 0, done.stderr
    assert run("--system", write(tmp_path / "plain.ssp", files), "--set", "plant.a1_e=0.9",
               "--out", tmp_path / "set").returncode == 0
    assert (load(tmp_path / "connected") == load(tmp_path / "set")).all()
    done = subprocess.run([sys.executable, "-m", "heli_cosim.cli", "validate", "--system",
                           str(archive)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    said = [line for line in done.stdout.splitlines() if "plant.a1_e: the run uses" in line]
    assert len(said) == 1 and "Parameter[plant.a1_e]: plant.a1_e: the run uses 0.9, which " \
        "the parameter connection from connector 'A1' of system 'top' brings" in said[0] \
        and "not the start value 0.5 bound here" in said[0], said
    assert "parameter plant.a1_e = 0.9" in done.stdout


def test_a_linear_transformation_on_a_connection(exported, tmp_path):
    """The attitude controller gets twice the elevation reference: the helicopter flies
    to twice the reference's 20°."""
    files, flat = exported
    old = ('<ssd:Connection startElement="reference" startConnector="elevation_ref" '
           'endElement="attitude_ctrl" endConnector="elevation_ref" />')
    text = ssd(files)
    assert old in text
    new = old.replace(" />", '><ssc:LinearTransformation factor="2" offset="0" />'
                             '</ssd:Connection>')
    archive = write(tmp_path / "twice.ssp", files, **{"SystemStructure.ssd": text.replace(old, new)})
    done = run("--system", archive, "--out", tmp_path / "twice")
    assert done.returncode == 0, done.stderr
    twice = load(tmp_path / "twice")
    at = np.searchsorted(twice["time"], 45.0)
    assert twice["reference.elevation_ref"][at] == pytest.approx(np.radians(20), abs=1e-3)
    assert twice["plant.elevation_true"][at] == pytest.approx(np.radians(40), abs=np.radians(0.5))
    assert flat["plant.elevation_true"][at] == pytest.approx(np.radians(20), abs=np.radians(0.5))


@pytest.mark.parametrize("change, refusal", [
    (('<ssc:Real />', '<ssc:Real><ssc:Dimension size="2" /></ssc:Real>'), "Dimension"),
    (('type="application/x-fmu-sharedlibrary"',
      'type="application/x-fmu-sharedlibrary" implementation="Scheduled"'),
     "implementation"),
])
def test_what_we_do_not_carry_out_is_refused_in_one_line(exported, tmp_path, change, refusal):
    files, _ = exported
    old, new = change
    text = ssd(files).replace(old, new, 1)
    archive = write(tmp_path / "refused.ssp", files, **{"SystemStructure.ssd": text})
    done = run("--system", archive, "--out", tmp_path / "out")
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "refused.ssp: SystemStructure.ssd" in lines[0], lines
    if refusal:
        assert refusal in lines[0]


def test_validate_system_lists_every_element_and_what_we_do(exported, tmp_path):
    files, _ = exported
    old = ('<ssd:Connection startElement="reference" startConnector="elevation_ref" '
           'endElement="attitude_ctrl" endConnector="elevation_ref" />')
    new = old.replace(" />", '><ssc:LinearTransformation factor="2" offset="0" />'
                             '</ssd:Connection>')
    archive = write(tmp_path / "twice.ssp", files,
                    **{"SystemStructure.ssd": ssd(files).replace(old, new)})
    done = subprocess.run([sys.executable, "-m", "heli_cosim.cli", "validate", "--system",
                           str(archive)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    text = done.stdout
    for component in ("reference", "position_ctrl", "attitude_ctrl", "plant"):
        assert f"Component[{component}]" in text
    assert text.count("/Connections/Connection[") == 11
    assert "parameter reference.mission = 1" in text
    assert "connection reference.elevation_ref -> attitude_ctrl.elevation_ref: " in text
    assert "system check: 4 components and 11 connections fit their FMUs" in text
    assert "component plant runs the FMU's co-simulation interface (implementation any)" \
        in text
    assert text.rstrip().endswith("result: PASS (0 failures, 0 warnings)")
    refused = write(tmp_path / "me.ssp", files, **{"SystemStructure.ssd": ssd(files).replace(
        'type="application/x-fmu-sharedlibrary"',
        'type="application/x-fmu-sharedlibrary" implementation="ModelExchange"', 1)})
    done = subprocess.run([sys.executable, "-m", "heli_cosim.cli", "validate", "--system",
                           str(refused)], capture_output=True, text=True, timeout=300)
    # our FMUs offer co-simulation only: the system check fails naming both
    assert done.returncode == 1 and 'implementation="ModelExchange" asks for model ' \
        'exchange; the FMU MissionReference' in done.stdout, done.stdout + done.stderr
    wrong = subprocess.run([sys.executable, "-m", "heli_cosim.cli", "validate", "--system",
                            str(archive), "--block", "plant"], capture_output=True, text=True)
    assert wrong.returncode == 2 and "--block is for an FMU" in wrong.stderr
