"""Campaigns lose nothing when killed and go on where they stopped (campaigns.journal):
rows are on disk as runs finish; --resume flies only the missing runs and ends with the
table an uninterrupted campaign writes, to the character."""
import csv
import json
import os
import signal
import time

import pytest

from support.cli import started as heli_cosim
from support.collect import rows_in

# Python FMUs and 100 s missions: each run takes a good part of a second, so that the kill
# lands with some runs done and some not
RUNS = 10
CAMPAIGN = ["montecarlo", "--runs", str(RUNS), "--seed", "4", "--stop-time", "100",
            "--workers", "1"]




def test_a_campaign_killed_with_sigkill_resumes_to_the_uninterrupted_table(tmp_path):
    whole = heli_cosim(*CAMPAIGN, "--out", tmp_path / "whole")
    assert whole.wait(timeout=600) == 0, whole.stderr.read()
    killed = heli_cosim(*CAMPAIGN, "--out", tmp_path / "killed")
    table = tmp_path / "killed" / "runs.csv"
    deadline = time.monotonic() + 300
    while len(rows_in(table)) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(killed.pid, signal.SIGKILL)                # the client and its workers
    killed.wait(timeout=60)
    kept = rows_in(table)
    print("rows on disk when killed:", len(kept))
    assert 2 <= len(kept) < RUNS, kept                   # rows on disk as runs finished
    resumed = heli_cosim(*CAMPAIGN, "--resume", "--out", tmp_path / "killed")
    out, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    report = json.loads((tmp_path / "killed" / "campaign.json").read_text())
    assert report["runs_resumed"] >= len(kept)
    assert report["runs_done"] == RUNS - report["runs_resumed"]
    assert table.read_text() == (tmp_path / "whole" / "runs.csv").read_text()
    ours = json.loads((tmp_path / "whole" / "campaign.json").read_text())
    assert report["percentiles"] == ours["percentiles"]
    assert (tmp_path / "killed" / "campaign.png").stat().st_size > 10_000
    again = heli_cosim(*CAMPAIGN, "--resume", "--out", tmp_path / "killed")
    assert again.wait(timeout=600) == 0                  # a finished campaign: nothing to fly
    assert json.loads((tmp_path / "killed" / "campaign.json").read_text())["runs_done"] == 0
    assert table.read_text() == (tmp_path / "whole" / "runs.csv").read_text()


def test_resume_refuses_another_campaign_or_none(tmp_path):
    first = heli_cosim(*CAMPAIGN, "--out", tmp_path / "c")
    assert first.wait(timeout=600) == 0
    other = heli_cosim(*[a if a != "4" else "5" for a in CAMPAIGN], "--resume",
                       "--out", tmp_path / "c")
    _, err = other.communicate(timeout=300)
    assert other.returncode == 2 and "another campaign: seed was 4, now 5" in err, err
    nothing = heli_cosim(*CAMPAIGN, "--resume", "--out", tmp_path / "empty")
    _, err = nothing.communicate(timeout=300)
    assert nothing.returncode == 2 and "holds no campaign to resume" in err, err


def test_a_torn_last_line_is_flown_again(tmp_path):
    from heli_cosim.campaigns.journal import Journal
    path = tmp_path / "runs.csv"
    journal = Journal(path, ["run", "x", "status"], {"kind": "t"})
    journal.add({"run": 0, "x": 0.1, "status": "completed"})
    journal.add({"run": 1, "x": 1 / 3, "status": "completed"})
    with open(path, "a") as f:
        f.write("2,0.25,compl")                          # killed while writing
    again = Journal(path, ["run", "x", "status"], {"kind": "t"}, resume=True)
    assert again.done() == {0, 1}
    assert again.typed_rows()[1]["x"] == 1 / 3           # the exact float back
    with pytest.raises(Exception, match="another campaign: kind"):
        Journal(path, ["run", "x", "status"], {"kind": "u"}, resume=True)
    with open(path, newline="") as f:
        assert len(list(csv.reader(f))) == 3


@pytest.mark.parametrize("command, table", [
    (["sweep", "--native", "--parameter", "attitude_ctrl.g_e", "--values", "2,5,20",
      "--mission", "hover", "--stop-time", "20", "--workers", "1"], "sweep.csv"),
    (["steps", "--native", "--steps", "0.01,0.05", "--resolution", "0.01",
      "--stop-time", "30", "--workers", "1"], "steps.csv"),
])
def test_sweep_and_steps_resume_to_the_same_table(tmp_path, command, table):
    """A table cut after its first row (as a kill leaves it) is completed by --resume:
    the same text as the whole run's, the bisection of the step study included."""
    done = heli_cosim(*command, "--out", tmp_path / "whole")
    assert done.wait(timeout=600) == 0, done.stderr.read()
    whole = (tmp_path / "whole" / table).read_text()
    cut = tmp_path / "cut"
    cut.mkdir()
    for name in (table, f".{table}.manifest.json"):
        (cut / name).write_text((tmp_path / "whole" / name).read_text())
    lines = whole.splitlines(keepends=True)
    (cut / table).write_text("".join(lines[:2]) + lines[2][:5])
    resumed = heli_cosim(*command, "--resume", "--out", cut)
    out, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert (cut / table).read_text() == whole
    assert len(lines) >= 3 + (table == "steps.csv")


def test_a_failed_row_read_back_is_not_within_the_envelope(tmp_path):
    """An empty cell read back is NaN, which bool() would call True: the envelope count
    takes True only."""
    from heli_cosim.campaigns.journal import Journal
    from heli_cosim.campaigns.montecarlo import format_percentiles
    path = tmp_path / "runs.csv"
    journal = Journal(path, ["run", "status", "error", "within_paper_envelope"], {"k": 1})
    journal.add({"run": 0, "status": "completed", "error": "", "within_paper_envelope": True})
    journal.add({"run": 1, "status": "crashed", "error": "killed by SIGSEGV"})
    rows = Journal(path, journal.columns, {"k": 1}, resume=True).typed_rows()
    assert "2 runs: 1 completed, 1 failed; 1 within the paper's error envelope" in \
        format_percentiles(rows, {})
