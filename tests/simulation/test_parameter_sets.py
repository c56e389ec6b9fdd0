"""SSP parameter sets on their own (heli_cosim.ssp.parameter_set): an .ssv written and read
back, read with the SSD reader's checks; a run's ``--parameter-set FILE`` (the spec's
``parameter_set``) sets its values before ``--set``'s, for our loop, an archive, the API
and the campaigns; a bad file or a name the system lacks is one line, exit 2."""
import csv
import json
import os

import pytest
from lxml import etree

import fmpy
import heli_cosim
from heli_cosim.campaigns.flight import Cluster, prepared
from heli_cosim.errors import HeliCosimError
from heli_cosim.helicopter.spec import FlightSpec
from heli_cosim.ssp.parameter_set import read, write
from support.cli import cli

SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SCHEMA = os.path.join(os.path.dirname(fmpy.__file__), "ssp", "schema",
                      "SystemStructureParameterValues.xsd")
RUN = ["run", "--mission", "hover", "--stop-time", 2]
GAINS = ["--record", "attitude_ctrl.k_e1", "--record", "attitude_ctrl.k_e2"]


def ssv(*parameters, version="2.0"):
    body = "".join(f'<ssv:Parameter name="{name}">{value}</ssv:Parameter>'
                   for name, value in parameters)
    return (f'<ssv:ParameterSet xmlns:ssv="{SSV}" version="{version}" name="p">'
            f"<ssv:Parameters>{body}</ssv:Parameters></ssv:ParameterSet>")


def first_row(folder):
    with open(folder / "results.csv") as f:
        rows = csv.DictReader(f)
        return {k: float(v) for k, v in next(rows).items()}


@pytest.fixture
def gains(tmp_path):
    return write(tmp_path / "gains.ssv", {"attitude_ctrl": {"k_e1": 3.5, "k_e2": 1.25}})


def test_written_and_read_back_typed_as_the_values_are_and_valid_ssp_1_0(tmp_path):
    values = {"attitude_ctrl": {"k_e1": 2.5, "substeps": 3}, "position_ctrl": {"rcita": False},
              "reference": {"label": "a < b & c"}}
    path = write(tmp_path / "sub" / "p.ssv", values, name="tuned")
    assert read(path) == values
    assert [type(v) for v in read(path)["attitude_ctrl"].values()] == [float, int]
    root = etree.parse(str(path))
    assert etree.XMLSchema(etree.parse(SCHEMA)).validate(root)
    assert root.getroot().get("version") == "1.0" and root.getroot().get("name") == "tuned"
    kinds = {p.get("name"): etree.QName(p[0]).localname for p in root.iter(f"{{{SSV}}}Parameter")}
    assert kinds == {"attitude_ctrl.k_e1": "Real", "attitude_ctrl.substeps": "Integer",
                     "position_ctrl.rcita": "Boolean", "reference.label": "String"}
    flat = write(tmp_path / "flat.ssv", {"attitude_ctrl.k_e1": 0.1, "plant.a1_e": 2.0})
    assert read(flat) == {"attitude_ctrl": {"k_e1": 0.1}, "plant": {"a1_e": 2.0}}


def test_an_ssp_2_0_set_is_read_with_its_own_types(tmp_path):
    path = tmp_path / "p.ssv"
    path.write_text(ssv(("a.x", '<ssv:Float64 value="1.5"/>'), ("a.n", '<ssv:UInt8 value="7"/>'),
                        ("b.on", '<ssv:Boolean value="1"/>')))
    assert read(path) == {"a": {"x": 1.5, "n": 7}, "b": {"on": True}}


@pytest.mark.parametrize("text, message", [
    (ssv(("k_e1", '<ssv:Real value="1"/>')), "parameter 'k_e1': not named COMPONENT.VARIABLE"),
    (ssv(("a.k", '<ssv:Complex value="1"/>')), "Parameter[a.k]/Complex: element ssv:Complex"),
    (ssv(("a.k", '<ssv:Float64 value="1"/>'), version="1.0"), "Parameter[a.k]: ssv:Float64 is "
     "SSP 2.0"),
    (ssv(("a.k", '<ssv:Real value="fast"/>')), "Parameter[a.k]: the Real value 'fast'"),
    (ssv(("a.k", '<ssv:Real value="1" unit="deg"/>')), "parameter 'a.k': unit=\"deg\""),
    ("<ssv:ParameterSet", "not well-formed XML"),
    ("<x/>", "the root element is x, not ssv:ParameterSet"),
])
def test_a_file_the_reader_cannot_carry_out_is_one_error_naming_file_and_parameter(
        tmp_path, text, message):
    path = tmp_path / "bad.ssv"
    path.write_text(text)
    with pytest.raises(HeliCosimError) as raised:
        read(path)
    assert str(path) in str(raised.value) and message in str(raised.value)
    assert len(str(raised.value).splitlines()) == 1


