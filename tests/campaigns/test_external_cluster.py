"""A campaign on a Dask cluster someone else runs (docs/campaigns.md, "On an existing
cluster"): a real ``dask scheduler`` and two ``dask worker`` processes (one thread each,
under their nannies) on the loopback, the campaign sent there with ``--scheduler``. A
worker killed part way costs the runs it had under way, flown again elsewhere: every run
completes and the table is the local cluster's, byte for byte; a plant that crashes,
exits or hangs is a row and the workers live on; a client killed with SIGKILL resumes
against the same scheduler to the uninterrupted table."""
import json
import os
import signal
import time
from pathlib import Path

import pytest
from distributed import Client

from support.clusters import WAIT, _end, _session, finished, heli_cosim
from support.collect import collected, rows_in
from heli_cosim.campaigns.worker import Case, Runs

# native FMUs, 20 s square missions: ~0.02 s a run, so 400 runs take some seconds on two
# workers and a kill lands with some rows written and many not
RUNS = 400
CAMPAIGN = ["montecarlo", "--native", "--runs", str(RUNS), "--seed", "3", "--stop-time", "20"]


class External:
    """``dask scheduler`` (a free port of the OS's choosing, no dashboard) and
    ``dask worker`` processes with nannies, all on 127.0.0.1."""

    def __init__(self, folder, workers=2):
        self.folder, self.processes = Path(folder), []
        self.log = open(self.folder / "dask.log", "wb")
        info = self.folder / "scheduler.json"
        self.processes.append(_session(
            "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
            "--no-dashboard", "--scheduler-file", info, log=self.log))
        deadline = time.monotonic() + WAIT
        while not info.is_file() or not info.read_text().strip().endswith("}"):
            assert time.monotonic() < deadline, self.logged()
            time.sleep(0.1)
        self.address = json.loads(info.read_text())["address"]
        for i in range(workers):
            self.processes.append(_session(
                "-m", "dask", "worker", self.address, "--host", "127.0.0.1", "--nthreads", "1",
                "--nworkers", "1", "--nanny", "--no-dashboard", "--name", f"external-{i}",
                "--death-timeout", "60", log=self.log))
        self.client = Client(self.address, timeout="30s")
        self.wait_for(workers)

    def logged(self):
        self.log.flush()
        return (self.folder / "dask.log").read_text(errors="replace")[-4000:]

    def wait_for(self, n):
        """Until ``n`` workers are registered; their process ids."""
        deadline = time.monotonic() + WAIT
        while len(self.client.nthreads()) != n:
            assert time.monotonic() < deadline, self.logged()
            time.sleep(0.2)
        return self.client.run(os.getpid)

    def close(self):
        self.client.close()
        for process in reversed(self.processes):
            _end(process)
        self.log.close()


@pytest.fixture(scope="module")
def external(tmp_path_factory):
    cluster = External(tmp_path_factory.mktemp("external"))
    try:
        yield cluster
    finally:
        cluster.close()


@pytest.fixture(scope="module")
def local_table(tmp_path_factory):
    """runs.csv of the same campaign on a local cluster of 2 workers."""
    out = tmp_path_factory.mktemp("local")
    began = time.monotonic()
    finished(heli_cosim(*CAMPAIGN, "--workers", "2", "--out", out))
    print(f"local cluster: {time.monotonic() - began:.1f} s (native build included)")
    return (out / "runs.csv").read_bytes()


def _runs_under_way(external, address):
    """The runs of the task the worker at ``address`` is computing (None if none)."""
    def executing(dask_worker=None):
        return [ts.key for ts in dask_worker.state.executing]
    keys = external.client.run(executing, workers=[address]).get(address, [])

    def runs(keys, dask_scheduler=None):
        try:                                  # (a Task's arguments: Dask 2025 on)
            return sum(len(dask_scheduler.tasks[k].run_spec.args[0]) for k in keys
                       if k in dask_scheduler.tasks)
        except (AttributeError, TypeError, IndexError):
            return None
    return external.client.run_on_scheduler(runs, keys) if keys else 0


def a_quarter_done(address, out):
    """The campaign started on the scheduler at ``address``, once a quarter of its rows
    are in ``out``'s table (the process, still running)."""
    campaign = heli_cosim(*CAMPAIGN, "--scheduler", address, "--out", out)
    deadline = time.monotonic() + WAIT
    while len(rows_in(out / "runs.csv")) < RUNS // 4:
        assert campaign.poll() is None and time.monotonic() < deadline, campaign.stderr.read()
        time.sleep(0.02)
    return campaign


