"""Faults of the machine and of the job scheduler, made for real (no mocks): SIGTERM sent
to real runs at random points, twice, to a real-time run and to a campaign; a tmpfs of a
few MB as the full disk of a run's output, of a campaign's table and of the cache.

Each interrupted run must leave a results.csv that is a prefix, to the byte and ending at
a whole row, of the same run uninterrupted, and a summary.json saying where it stopped."""
import contextlib
import csv
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support.system import mounted_tmpfs

COMMAND = [sys.executable, "-m", "heli_cosim.cli.main"]
SIGNALS = 100                     # SIGTERMs at random points
PARALLEL = 2                      # runs at a time (the CI machine has 2 cores)
STOP = "60"                       # s of the square mission: twelve compiled chunks


def started(out, *options, stop=STOP, env=None):
    """The run; its standard error into a file beside ``out`` (not a pipe: the figure's
    process, in the background, holds the command's standard error until it is done)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.with_name(out.name + ".err"), "w") as err:
        return subprocess.Popen([*COMMAND, "run", "--mission", "square", "--stop-time", stop,
                                 *options, "--out", str(out)], stdout=subprocess.DEVNULL,
                                stderr=err, env=env)


def ended(process, out, timeout=300):
    """The exit status and the standard error of a run ``started`` gave."""
    process.wait(timeout=timeout)
    return process.returncode, out.with_name(out.name + ".err").read_text()


def wait_for_rows(process, path, rows=1, guard=300):
    """Until results.csv has ``rows`` rows (the run is under way) or the process ended."""
    deadline = time.monotonic() + guard
    while process.poll() is None:
        try:
            if path.read_bytes().count(b"\n") > rows:
                return
        except FileNotFoundError:
            pass
        assert time.monotonic() < deadline, "the run wrote no rows"
        time.sleep(0.005)


def children(pid):
    """The processes a run started (its figure's painter), by /proc."""
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def check_prefix(out, whole, code, err):
    """results.csv a whole-row prefix of ``whole``; summary.json says where it stopped."""
    data = (out / "results.csv").read_bytes()
    assert whole.startswith(data) and data.endswith(b"\r\n"), (code, err, len(data))
    summary = json.loads((out / "summary.json").read_text())
    rows = data.count(b"\r\n") - 1
    if code == 0:
        assert summary["completed"] and data == whole
        return "completed"
    assert code == 143, (code, err)
    assert not summary["completed"] and summary["interrupted"] == "SIGTERM"
    last = float(data.rsplit(b"\r\n", 2)[-2].split(b",")[0]) if rows else None
    assert summary["last_row_s"] == last
    line = err.strip()
    assert "\n" not in line and "by SIGTERM; results up to" in line and \
        "summary: " in line, err
    return "interrupted"


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory):
    """The uninterrupted run's results.csv, and the seconds from its header to its last
    rows (the span the signals are sent in)."""
    out = tmp_path_factory.mktemp("whole")
    run = started(out / "run")
    wait_for_rows(run, out / "run" / "results.csv", rows=0)
    began = grew = time.monotonic()
    size = 0
    while not (out / "run" / "summary.json").exists() and run.poll() is None:
        now = (out / "run" / "results.csv").stat().st_size
        if now != size:
            size, grew = now, time.monotonic()
        time.sleep(0.002)
    span = grew - began                 # from the header to the last rows
    code, err = ended(run, out / "run")
    assert code == 0, err
    return (out / "run" / "results.csv").read_bytes(), span


def test_sigterm_at_a_hundred_random_points_leaves_a_prefix_and_a_summary(tmp_path,
                                                                         whole_run):
    """Each SIGTERM sent at a random time after the run's header, up to a quarter past
    the time the uninterrupted run took from its header to its last rows: exit 143 with a
    whole-row prefix and a summary, or (sent after the loop) exit 0 with the whole
    results."""
    whole, span = whole_run
    seed = random.randrange(1 << 30)
    rng = random.Random(seed)
    outcomes, pending, k = {"completed": 0, "interrupted": 0}, [], 0
    while k < SIGNALS or pending:
        while k < SIGNALS and len(pending) < PARALLEL:
            out = tmp_path / f"r{k}"
            process = started(out)
            pending.append((process, out, rng.uniform(0, 1.25 * span)))
            k += 1
        process, out, delay = pending.pop(0)
        wait_for_rows(process, out / "results.csv", rows=0)      # the header: under way
        time.sleep(delay)
        painters = children(process.pid)
        process.send_signal(signal.SIGTERM)
        outcomes[check_prefix(out, whole, *ended(process, out))] += 1
        for pid in painters:             # its figure is not what is tested: CPU spared
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        shutil.rmtree(out, ignore_errors=True)
    print(f"seed {seed}: {outcomes} of {SIGNALS} SIGTERMs, span {span:.2f} s")
    assert outcomes["interrupted"] >= SIGNALS // 4, outcomes