def test_a_run_sets_the_files_values_and_set_wins_over_them(gains, tmp_path, capsys):
    code, _, err = cli(capsys, *RUN, "--parameter-set", gains, *GAINS, "--out", tmp_path / "a")
    assert code == 0, err
    assert first_row(tmp_path / "a")["attitude_ctrl.k_e1"] == 3.5
    assert first_row(tmp_path / "a")["attitude_ctrl.k_e2"] == 1.25
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["spec"]["parameter_set"] == str(gains.resolve())
    assert summary["values_set"]["count"] == 4          # mission, rcita and the file's two
    code, _, err = cli(capsys, *RUN, "--parameter-set", gains, "--set", "attitude_ctrl.k_e2=0.5",
                       *GAINS, "--out", tmp_path / "b")
    assert code == 0, err
    assert first_row(tmp_path / "b")["attitude_ctrl.k_e1"] == 3.5
    assert first_row(tmp_path / "b")["attitude_ctrl.k_e2"] == 0.5


def test_the_api_takes_a_parameter_set_as_the_run_does(gains, tmp_path, capsys):
    result = heli_cosim.simulate("hover", stop_time=2, parameter_set=gains,
                                 record=["attitude_ctrl.k_e1"])
    assert result.completed and list(result["attitude_ctrl.k_e1"][:2]) == [3.5, 3.5]


def test_an_archives_run_takes_the_file_over_its_own_values(gains, tmp_path, capsys):
    archive = tmp_path / "hover.ssp"
    assert cli(capsys, "export-ssp", archive, "--mission", "hover", "--stop-time", 2)[0] == 0
    code, _, err = cli(capsys, "run", "--system", archive, "--parameter-set", gains, *GAINS,
                       "--out", tmp_path / "run")
    assert code == 0, err
    assert first_row(tmp_path / "run")["attitude_ctrl.k_e1"] == 3.5


def test_export_ssp_binds_the_files_values_in_the_archive(gains, tmp_path, capsys):
    archive = tmp_path / "tuned.ssp"
    code, _, err = cli(capsys, "export-ssp", archive, "--mission", "hover", "--parameter-set",
                       gains)
    assert code == 0, err
    from heli_cosim.ssp.archive import OpenedSSP
    with OpenedSSP(archive) as (system, _):
        assert system.parameters["attitude_ctrl"] == {"k_e1": 3.5, "k_e2": 1.25}


@pytest.mark.parametrize("values, message", [
    ({"attitude_ctrl.k_e9": 1.0}, "attitude_ctrl.k_e9: attitude_ctrl has no variable 'k_e9'"),
    ({"attitude_ctr.k_e1": 1.0}, "attitude_ctr.k_e1: unknown component 'attitude_ctr'"),
    ({"plant.substeps": 2.5}, "plant.substeps=2.5: not a valid Integer value"),
])
@pytest.mark.parametrize("command", [["run"], ["compare"], ["montecarlo"],
                                     ["steps", "--steps", "0.01,0.02"],
                                     ["sweep", "--parameter", "attitude_ctrl.g_e",
                                      "--values", "2,5"]])
def test_a_name_or_value_the_system_refuses_is_one_line_naming_the_file(
        tmp_path, capsys, values, message, command):
    path = write(tmp_path / "bad.ssv", values)
    code, _, err = cli(capsys, *command, "--mission", "hover", "--stop-time", 2,
                       "--parameter-set", path, "--out", tmp_path / "out")
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1
    assert f"{path}: {message}" in err, err


def test_a_file_not_there_is_one_line(tmp_path, capsys):
    code, _, err = cli(capsys, *RUN, "--parameter-set", tmp_path / "none.ssv",
                       "--out", tmp_path / "out")
    assert code == 2 and "none.ssv: not found" in err and len(err.strip().splitlines()) == 1


def test_a_campaigns_runs_carry_the_files_values_under_set(gains):
    spec = FlightSpec.of({"mission": "hover", "stop_time": 2, "parameter_set": str(gains),
                          "parameters": {"attitude_ctrl.k_e2": 0.5}})
    runs, _ = prepared(spec, Cluster(workers=1))
    assert runs.setup.parameters["attitude_ctrl"] == {"k_e1": 3.5, "k_e2": 0.5}


def test_compare_flies_the_files_values_as_set_would(gains, tmp_path, capsys):
    by_file = cli(capsys, "compare", "--mission", "hover", "--stop-time", 2,
                  "--parameter-set", gains, "--out", tmp_path / "file")
    by_set = cli(capsys, "compare", "--mission", "hover", "--stop-time", 2, "--set",
                 "attitude_ctrl.k_e1=3.5", "--set", "attitude_ctrl.k_e2=1.25",
                 "--out", tmp_path / "set")
    assert by_file[0] == by_set[0] == 0, by_file[2] + by_set[2]
    for run in ("rcita", "no_rcita"):
        assert (tmp_path / "file" / run / "results.csv").read_bytes() == \
            (tmp_path / "set" / run / "results.csv").read_bytes()
    plain = cli(capsys, "compare", "--mission", "hover", "--stop-time", 2,
                "--out", tmp_path / "plain")
    assert plain[0] == 0
    assert (tmp_path / "file" / "rcita" / "results.csv").read_bytes() != \
        (tmp_path / "plain" / "rcita" / "results.csv").read_bytes()
