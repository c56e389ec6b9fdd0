"""SSP out and in: export-ssp, fmpy's SSP reader and simulator, run --system."""
import json
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

from heli_cosim.analysis.tracking import summary
from heli_cosim.cli.main import main
from heli_cosim.ssp.archive import NS, PARAMETERS

from support.cli import cli


@pytest.fixture(scope="module")
def square_ssp(tmp_path_factory):
    path = tmp_path_factory.mktemp("ssp") / "square.ssp"
    assert main(["export-ssp", str(path), "--mission", "square"]) == 0
    return path


def results(folder):
    return np.genfromtxt(folder / "results.csv", delimiter=",", names=True, deletechars="")


def test_archive_is_valid_and_self_contained(square_ssp):
    ssd = read_ssd(str(square_ssp), validate=True)          # fmpy validates against the XSD
    with zipfile.ZipFile(square_ssp) as z:
        names = set(z.namelist())
        text = z.read("SystemStructure.ssd").decode()
        ssv = z.read(PARAMETERS).decode()
    for element in ssd.system.elements:
        assert element.source in names
    assert "<ssd:SystemStructureDescription" in text and "<ssc:Real" in text
    assert "<ssv:ParameterSet" in ssv and '<ssv:Integer value="1"' in ssv


def test_connectors_of_every_connection_are_declared_with_their_type(square_ssp):
    with zipfile.ZipFile(square_ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    declared = {}
    for comp in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        for conn in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            declared[comp.get("name"), conn.get("name")] = (conn.get("kind"), len(conn))
    connections = list(root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS))
    assert len(connections) == 11
    for c in connections:
        assert declared[c.get("startElement"), c.get("startConnector")] == ("output", 1)
        assert declared[c.get("endElement"), c.get("endConnector")] == ("input", 1)
    assert declared["reference", "mission"] == ("parameter", 1)


