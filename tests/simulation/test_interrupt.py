"""Ctrl-C during a run: one line saying where the run was interrupted, the results up to
there kept, exit 130 (128 + SIGINT), not an FMU's failure."""
import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pythonfmu import FmuBuilder

import heli_cosim
from heli_cosim.blocks import python_fmus as build
from support.interrupt import interrupt_a_run

HERE = Path(__file__).parents[1]      # (tests/)


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_ctrl_c_ends_the_run_with_130_and_keeps_its_results(tmp_path, loop):
    options = []
    if loop == "python":        # no dependencies declared: an algebraic loop, Python's loop
        plain = build.build_fmu("plant", tmp_path / "plain", complete_description=False)
        options = ["--replace", f"plant={plain}"]
    code, err = interrupt_a_run(tmp_path / "run", *options)
    assert code == 130, err
    assert len(err.strip().splitlines()) == 1, err
    found = re.fullmatch(r"heli-cosim: run interrupted at t = ([\d.]+) s; results up to "
                         r"t = ([\d.]+) s kept in (.*); summary: (.*)", err.strip())
    assert found, err
    stopped, kept = float(found[1]), float(found[2])
    times = np.loadtxt(found[3], delimiter=",", skiprows=1)[:, 0]
    assert times[-1] == pytest.approx(kept) and 0 < kept <= stopped < 5000
    assert np.allclose(np.diff(times), 0.01)
    assert "doStep" not in err and "KeyboardInterrupt" not in err
    summary = json.loads(Path(found[4]).read_text())
    assert summary["interrupted"] == "SIGINT" and summary["last_row_s"] == times[-1]


def test_keyboard_interrupt_inside_an_fmu_is_an_interruption(tmp_path):
    """Without the command's handler (a script), Ctrl-C raises KeyboardInterrupt in the
    FMU's Python code, which reports it as its failure: still an interruption. (Its own
    build of the plant: pythonfmu reports the exception as fmi2Fatal, which bars that FMU
    file for the rest of the process.)"""
    plant = FmuBuilder.build_FMU(HERE / "fmus" / "failing_plant.py", dest=tmp_path)
    result = heli_cosim.simulate("hover", replace={"plant": plant},
                                 parameters={"plant.interrupt_at": 0.3, "plant.fail_at": 1})
    assert not result.completed and result.interrupted
    assert result.error == "interrupted at t = 0.3 s"
    assert result.time[-1] == pytest.approx(0.3) and len(result.time) == 31


def test_an_interrupted_campaign_keeps_the_runs_done_and_exits_130(tmp_path):
    """Ctrl-C during a Monte-Carlo campaign: the runs not yet done are cancelled, the rows
    of those done are written, the cluster is shut down, exit 130 with one line."""
    import csv
    campaign = subprocess.Popen(
        [sys.executable, "-m", "heli_cosim.cli.main", "montecarlo", "--runs", "400", "--workers",
         "2", "--stop-time", "200", "--out", tmp_path], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    time.sleep(20)                       # the cluster up and some runs done, not 400
    campaign.send_signal(signal.SIGINT)
    _, err = campaign.communicate(timeout=300)
    assert campaign.returncode == 130, err
    line = [l for l in err.splitlines() if "interrupted" in l]
    assert len(line) == 1, err
    done = int(re.search(r"after (\d+) of 400 runs", line[0]).group(1))
    assert done < 400
    with open(tmp_path / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == done and all(r["status"] == "completed" for r in rows)
