"""The anchor of issue 28: the Modelica Reference FMUs' ``Clocks`` FMU (tag v0.0.41), run
by our master in scheduled execution, gives the table of their example program
``scs_synchronous`` tick for tick.

Neither the FMU nor the program ships with any package registry, so the test runs only on
files the user gives, and skips otherwise:

``HELI_COSIM_REFERENCE_CLOCKS_FMU``
    the path of ``Clocks.fmu`` (FMI 3.0, scheduled execution): in the Reference FMUs'
    release v0.0.41 (``Reference-FMUs-0.0.41.zip``, its ``3.0`` folder), or built from
    their sources at that tag (``cmake`` then the target ``Clocks``: ``build/fmus``).
``HELI_COSIM_SCS_SYNCHRONOUS_CSV``
    the path of ``scs_synchronous_out.csv``, which their example ``examples/scs_synchronous``
    (the same sources and build, target ``scs_synchronous``) writes in its working
    directory when run where ``Clocks/binaries/<platform>/Clocks.<so|dll|dylib>`` is (the
    build's ``temp`` folder): ``time,inClock1Ticks,inClock2Ticks,inClock3Ticks,
    totalInClockTicks`` at t = 0 .. 9. If ``scs_synchronous_log.txt``, which it writes
    beside, lies next to the CSV, the output clock's ticks are checked against its
    ``fmi3GetClock`` calls; else against the model's rule (outClock ticks where
    totalInClockTicks reaches a multiple of 5).

scs_synchronous activates, at each second t = 0 .. 9, the partition of inClock1 (constant,
1 s), that of inClock2 at t = 0, 1, 8, 9 (a triggered clock: the program is its source),
that of the countdown inClock3 where the FMU gave it an interval (fmi3GetIntervalDecimal
in the clockUpdate callback), then reads outClock and the four counters. Our system is the
one FMU in scheduled execution, step 1 s, stop 9 s, inClock2 ticked by the user's ticks
(``--tick clocks.inClock2=0,1,8,9``, the API's ``ticks``). The counters and each clock's
tick column (``clocks.<clock>``) are compared with the table at every point.
"""
import csv
import json
import os
import re
import shutil
from pathlib import Path

import pytest

from heli_cosim.cli.main import main
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import System

FMU_VARIABLE = "HELI_COSIM_REFERENCE_CLOCKS_FMU"
CSV_VARIABLE = "HELI_COSIM_SCS_SYNCHRONOUS_CSV"
WHERE = ("the Reference FMUs v0.0.41: Clocks.fmu from their release (Reference-FMUs-"
         "0.0.41.zip, folder 3.0) or built from their sources, scs_synchronous_out.csv "
         "written by running their examples/scs_synchronous beside Clocks/binaries")
COUNTERS = ("inClock1Ticks", "inClock2Ticks", "inClock3Ticks", "totalInClockTicks")
# scs_synchronous: inClock2's partition at t % 8 == 0 or (t - 1) % 8 == 0, t = 0 .. 9
IN_CLOCK2 = [t for t in range(10) if t % 8 in (0, 1)]


def given(variable):
    path = os.environ.get(variable)
    if not path:
        pytest.skip(f"set {FMU_VARIABLE} and {CSV_VARIABLE} ({variable} is not set) to "
                    f"run the anchor against {WHERE}")
    path = Path(path)
    if not path.is_file():
        pytest.fail(f"{variable}={path}: no such file")
    return path


@pytest.fixture(scope="module")
def reference():
    """scs_synchronous's table: {column: [int per t]}, and outClock's ticks if its log is
    beside (else None)."""
    path = given(CSV_VARIABLE)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and list(rows[0]) == ["time", *COUNTERS], \
        f"{path}: not scs_synchronous's output (its header: time,{','.join(COUNTERS)})"
    table = {"time": [float(r["time"]) for r in rows]}
    for name in COUNTERS:
        table[name] = [int(r[name]) for r in rows]
    assert table["time"] == [float(t) for t in range(10)], \
        f"{path}: scs_synchronous records t = 0 .. 9, this has {table['time']}"
    log = path.with_name("scs_synchronous_log.txt")
    out_clock = None
    if log.is_file():
        got = re.findall(r"fmi3GetClock\(valueReferences=\{1005\}, nValueReferences=1, "
                         r"values=\{([01])\}\)", log.read_text())
        assert len(got) == len(rows), f"{log}: {len(got)} fmi3GetClock calls, not one a point"
        out_clock = [int(v) for v in got]
    return table, out_clock


