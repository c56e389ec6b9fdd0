"""Any FMI 2.0 co-simulation FMU in the master: Integer, Enumeration, Boolean, String and
Real outputs and connections, from two exporters (a hand-written C FMU and a plain
pythonfmu one), propagated in dependency order, recorded, and run from an SSP archive;
inputs that no connection feeds keep their start or set values."""
import csv
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from pythonfmu import FmuBuilder

from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.ssp.archive import Experiment, export_ssp
from heli_cosim.system.system import Connection, System, SystemDescriptionError
from support.typed import CONNECTIONS, HERE, STEP, STOP, build_typed_source, expected_rows


@pytest.fixture(scope="module")
def typed_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("typed")
    py_fmu = Path(FmuBuilder.build_FMU(HERE / "fmus" / "typed_counter.py", dest=folder))
    return {"src": build_typed_source(folder), "ctr": py_fmu}


def typed_system(typed_fmus, connections=CONNECTIONS, parameters=None):
    return System(dict(typed_fmus), list(connections), parameters or {})


def test_every_type_flows_in_dependency_order(typed_fmus):
    memory = MemoryRecorder()
    result = Master(typed_system(typed_fmus), STEP).run(STOP, [memory])
    assert result.completed, result.error
    assert memory.columns == ["time", "src.steps", "src.phase", "src.high", "src.label", "src.x",
                              "ctr.count", "ctr.odd", "ctr.label", "ctr.y"]
    for got, want in zip(memory.rows, expected_rows()):
        assert got[:5] == want[:5] and got[6:9] == want[6:9], (got, want)
        assert got[5] == pytest.approx(want[5], abs=1e-12)
        assert got[9] == pytest.approx(want[9], abs=1e-12)
    assert len(memory.rows) == len(expected_rows())
    data = memory.arrays()
    assert data["ctr.label"].dtype.kind == "U" and data["ctr.count"][-1] == memory.rows[-1][6]


def heli_cosim(*args):
    return subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def test_an_archive_of_typed_fmus_runs_and_records_every_type(typed_fmus, tmp_path):
    """The archive leaves src.level unconnected: its start value is kept, or the value
    set; ``run`` names it in one warning line."""
    archive = export_ssp(typed_system(typed_fmus), tmp_path / "typed.ssp",
                         Experiment(0.0, STOP, STEP))
    for level, extra in ((0.5, []), (2.0, ["--set", "src.level=2.0"])):
        out = tmp_path / f"out{level}"
        done = heli_cosim("run", "--system", archive, *extra, "--out", out)
        assert done.returncode == 0, done.stderr
        warnings = [line for line in done.stderr.splitlines() if "warning" in line]
        assert len(warnings) == 1 and "src.level" in warnings[0], done.stderr
        assert "ctr." not in warnings[0]
        with open(out / "results.csv", newline="") as f:
            rows = list(csv.reader(f))
        want = expected_rows(level)
        assert len(rows) == len(want) + 1
        for got, row in zip(rows[1:], want):
            assert got[1:5] == [str(v) for v in row[1:5]]      # Integer, Enumeration, Boolean, String
            assert got[6:9] == [str(v) for v in row[6:9]]
            assert float(got[5]) == pytest.approx(row[5], abs=1e-12)


@pytest.mark.parametrize("connection, message", [
    (Connection("src", "steps", "ctr", "enabled"), "types do not match: Integer output, Boolean input"),
    (Connection("src", "label", "ctr", "u"), "types do not match: String output, Real input"),
])
def test_incompatible_types_are_one_line_exit_2(typed_fmus, tmp_path, connection, message):
    connections = [c for c in CONNECTIONS if c.input != connection.input] + [connection]
    with pytest.raises(SystemDescriptionError, match=message):
        typed_system(typed_fmus, connections).check()
    archive = tmp_path / "bad.ssp"
    system = typed_system(typed_fmus, CONNECTIONS)
    export_ssp(system, archive, Experiment(0.0, STOP, STEP))
    _rewrite_connection(archive, CONNECTIONS[[c.input for c in CONNECTIONS].index(connection.input)],
                        connection)
    done = heli_cosim("run", "--system", archive, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1 and message in done.stderr, done.stderr
    assert not (tmp_path / "out" / "results.csv").exists()


def _rewrite_connection(archive, old, new):
    with zipfile.ZipFile(archive) as z:
        items = {name: z.read(name) for name in z.namelist()}
    ssd = items["SystemStructure.ssd"].decode()
    ssd = ssd.replace(f'startConnector="{old.output}" endElement="{old.target}" '
                      f'endConnector="{old.input}"',
                      f'startConnector="{new.output}" endElement="{new.target}" '
                      f'endConnector="{new.input}"')
    ssd = ssd.replace('<ssd:Connector name="steps" kind="output">',
                      '<ssd:Connector name="steps" kind="output">')
    items["SystemStructure.ssd"] = ssd.encode()
    with zipfile.ZipFile(archive, "w") as z:
        for name, data in items.items():
            z.writestr(name, data)


@pytest.mark.parametrize("setting, message", [
    ("ctr.increment=many", "ctr.increment=many: not a valid Integer value"),
    ("ctr.enabled=maybe", "ctr.enabled=maybe: not a valid Boolean value"),
    ("src.level=high", "src.level=high: not a valid Real value"),
])
def test_a_set_value_of_the_wrong_type_is_one_line_exit_2(typed_fmus, tmp_path, setting, message):
    archive = export_ssp(typed_system(typed_fmus), tmp_path / "typed.ssp",
                         Experiment(0.0, STOP, STEP))
    done = heli_cosim("run", "--system", archive, "--set", setting, "--out", tmp_path / "out")
    assert done.returncode == 2 and message in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("damage, message", [
    ("missing", "Component[src]: resources/TypedSource.fmu is not in the archive"),
    ("corrupt", "is not an FMU (not a zip archive)"),
])
def test_an_archive_with_a_missing_or_corrupt_fmu(typed_fmus, tmp_path, damage, message):
    archive = export_ssp(typed_system(typed_fmus), tmp_path / "typed.ssp",
                         Experiment(0.0, STOP, STEP))
    with zipfile.ZipFile(archive) as z:
        items = {name: z.read(name) for name in z.namelist()}
    if damage == "missing":
        del items["resources/TypedSource.fmu"]
    else:
        items["resources/TypedSource.fmu"] = b"not a zip"
    with zipfile.ZipFile(archive, "w") as z:
        for name, data in items.items():
            z.writestr(name, data)
    done = heli_cosim("run", "--system", archive, "--out", tmp_path / "out")
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "results.csv").exists()
