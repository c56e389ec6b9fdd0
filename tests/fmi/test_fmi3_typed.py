"""FMI 3.0 and FMI 2.0 components of every connector type in one system: the C FMI 2.0
typed source (tests/fmus/typed_source) feeding a pythonfmu3 FMI 3.0 counter
(tests/fmus/typed_counter3.py) and fed back by it. FMI 2.0 Enumeration -> FMI 3.0 Int32
and Enumeration, Boolean -> Boolean, String -> String, Real -> Float64, FMI 3.0 Int32 ->
FMI 2.0 Integer; recorded in results.csv as the FMI 2.0 types are."""
import csv
import subprocess
import sys
import zipfile

import pytest

from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.ssp.archive import Experiment, export_ssp
from heli_cosim.system.system import Connection, SystemDescriptionError

from support.fmi3_fmus import HERE, fake_fmu, pythonfmu3_build
from support.typed import (CONNECTIONS, MODE, STEP, STOP, build_typed_source, expected_rows,
                           mixed)


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    return build_typed_source(tmp_path_factory.mktemp("typed_source"))


@pytest.fixture(scope="module")
def counter3(tmp_path_factory):
    return pythonfmu3_build(HERE / "typed_counter3.py", tmp_path_factory.mktemp("counter3"),
                            "TypedCounter3")


def test_every_type_flows_between_the_standards(source, counter3):
    memory = MemoryRecorder()
    master = Master(mixed(source, counter3), STEP)
    result = master.run(STOP, [memory])
    assert result.completed, result.error
    assert master.loop_used == "python"
    assert memory.columns == ["time", "src.steps", "src.phase", "src.high", "src.label",
                              "src.x", "ctr.count", "ctr.odd", "ctr.label", "ctr.y",
                              "ctr.last_mode"]
    want = expected_rows()
    assert len(memory.rows) == len(want)
    last_mode = 1
    for got, row in zip(memory.rows, want):
        assert got[:5] == row[:5] and got[6:9] == row[6:9], (got, row)
        assert got[5] == pytest.approx(row[5], abs=1e-12)
        assert got[9] == pytest.approx(row[9], abs=1e-12)
        assert got[10] == last_mode and type(got[10]) is int
        assert got[7] in (0, 1) and type(got[7]) is int      # FMI 3.0 Boolean as 1/0
        last_mode = row[2]                                     # mode, after the step


def test_a_mixed_archive_records_every_type(source, counter3, tmp_path):
    archive = export_ssp(mixed(source, counter3), tmp_path / "mixed.ssp",
                         Experiment(0.0, STOP, STEP))
    done = subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", "run", "--system",
                           str(archive), "--out", str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "out" / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    want = expected_rows()
    assert len(rows) == len(want) + 1
    for got, row in zip(rows[1:], want):
        assert got[1:5] == [str(v) for v in row[1:5]]
        assert got[6:9] == [str(v) for v in row[6:9]]


@pytest.mark.parametrize("connection, message", [
    (Connection("src", "high", "ctr", "increment"),
     "types do not match: Boolean output, Int32 input"),
    (Connection("src", "x", "ctr", "prefix"), "types do not match: Real output, String input"),
    (Connection("ctr", "y", "src", "offset"), "types do not match: Float64 output, Integer input"),
])
def test_mismatched_types_across_the_standards_are_named(source, counter3, connection,
                                                         message):
    connections = [c for c in CONNECTIONS + [MODE]
                   if (c.target, c.input) != (connection.target, connection.input)]
    with pytest.raises(SystemDescriptionError, match=message):
        mixed(source, counter3, connections + [connection]).check()


LAST_MODE = Connection("ctr", "last_mode", "src", "offset")   # FMI 3.0 Enumeration -> Integer


def test_a_64_bit_enumeration_feeds_a_32_bit_integer_if_its_items_fit(source, counter3,
                                                                      tmp_path):
    connections = [c for c in CONNECTIONS if c.input != "offset"] + [MODE, LAST_MODE]
    mixed(source, counter3, connections).check()             # items 1, 2, 3: they fit
    with zipfile.ZipFile(counter3) as z:
        text = z.read("modelDescription.xml").decode()
    assert '<Item name="falling" value="3" description=""/>' in text
    wide = fake_fmu(tmp_path, "WideCounter3",
                    text.replace('<Item name="falling" value="3" description=""/>',
                                 '<Item name="falling" value="5000000000" description=""/>'))
    with pytest.raises(SystemDescriptionError, match=(
            "connection ctr.last_mode -> src.offset: a 64-bit Enumeration into a 32-bit "
            "Integer: its items falling do not fit")):
        mixed(source, wide, connections).check()