@pytest.fixture(scope="module")
def clocks_fmu():
    return given(FMU_VARIABLE)


def ticks_of(counter):
    """A partition's ticks from its counter: 1 where it went up (from 0 before t = 0)."""
    return [int(b > a) for a, b in zip([0, *counter], counter)]


def expected_ticks(table, out_clock):
    ticks = {f"inClock{i}": ticks_of(table[f"inClock{i}Ticks"]) for i in (1, 2, 3)}
    if out_clock is None:                    # the model's rule: a multiple of 5 reached
        total = table["totalInClockTicks"]
        out_clock = [int(b // 5 > a // 5) for a, b in zip([0, *total], total)]
    ticks["outClock"] = out_clock
    return ticks


def compare(columns, table, out_clock):
    """Our columns ({name: [values per point]}) against scs_synchronous's table."""
    assert [float(t) for t in columns["time"]] == table["time"]
    for name in COUNTERS:
        ours = [float(v) for v in columns[f"clocks.{name}"]]
        assert ours == [float(v) for v in table[name]], (name, ours, table[name])
    for clock, ticks in expected_ticks(table, out_clock).items():
        ours = [float(v) for v in columns[f"clocks.{clock}"]]
        assert ours == [float(v) for v in ticks], (clock, ours, ticks)


def test_the_table_is_scs_synchronous_drive(reference):
    """The user's table is the one of the drive we reproduce: inClock1 every second,
    inClock2 at 0, 1, 8, 9."""
    table, _ = reference
    assert ticks_of(table["inClock1Ticks"]) == [1] * 10
    assert [t for t, tick in enumerate(ticks_of(table["inClock2Ticks"])) if tick] == IN_CLOCK2


def test_the_command_line_gives_scs_synchronous_table(reference, clocks_fmu, tmp_path):
    """``heli-cosim run`` on an SSP 2.0 folder holding the FMU, results.csv compared."""
    folder = tmp_path / "system"
    (folder / "resources").mkdir(parents=True)
    shutil.copy(clocks_fmu, folder / "resources" / "Clocks.fmu")
    (folder / "SystemStructure.ssd").write_text(
        '<?xml version="1.0" encoding="UTF-8"?>'
        '<ssd:SystemStructureDescription version="2.0" name="scs_synchronous" '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">'
        '<ssd:System name="top"><ssd:Elements>'
        '<ssd:Component name="clocks" source="resources/Clocks.fmu" '
        'implementation="ScheduledExecution"/>'
        '</ssd:Elements></ssd:System>'
        '<ssd:DefaultExperiment startTime="0" stopTime="9"/>'
        '</ssd:SystemStructureDescription>')
    out = tmp_path / "out"
    code = main(["run", "--system", str(folder), "--step-size", "1", "--stop-time", "9",
                 "--tick", "clocks.inClock2=" + ",".join(str(t) for t in IN_CLOCK2),
                 "--out", str(out)])
    assert code == 0
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    columns = {name: [r[name] for r in rows] for name in rows[0]}
    table, out_clock = reference
    compare(columns, table, out_clock)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interfaces"] == {"clocks": "scheduled execution"}
    for clock, ticks in expected_ticks(table, out_clock).items():
        assert summary["clock_ticks"][f"clocks.{clock}"] == sum(ticks), clock


def test_the_master_gives_scs_synchronous_table(reference, clocks_fmu, tmp_path):
    """The same system made in Python, its ticks given as ``System.ticks``."""
    fmu = tmp_path / "Clocks.fmu"
    shutil.copy(clocks_fmu, fmu)
    system = System({"clocks": fmu}, [], {}, {"clocks": "ScheduledExecution"})
    system.ticks = {"clocks": {"inClock2": [float(t) for t in IN_CLOCK2]}}
    system.check()
    rows = MemoryRecorder()
    result = Master(system, 1.0).run(9.0, [rows])
    assert result.completed, result.error
    table, out_clock = reference
    compare({name: list(values) for name, values in rows.arrays().items()}, table,
            out_clock)
