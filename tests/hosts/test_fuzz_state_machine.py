"""Our FMUs (native and Python, FMI 2.0 and 3.0, the four blocks each) driven through
random call sequences drawn by hypothesis, legal and illegal (fuzz_model.py: calls out
of order, wrong value references, NaN/inf/huge values, zero and negative steps, sets
after terminate, resets anywhere, FMU states saved, restored and serialised, many
instances at once). Each batch runs in a process of its own (fuzz_driver.py), so that a
crash or a hang fails the test with the sequence printed. Properties: the process exits 0
(no crash); no Fatal; an illegal call returns Error with a log message; and each
instance's OK calls replayed on a fresh instance read bit-identical values."""
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from heli_cosim.blocks.native import ensure_native
from heli_cosim.blocks.python_fmus import ensure_built

from support import fuzz_model as fm

DRIVER = Path(__file__).parents[1] / "support" / "fuzz_driver.py"
EXAMPLES = 10              # batches a kind, each of SEQUENCES sequences (~5000 calls a kind)
SEQUENCES = 20
TIMEOUT = 120              # s a batch: a hang is a failure too

KINDS = {"native FMI 2.0": (2, lambda: ensure_native(fmi_version=2)),
         "native FMI 3.0": (3, lambda: ensure_native(fmi_version=3)),
         "python FMI 2.0": (2, lambda: ensure_built(fmi_version=2)),
         "python FMI 3.0": (3, lambda: ensure_built(fmi_version=3))}

slots = st.integers(0, 2)
reals = st.one_of(st.sampled_from(fm.REALS), st.floats(), st.floats(-10, 10))
ints = st.one_of(st.sampled_from(fm.INTS), st.integers(-2 ** 31, 2 ** 31 - 1))
which = st.one_of(st.sampled_from(fm.WRONG), st.integers(0, 63))
kinds = st.sampled_from(fm.KINDS)


@st.composite
def a_set(draw):
    kind = draw(kinds)
    value = draw(reals if kind == "real" else ints if kind == "int" else st.integers(0, 1))
    return ["set", draw(slots), kind, draw(which), value]


calls = st.one_of(
    st.tuples(st.sampled_from(["inst", "free", "reset", "term", "exit", "cancel", "deriv"]),
              slots).map(list),
    st.tuples(st.sampled_from(["setup", "enter"]), slots,
              st.sampled_from([0.0, 1.5, -3.0, 1e300])).map(list),
    a_set(), a_set(),
    st.tuples(st.just("get"), slots, kinds, which).map(list),
    st.tuples(st.just("step"), slots,
              st.one_of(st.just("now"), st.just("now"), st.sampled_from(fm.REALS)),
              st.one_of(st.sampled_from(fm.STEPS), st.floats())).map(list),
    st.tuples(st.sampled_from(["save", "restore", "ser"]), slots, st.integers(0, 1)).map(list),
    st.tuples(st.just("many"), st.integers(1, 20)).map(list))

# A sequence begins with a life cycle most of the time, so that stepping is reached.
LIFE = [["inst", 0], ["setup", 0, 0.0], ["enter", 0, 0.0], ["exit", 0]]
sequences = st.tuples(st.booleans(), st.lists(calls, min_size=1, max_size=40)).map(
    lambda drawn: (LIFE if drawn[0] else [["inst", 0]]) + drawn[1])