def test_a_second_sigterm_ends_the_run_at_once(tmp_path):
    """A paced run sees the first SIGTERM only at the end of its chunk; a second one,
    50 ms later, ends the process by SIGTERM's own action at once."""
    run = started(tmp_path / "run", "--real-time", "1", stop="600")
    wait_for_rows(run, tmp_path / "run" / "results.csv", rows=5)
    run.send_signal(signal.SIGTERM)
    time.sleep(0.05)
    sent = time.monotonic()
    run.send_signal(signal.SIGTERM)
    code, err = ended(run, tmp_path / "run", timeout=60)
    assert code == -signal.SIGTERM and time.monotonic() - sent < 2.0, err


def test_a_real_time_run_on_sigterm_leaves_its_isolation(tmp_path):
    """SIGTERM to a run at real time with a priority and locked memory: the loop leaves
    its isolation (the priority and the locks given back, reported in the summary), the
    rows kept, exit 143."""
    out = tmp_path / "run"
    run = started(out, "--real-time", "1", "--rt-priority", "10", stop="600")
    wait_for_rows(run, out / "results.csv", rows=50)
    run.send_signal(signal.SIGTERM)
    code, err = ended(run, out, timeout=60)
    assert code == 143, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] == "SIGTERM"
    isolation = summary["real_time"]["isolation"]
    assert isolation["rt_priority"] in (10, None)    # (None: refused, with a warning)
    assert (out / "pacing.png").is_file()          # drawn after the isolation was left


