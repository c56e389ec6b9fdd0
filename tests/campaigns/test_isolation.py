"""A campaign survives its FMUs (campaigns.isolation): a run whose plant crashes or exits
its process is one ``crashed`` row (tried twice), a run that hangs is a ``timed out`` row,
each with the simulated time reached, and the other runs complete on the same workers."""
import os
import time

import pytest

from heli_cosim.campaigns.cluster import dask_client

from support.collect import collected
from heli_cosim.campaigns.worker import Case, Runs


def test_crashes_exits_and_hangs_are_rows_and_the_campaign_goes_on(misbehaving, tmp_path,
                                                                   monkeypatch):
    modes = [0, 1, 0, 2, 3, 0]                   # behave, SIGSEGV, behave, hang, exit, behave
    cases = [Case(i, {"plant": {"mode": mode, "at": 0.5}}) for i, mode in enumerate(modes)]
    settings = Runs.of("hover", 1.0, run_timeout=20.0)
    monkeypatch.setenv("TMPDIR", str(tmp_path))  # (the workers' temporary folder)
    with dask_client(workers=2) as client:
        before = set(client.run(os.getpid).values())
        results = collected(client, cases, misbehaving, settings)
        after = set(client.run(os.getpid).values())
    rows = [row for row, _, _ in results]
    assert [r["run"] for r in rows] == list(range(6))
    assert [r["status"] for r in rows] == ["completed", "crashed", "completed", "timed out",
                                           "crashed", "completed"], rows
    assert "killed by SIGSEGV in plant's fmi2DoStep at t = 0.5 s" in rows[1]["error"]
    assert "twice" in rows[1]["error"] and "in a new process" in rows[1]["error"]
    assert "exit status 3 in plant's fmi2DoStep at t = 0.5 s" in rows[4]["error"]
    assert "no result within 20 s of wall time" in rows[3]["error"]
    assert "it hung in plant's fmi2DoStep at t = 0.5 s" in rows[3]["error"]
    assert before == after                       # the Dask workers themselves never died
    # nothing of the runners left once the workers have gone (their processes clean up
    # after a worker that ended without closing them, within a second of its end)
    deadline = time.monotonic() + 10
    while list(tmp_path.glob("heli_cosim_*")) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not list(tmp_path.glob("heli_cosim_*"))


def test_the_run_timeout_reaches_the_campaign_settings(tmp_path):
    import heli_cosim
    from heli_cosim.cli.main import parser
    args = parser().parse_args(["montecarlo", "--run-timeout", "90", "--out", str(tmp_path)])
    assert args.run_timeout == 90.0
    with pytest.raises(heli_cosim.HeliCosimError, match="--run-timeout must be positive"):
        heli_cosim.montecarlo(runs=1, run_timeout=0, native=True, stop_time=1)


@pytest.mark.parametrize("native, loop", [(True, "compiled"), (False, "python")])
def test_both_loops_keep_the_watch_current(native, loop, misbehaving):
    """The point, component and call under way, stored before each call: what a runner's
    watcher reads when its process dies (the compiled loop in stepper.c, the Python loop
    in Master)."""
    from heli_cosim.master.master import Master
    from heli_cosim.helicopter.runner import make_system
    from heli_cosim.master.stepper import Watch
    system = make_system("hover", native=native,
                         replaces=[] if native else [f"plant={misbehaving['plant']}"])
    watch = Watch(-1, -1, 0)
    master = Master(system, 0.01, watch=watch)
    assert master.run(0.5).completed
    assert master.loop_used == loop
    assert watch.k == 50 and 0 <= watch.component < 4 and watch.call in (1, 2)