def run_batch(fmi, fmus, batch, folder):
    """The batch in the driver's process: its result, or a failure naming the sequence
    that crashed or hung."""
    path = folder / "batch.json"
    path.write_text(json.dumps({"fmi": fmi, "fmus": {k: str(v) for k, v in fmus.items()},
                                "sequences": batch}))
    try:
        done = subprocess.run([sys.executable, str(DRIVER), str(path)], capture_output=True,
                              text=True, timeout=TIMEOUT, cwd=DRIVER.parent)
    except subprocess.TimeoutExpired as hung:
        started = (hung.stdout or b"").decode().split()
        raise AssertionError(f"a batch hung; last sequence started: "
                             f"{json.dumps(batch[_last(started)])}") from None
    if done.returncode != 0:
        last = _last(done.stdout.split())
        pytest.fail(f"the driver died (exit {done.returncode}) in sequence "
                    f"{json.dumps(batch[last])}\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def _last(words):
    """The index after the last ``SEQ`` the driver printed."""
    marks = [int(words[i + 1]) for i, w in enumerate(words[:-1]) if w == "SEQ"]
    return marks[-1] if marks else 0


@pytest.mark.parametrize("kind", KINDS)
def test_fmus_survive_random_call_sequences(kind, tmp_path):
    fmi, make = KINDS[kind]
    fmus = make()
    figures = {"sequences": 0, "calls": 0}
    started = time.perf_counter()

    @settings(max_examples=EXAMPLES, deadline=None, derandomize=False,
              suppress_health_check=list(HealthCheck))
    @given(st.lists(st.tuples(st.sampled_from(sorted(fmus)), sequences),
                    min_size=SEQUENCES, max_size=SEQUENCES))
    def batch_holds(drawn):
        batch = [{"block": block, "calls": calls} for block, calls in drawn]
        result = run_batch(fmi, fmus, batch, tmp_path)
        figures["sequences"] += result["sequences"]
        figures["calls"] += result["calls"]
        bad = result["violations"]
        assert not bad, "\n".join(
            f"{v['what']}: call {v['call']} {json.dumps(v['op'])} of sequence "
            f"{json.dumps(batch[v['sequence']])}" for v in bad[:5])

    batch_holds()
    print(f"{kind}: {figures['sequences']} sequences, {figures['calls']} calls, "
          f"{time.perf_counter() - started:.1f} s")
    assert figures["calls"] > 1000            # the fuzzing happened, at the size meant


# What the fuzzing found, each fixed at its root (docs/reliability.md), as sequences the
# driver checks: the calls fuzz_model.expected says must fail return Error with a message,
# and the batch ends (the hangs were hangs).
FOUND = {
    # the life cycle was not checked: a second exitInitializationMode re-initialised the
    # model mid-run, doStep and sets after terminate went on computing
    "phases": LIFE + [["step", 0, "now", 0.01], ["exit", 0], ["enter", 0, 0.0],
                      ["setup", 0, 0.0], ["term", 0], ["step", 0, "now", 0.01],
                      ["set", 0, "real", 0, 1.0], ["term", 0], ["reset", 0],
                      ["exit", 0], ["term", 0]],
    # substeps = 2**31 - 1 was accepted: one doStep ran for minutes
    "substeps": [["inst", 0], ["set", 0, "int", 3, 2 ** 31 - 1], ["enter", 0, 0.0],
                 ["exit", 0], ["step", 0, "now", 0.01]],
    # the reference looped for ever over a step of 1e300 s, or at t = 1e300
    "long step": LIFE + [["step", 0, "now", 1e300], ["step", 0, 1e300, 0.01]],
}
BLOCK = {"phases": "position_ctrl", "substeps": "plant", "long step": "reference"}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("found", FOUND)
def test_what_the_fuzzing_found_stays_fixed(kind, found, tmp_path):
    fmi, make = KINDS[kind]
    fmus = make()
    batch = [{"block": BLOCK[found], "calls": FOUND[found]}]
    result = run_batch(fmi, fmus, batch, tmp_path)
    assert result["violations"] == [] and result["sequences"] == 1


def test_the_driver_reports_a_crash_as_a_failure(tmp_path):
    """The harness itself: a driver that dies is a failure naming the sequence (here a
    sequence of the driver's own making that calls abort())."""
    fmus = ensure_native(fmi_version=2)
    batch = [{"block": "plant", "calls": [["inst", 0]]}]
    original = DRIVER.read_text()
    crashing = tmp_path / "fuzz_driver.py"
    crashing.write_text(original.replace("def run_batch(batch):",
                                         "def run_batch(batch):\n    print('SEQ 0', flush=True)"
                                         "\n    import os; os.abort()", 1))
    for helper in ("fuzz_model.py", "fuzz_calls.py"):
        (tmp_path / helper).write_text((DRIVER.parent / helper).read_text())
    with pytest.raises(pytest.fail.Exception, match=r"died .* in sequence .*inst"):
        _with_driver(crashing, lambda: run_batch(2, fmus, batch, tmp_path))


def _with_driver(path, call):
    global DRIVER
    saved, DRIVER = DRIVER, path
    try:
        return call()
    finally:
        DRIVER = saved