def test_a_campaign_on_sigterm_keeps_its_rows_and_resumes(tmp_path):
    """SIGTERM to a Monte-Carlo campaign: the runs done are in runs.csv, exit 143, one
    line; --resume flies the rest, to the table of an uninterrupted campaign."""
    options = ["montecarlo", "--mission", "hover", "--stop-time", "2", "--runs", "12",
               "--workers", "2", "--seed", "3"]
    campaign = subprocess.Popen([*COMMAND, *options, "--out", str(tmp_path / "c")],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for_rows(campaign, tmp_path / "c" / "runs.csv", rows=2, guard=600)
    campaign.send_signal(signal.SIGTERM)
    _, err = campaign.communicate(timeout=300)
    if campaign.returncode == 0:
        pytest.fail("the campaign ended before the signal: " + err)
    assert campaign.returncode == 143, err
    line = [l for l in err.splitlines() if "interrupted" in l]
    assert len(line) == 1 and "by SIGTERM" in line[0] and "--resume" in line[0], err
    with open(tmp_path / "c" / "runs.csv", newline="") as f:
        assert all(r["status"] == "completed" for r in csv.DictReader(f))
    done = subprocess.run([*COMMAND, *options, "--resume", "--out", str(tmp_path / "c")],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    whole = subprocess.run([*COMMAND, *options, "--out", str(tmp_path / "w")],
                           capture_output=True, text=True)
    assert whole.returncode == 0, whole.stderr
    assert (tmp_path / "c" / "runs.csv").read_bytes() == \
        (tmp_path / "w" / "runs.csv").read_bytes()


# -- a full disk ----------------------------------------------------------------------

FULL_RUN = re.compile(r"heli-cosim: run stopped: (.*results\.csv): writing the rows failed: "
                      r"No space left on device; results up to t = ([\d.]+) s kept in "
                      r"(.*); (summary: .*|summary\.json not written: .*)")


def filled(disk, leave=0):
    """The disk filled by a file of zeros, then ``leave`` bytes of it given back."""
    fd = os.open(disk / "filler", os.O_WRONLY | os.O_CREAT)
    try:
        while True:
            os.write(fd, bytes(4096))
    except OSError:
        pass
    os.ftruncate(fd, max(0, os.fstat(fd).st_size - leave))
    os.close(fd)


@pytest.fixture
def disk(tmp_path):
    """A 2 MB tmpfs."""
    unmount = mounted_tmpfs(tmp_path / "disk", "2m")
    yield tmp_path / "disk"
    unmount()


def test_a_full_disk_is_a_failed_run_cut_at_its_last_whole_row(disk, tmp_path):
    """The square mission's 60 s (2.6 MB of rows) into 2 MB: exit 1, one line naming the
    file, the time reached and the cause; results.csv a whole-row prefix of the run's on
    a disk with room; summary.json written (room was kept for it)."""
    whole = subprocess.run([*COMMAND, "run", "--mission", "square", "--stop-time", "60",
                            "--out", str(tmp_path / "whole")], capture_output=True, text=True)
    assert whole.returncode == 0, whole.stderr
    full = subprocess.run([*COMMAND, "run", "--mission", "square", "--stop-time", "60",
                           "--out", str(disk / "out")], capture_output=True, text=True)
    assert full.returncode == 1, full.stderr
    line = full.stderr.strip()
    found = FULL_RUN.fullmatch(line)
    assert found and "\n" not in line and "Traceback" not in full.stderr, line
    data = (disk / "out" / "results.csv").read_bytes()
    assert (tmp_path / "whole" / "results.csv").read_bytes().startswith(data)
    assert data.endswith(b"\r\n") and len(data) > 1_000_000
    last = float(data.rsplit(b"\r\n", 2)[-2].split(b",")[0])
    assert float(found[2]) == pytest.approx(last)
    summary = json.loads((disk / "out" / "summary.json").read_text())
    assert not summary["completed"] and summary["last_row_s"] == last
    assert "No space left on device" in summary["error"]
    assert not list((disk / "out").glob(".*"))       # no reserve, no partial left


def test_a_disk_full_from_the_start_says_the_summary_was_not_written(disk):
    """No room even for the header: failed before the first step, exit 1, and the line
    says summary.json could not be written."""
    (disk / "out").mkdir()
    filled(disk)
    full = subprocess.run([*COMMAND, "run", "--mission", "square", "--stop-time", "5",
                           "--out", str(disk / "out")], capture_output=True, text=True)
    assert full.returncode == 1, full.stderr
    line = full.stderr.strip()
    assert "\n" not in line and "failed before its first step" in line and \
        "summary.json not written: No space left on device" in line, line
    assert (disk / "out" / "results.csv").read_bytes() == b""


def test_a_campaign_on_a_full_disk_resumes_once_there_is_room(disk, tmp_path):
    """A campaign whose table's disk fills: exit 1 naming the table, runs.csv readable
    (whole rows); the disk made larger, --resume ends with the uninterrupted table."""
    options = ["montecarlo", "--mission", "hover", "--stop-time", "1", "--runs", "6",
               "--workers", "1", "--seed", "5"]
    out = disk / "c"
    out.mkdir()
    filled(disk, leave=8192)                        # room for the header and a row or two
    full = subprocess.run([*COMMAND, *options, "--out", str(out)], capture_output=True,
                          text=True)
    assert full.returncode == 1, full.stderr
    assert "No space left on device" in full.stderr and "Traceback" not in full.stderr
    with open(out / "runs.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows and all(len(r) == len(rows[0]) for r in rows)
    (disk / "filler").unlink()
    done = subprocess.run([*COMMAND, *options, "--resume", "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    whole = subprocess.run([*COMMAND, *options, "--out", str(tmp_path / "w")],
                           capture_output=True, text=True)
    assert whole.returncode == 0, whole.stderr
    assert (out / "runs.csv").read_bytes() == (tmp_path / "w" / "runs.csv").read_bytes()


def test_a_cache_that_fills_while_unpacking_is_a_failed_run(tmp_path, fmus):
    """The cache on a 256 kB tmpfs, too small for the four FMUs unpacked: exit 1, one
    line naming the entry and how to make room; nothing half-made left."""
    disk = tmp_path / "small"
    unmount = mounted_tmpfs(disk, "256k")
    try:
        _fill_the_cache(disk, tmp_path, fmus)
    finally:
        unmount()


def _fill_the_cache(disk, tmp_path, fmus):
    env = dict(os.environ, HELI_COSIM_CACHE=str(disk / "cache"))
    replaced = [f"--replace={block}={path}" for block, path in fmus.items()]
    run = subprocess.run([*COMMAND, "run", "--mission", "hover", "--stop-time", "1",
                          *replaced, "--out", str(tmp_path / "out")], capture_output=True,
                         text=True, env=env)
    assert run.returncode == 1, run.stderr
    line = run.stderr.strip().splitlines()[-1]
    assert "No space left on device while making it in the cache" in line, line
    assert "heli-cosim cache --prune" in line and "Traceback" not in run.stderr
    assert not list((disk / "cache").rglob("*.partial"))


def test_compare_on_sigterm_keeps_the_run_under_way_and_exits_143(tmp_path):
    """compare stops its run under way on SIGTERM as run does: that run's rows and
    summary kept, one line, exit 143 (not killed by the signal, not 130)."""
    out = tmp_path / "cmp"
    with open(tmp_path / "cmp.err", "w") as err:
        process = subprocess.Popen([*COMMAND, "compare", "--mission", "square",
                                    "--stop-time", "3600", "--out", str(out)],
                                   stdout=subprocess.DEVNULL, stderr=err)
    wait_for_rows(process, out / "rcita" / "results.csv", rows=5)
    process.send_signal(signal.SIGTERM)
    code, err = ended(process, tmp_path / "cmp")
    assert code == 128 + signal.SIGTERM, err
    assert "interrupted" in err and "SIGTERM" in err, err
    summary = json.loads((out / "rcita" / "summary.json").read_text())
    assert summary["completed"] is False
    assert not (out / "comparison.txt").exists()