def test_default_experiment_and_the_osp_step_annotation(square_ssp, tmp_path):
    with zipfile.ZipFile(square_ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    default = root.find("ssd:DefaultExperiment", NS)
    assert float(default.get("stopTime")) == 200.0
    annotation = default.find("ssd:Annotations/ssc:Annotation", NS)
    assert annotation.get("type") == "com.opensimulationplatform"
    step = annotation.find("osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(step.get("baseStepSize")) == 0.01
    hover = tmp_path / "hover.ssp"
    assert main(["export-ssp", str(hover), "--mission", "hover", "--step-size", "0.02"]) == 0
    with zipfile.ZipFile(hover) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    assert float(root.find("ssd:DefaultExperiment", NS).get("stopTime")) == 50.0
    assert 'baseStepSize="0.02"' in ET.tostring(root).decode()


def test_names_are_identifiers_and_the_oms_step_annotation(square_ssp):
    """OMSimulator refuses names that are not identifiers and types a system only from
    its own annotation, the first of the system's, whose stepSize it runs at."""
    import re
    with zipfile.ZipFile(square_ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    identifier = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
    system = root.find("ssd:System", NS)
    names = [root.get("name"), system.get("name")] + [
        c.get("name") for c in system.iterfind("ssd:Elements/ssd:Component", NS)]
    assert all(identifier.match(n) for n in names), names
    first = system.find("ssd:Annotations/ssc:Annotation", NS)
    assert first.get("type") == "org.openmodelica"
    master = first.find("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    assert master.get("description") == "oms-ma" and float(master.get("stepSize")) == 0.01


def test_run_system_reads_the_step_from_either_annotation(square_ssp, tmp_path):
    """An archive with only the OMSimulator annotation (as OMSimulator writes them) runs
    at its step too."""
    from heli_cosim.ssp.archive import OpenedSSP
    with zipfile.ZipFile(square_ssp) as z:
        items = {name: z.read(name) for name in z.namelist()}
    text = items["SystemStructure.ssd"].decode()
    text = text.replace('baseStepSize="0.01"', 'baseStepSize=""').replace(
        'stepSize="0.01" absolute', 'stepSize="0.02" absolute')
    items["SystemStructure.ssd"] = text.encode()
    oms_only = tmp_path / "oms.ssp"
    with zipfile.ZipFile(oms_only, "w") as z:
        for name, data in items.items():
            z.writestr(name, data)
    with OpenedSSP(oms_only) as (_, experiment):
        assert experiment.step_size == 0.02 and experiment.stop_time == 200.0
    with OpenedSSP(square_ssp) as (_, experiment):
        assert experiment.step_size == 0.01


def test_our_master_on_the_archive_reproduces_the_built_in_run(square_ssp, tmp_path, capsys):
    assert cli(capsys, "run", "--system", square_ssp, "--out", tmp_path / "ssp")[0] == 0
    assert cli(capsys, "run", "--mission", "square", "--out", tmp_path / "builtin")[0] == 0
    a, b = results(tmp_path / "ssp"), results(tmp_path / "builtin")
    assert a.dtype.names == b.dtype.names and len(a) == len(b) == 20001
    for name in a.dtype.names:
        assert np.array_equal(a[name], b[name]), name


def test_fmpy_simulates_the_archive_to_the_end(square_ssp):
    """fmpy's SSP simulator steps all FMUs, then passes the values: every connection
    delays by one step (10 ms), so the loop runs with 20 ms more delay than ours. The
    tracking still holds, in a looser envelope than our run's (0.16°, 2.4°, 0.054°)."""
    parameters = read_ssv(str(square_ssp), resource=PARAMETERS)
    r = simulate_ssp(str(square_ssp), stop_time=200.0, step_size=0.01,
                     parameter_set=parameters)
    data = {name: r[name].astype(float) for name in r.dtype.names}
    assert data["time"][-1] >= 200.0 - 0.011
    assert data["reference.travel_ref"].max() > np.radians(19)      # the mission was flown
    e = summary(data, "square")["errors_deg"]
    print("fmpy simulate_ssp, square:", e)
    assert e["elevation"]["peak"] < 0.3
    assert e["travel"]["peak"] < 3.0
    assert e["travel"]["steady_max"] < 0.1


def test_export_with_overrides_and_a_replaced_block(tmp_path, capsys, fmus):
    from heli_cosim.blocks.native import build_native_plant
    native = build_native_plant(tmp_path / "native", fmus["plant"])
    archive = tmp_path / "custom.ssp"
    code, _, err = cli(capsys, "export-ssp", archive, "--mission", "hover", "--no-rcita",
                       "--set", "plant.a1_e=0.09", "--replace", f"plant={native}")
    assert code == 0, err
    values = {p.name: p.value for p in read_ssv(str(archive), resource=PARAMETERS).parameters}
    assert values == {"reference.mission": "0", "position_ctrl.rcita": "false",
                      "plant.a1_e": "0.09"}
    assert "resources/HelicopterPlantNative.fmu" in zipfile.ZipFile(archive).namelist()
    code, out, err = cli(capsys, "run", "--system", archive, "--stop-time", "5",
                         "--out", tmp_path / "run")
    assert code == 0, err
    report = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert report["mission"] == "hover" and report["stop_time"] == 5.0   # from the archive


@pytest.mark.parametrize("content, expected", [
    (b"not a zip", "not an SSP archive"),
    (None, "not found"),
])
def test_bad_archives_are_named(tmp_path, capsys, content, expected):
    path = tmp_path / "bad.ssp"
    if content is not None:
        path.write_bytes(content)
    code, _, err = cli(capsys, "run", "--system", path, "--out", tmp_path / "out")
    assert code == 2 and expected in err and "bad.ssp" in err


def test_archive_with_a_missing_fmu_names_it(square_ssp, tmp_path, capsys):
    broken = tmp_path / "broken.ssp"
    with zipfile.ZipFile(square_ssp) as zin, zipfile.ZipFile(broken, "w") as zout:
        for item in zin.infolist():
            if not item.filename.endswith("HelicopterPlant.fmu"):
                zout.writestr(item, zin.read(item.filename))
    code, _, err = cli(capsys, "run", "--system", broken, "--out", tmp_path / "out")
    assert code == 2 and "plant" in err and "HelicopterPlant.fmu" in err


def test_a_users_archive_with_inline_component_parameters(fmus, tmp_path, capsys):
    """An archive written by hand as another tool would: our SSD as it ships, parameter
    values inline on a component, no step annotation. run --system takes it; the mission
    is read from the reference block's parameter."""
    from heli_cosim.helicopter.structure import SYSTEM_STRUCTURE
    text = SYSTEM_STRUCTURE.read_text()
    inline = """<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="hover"><ssv:Parameters>
        <ssv:Parameter name="mission"><ssv:Integer value="0"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>
      </ssd:ParameterBindings>"""
    at = text.index("</ssd:Connectors>", text.index('name="reference"')) + len("</ssd:Connectors>")
    text = text[:at] + inline + text[at:]
    text = text.replace('xmlns:ssc=', 'xmlns:ssv="http://ssp-standard.org/SSP1/'
                        'SystemStructureParameterValues" xmlns:ssc=', 1)
    text = text.replace('<ssd:Connector name="elevation_ref" kind="output">',
                        '<ssd:Connector name="mission" kind="parameter"><ssc:Integer/>'
                        '</ssd:Connector><ssd:Connector name="elevation_ref" kind="output">', 1)
    archive = tmp_path / "user.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("SystemStructure.ssd", text)
        for block, path in fmus.items():
            z.write(path, f"resources/{path.name}")
    read_ssd(str(archive), validate=True)
    code, _, err = cli(capsys, "run", "--system", archive, "--stop-time", "5",
                       "--out", tmp_path / "run")
    assert code == 0, err
    report = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert report["mission"] == "hover"
    data = results(tmp_path / "run")
    assert np.all(data["reference.travel_ref"] == 0) and len(data) == 501


def test_an_archive_of_another_system_runs_without_the_loop_summary(fmus, tmp_path, capsys):
    """A user's archive with other component names: it runs; no tracking summary."""
    from heli_cosim.cli.main import make_system
    from heli_cosim.ssp.archive import Experiment, export_ssp
    system = make_system("hover")
    system.components = {"ref": fmus["reference"]}
    system.connections = []
    system.parameters = {"ref": {"mission": 1}}
    archive = export_ssp(system, tmp_path / "other.ssp", Experiment(0.0, 2.0, 0.01))
    code, out, err = cli(capsys, "run", "--system", archive, "--out", tmp_path / "run")
    assert code == 0, err
    assert "no tracking summary" in out
    data = results(tmp_path / "run")
    assert len(data) == 201 and data["ref.travel_ref"][-1] > 0


def test_native_archive_holds_the_four_native_fmus_and_runs_as_run_native(tmp_path, capsys):
    """export-ssp --native: the four native FMUs, nothing Python inside; run --system on
    it gives run --native's results.csv, to the letter."""
    archive = tmp_path / "native.ssp"
    code, out, err = cli(capsys, "export-ssp", archive, "--mission", "square", "--native",
                         "--stop-time", "20")
    assert code == 0, err
    assert "4 native FMUs" in out
    with zipfile.ZipFile(archive) as z:
        fmus = sorted(n for n in z.namelist() if n.endswith(".fmu"))
    assert fmus == ["resources/AttitudeControllerNative.fmu",
                    "resources/HelicopterPlantNative.fmu",
                    "resources/MissionReferenceNative.fmu",
                    "resources/PositionControllerNative.fmu"]
    code, _, err = cli(capsys, "run", "--system", archive, "--out", tmp_path / "archive")
    assert code == 0, err
    code, _, err = cli(capsys, "run", "--native", "--mission", "square", "--stop-time", "20",
                       "--out", tmp_path / "direct")
    assert code == 0, err
    text = (tmp_path / "archive" / "results.csv").read_text()
    assert len(text.splitlines()) == 2002
    assert text == (tmp_path / "direct" / "results.csv").read_text()