def test_a_worker_killed_part_way_costs_no_run_and_changes_no_byte(external, local_table,
                                                                   tmp_path):
    pids = external.wait_for(2)
    out = tmp_path / "a"
    began = time.monotonic()
    campaign = a_quarter_done(external.address, out)
    victim = sorted(pids)[0]
    under_way = _runs_under_way(external, victim)
    os.kill(pids[victim], signal.SIGKILL)                # the worker, not its nanny
    at_kill = len(rows_in(out / "runs.csv"))
    finished(campaign)
    print(f"external cluster, a worker killed after {at_kill} rows: "
          f"{time.monotonic() - began:.1f} s; {under_way} runs under way on it, flown again")
    assert at_kill < RUNS                                 # the kill landed part way
    report = json.loads((out / "campaign.json").read_text())
    assert report["runs_done"] == report["completed"] == RUNS
    assert (out / "runs.csv").read_bytes() == local_table
    after = external.wait_for(2)                          # its nanny started it again
    assert pids[victim] not in after.values()
    assert external.client.run_on_scheduler(           # (the campaign's FMUs unregistered)
        lambda dask_scheduler=None: [n for n in dask_scheduler.worker_plugins
                                     if n.startswith("heli-cosim")]) == []


def test_crashes_exits_and_hangs_are_rows_and_the_external_workers_live_on(external,
                                                                          misbehaving):
    """The modes differ run by run, which the command line cannot set: run_cases, with a
    Client to the external scheduler, as heli-cosim montecarlo --scheduler calls it."""
    modes = [0, 1, 0, 2, 3, 0]                   # behave, SIGSEGV, behave, hang, exit, behave
    cases = [Case(i, {"plant": {"mode": mode, "at": 0.5}}) for i, mode in enumerate(modes)]
    settings = Runs.of("hover", 1.0, run_timeout=5.0)
    before = external.wait_for(2)
    began = time.monotonic()
    rows = [row for row, _, _ in collected(external.client, cases, misbehaving, settings)]
    print(f"misbehaving plant on the external cluster: {time.monotonic() - began:.1f} s")
    assert [r["status"] for r in rows] == ["completed", "crashed", "completed", "timed out",
                                           "crashed", "completed"], rows
    assert "killed by SIGSEGV in plant's fmi2DoStep at t = 0.5 s" in rows[1]["error"]
    assert "exit status 3 in plant's fmi2DoStep at t = 0.5 s" in rows[4]["error"]
    assert "no result within 5 s of wall time" in rows[3]["error"]
    assert "it hung in plant's fmi2DoStep at t = 0.5 s" in rows[3]["error"]
    assert external.client.run(os.getpid) == before      # no Dask worker died


def test_a_client_killed_part_way_resumes_on_the_same_scheduler(external, local_table,
                                                                tmp_path):
    external.wait_for(2)
    out = tmp_path / "c"
    began = time.monotonic()
    killed = a_quarter_done(external.address, out)
    os.killpg(killed.pid, signal.SIGKILL)
    killed.wait(timeout=WAIT)
    kept = len(rows_in(out / "runs.csv"))
    assert kept < RUNS
    finished(heli_cosim(*CAMPAIGN, "--scheduler", external.address, "--resume", "--out", out))
    report = json.loads((out / "campaign.json").read_text())
    print(f"client killed after {kept} rows, resumed: {time.monotonic() - began:.1f} s in all,"
          f" {report['runs_done']} runs flown on resume")
    assert report["runs_resumed"] >= kept and report["runs_done"] == RUNS - report["runs_resumed"]
    assert (out / "runs.csv").read_bytes() == local_table
    external.wait_for(2)                                  # the workers lived on


def test_a_worker_of_two_threads_runs_a_runner_for_each(local_table, tmp_path):
    """``dask worker`` runs one thread a core unless told otherwise: each thread has its
    own runner process, and the table is the same."""
    from distributed import LocalCluster
    from heli_cosim.campaigns import isolation
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, host="127.0.0.1",
                      dashboard_address=":0", silence_logs=40) as cluster, \
            Client(cluster) as client:
        finished(heli_cosim(*CAMPAIGN, "--scheduler", cluster.scheduler_address,
                            "--out", tmp_path))
        runners = client.run(lambda: sorted({thread for thread, _, _ in isolation._RUNNERS}))
    assert [len(threads) for threads in runners.values()] == [2]
    assert (tmp_path / "runs.csv").read_bytes() == local_table


def test_a_scheduler_lost_part_way_writes_no_row_of_it_and_resumes(external, local_table,
                                                                   tmp_path):
    """The runs under way when the scheduler goes are no rows (they did not fail): the
    command ends with an error and --resume on another scheduler flies them."""
    (tmp_path / "doomed").mkdir()
    doomed = External(tmp_path / "doomed", workers=1)
    out = tmp_path / "c"
    try:
        campaign = a_quarter_done(doomed.address, out)
        os.killpg(doomed.processes[0].pid, signal.SIGKILL)     # the scheduler
        _, err = campaign.communicate(timeout=WAIT)
    finally:
        doomed.close()
    kept = rows_in(out / "runs.csv")
    print(f"scheduler killed: {len(kept)} rows kept; {err.strip().splitlines()[-1]}")
    # a campaign failed part way (exit 1), not bad input
    assert campaign.returncode == 1 and "lost its Dask cluster" in err, err
    assert len(kept) < RUNS and not [row for row in kept if ",failed," in row]
    finished(heli_cosim(*CAMPAIGN, "--scheduler", external.address, "--resume", "--out", out))
    assert (out / "runs.csv").read_bytes() == local_table
