"""Runs call sequences on our FMUs through their raw FMI functions, in a process of its
own, so that a crash is the caller's failure (tests/hosts/test_fuzz_state_machine.py,
benchmarks/bench_fuzz.py), not the caller's death.

    python fuzz_driver.py BATCH.json      # {"fmi": 2|3, "fmus": {block: path},
                                          #  "sequences": [{"block": .., "calls": [..]}]}
    python fuzz_driver.py --random N --seed S --fmi 2|3 FMU...   (benchmarks/bench_fuzz.py)

Before each sequence it prints ``SEQ <i>`` (flushed), so that a crash names the sequence
it happened in; at the end one JSON line: the sequences and calls run and the property
violations found. The properties (``Sequence``): no Fatal status; a call FMI's state
machine or the variables forbid (fuzz_model.expected) returns Error with a log message;
a NULL instance comes with a log message; and every instance, replayed on a fresh
instance with only the calls that returned OK, gets bit-identical values: a refused call
left nothing behind, and nothing leaks between instances.
"""
import json
import os
import random
import struct
import sys
import tempfile

import fuzz_model as fm
from fuzz_calls import Fmi2Calls, Fmi3Calls


TRACE = os.environ.get("HELI_FUZZ_TRACE") == "1"     # each call on stderr, for a hang


def same(a, b):
    """Bit-identical values (NaN included)."""
    pack = (lambda v: struct.pack("<d", v)) if isinstance(a, float) else (lambda v: v)
    return type(a) is type(b) and pack(a) == pack(b)


class Sequence:
    """One sequence of calls on one FMU, with its slots of instances and saved states."""

    def __init__(self, calls, variables):
        self.api, self.variables = calls, variables
        self.violations, self.count = [], 0
        self.slots = {}            # slot -> fm.Slot

    def violation(self, index, call, what):
        self.violations.append({"call": index, "op": call, "what": what})

    def check(self, index, call, status, expected, logged, slot=None):
        """Status against the model's expectation; the phase follows what happened."""
        self.count += 1
        if status not in self.api.STATUSES:
            return self.violation(index, call, f"status {status} is no FMI status")
        if status == self.api.FATAL:
            return self.violation(index, call, "Fatal")
        if expected == fm.ERROR and status != self.api.ERROR:
            return self.violation(index, call, f"illegal call returned {status}, not Error")
        if expected == fm.OK and status != self.api.OK:
            return self.violation(index, call, f"legal call returned {status}")
        if status != self.api.OK and not logged:
            return self.violation(index, call, f"status {status} without a log message")

    def run(self, calls):
        for index, call in enumerate(calls):
            if TRACE:
                print("CALL", index, json.dumps(call), file=sys.stderr, flush=True)
            self.step(index, call)
        for slot in list(self.slots):
            self.replay_and_free(slot)
        return self

    def step(self, index, call):
        op, k = call[0], call[1]
        slot = self.slots.get(k)
        if op == "many":
            return self.many(index, call)
        if op == "inst":
            if slot is not None:
                self.replay_and_free(k)
            handle, logged = self.api.logged(self.api.instantiate, f"fuzz{k}")
            self.count += 1
            if not handle:
                return self.violation(index, call, "instantiation failed") if not logged \
                    else None
            self.slots[k] = fm.Slot(handle)
            return
        if slot is None:
            return                                   # (no instance in that slot)
        if op == "free":
            return self.replay_and_free(k)
        expected = fm.expected(call, slot, self.variables, self.api.VERSION)
        status, result, logged = self.api.perform(slot, call, self.variables)
        if status is None:
            return                                   # (no such call in this version)
        self.check(index, call, status, expected, logged)
        if status == self.api.OK:
            slot.applied(call, result)
        elif status == self.api.ERROR and op == "exit":
            pass                                     # stays in initialisation mode

    def many(self, index, call):
        """Many instances at once, then freed: each made, or refused with a message."""
        handles = []
        for i in range(call[1]):
            handle, logged = self.api.logged(self.api.instantiate, f"many{i}")
            self.count += 1
            if handle:
                handles.append(handle)
            elif not logged:
                self.violation(index, call, f"instance {i} refused without a message")
        for handle in handles:
            self.api.free(handle)
            self.count += 1

    def replay_and_free(self, k):
        """Replay slot k's OK calls on a fresh instance: the same values, bit for bit."""
        slot = self.slots.pop(k)
        handle, _ = self.api.logged(self.api.instantiate, f"replay{k}")
        if handle:
            fresh = fm.Slot(handle)
            for call, result in slot.history:
                status, got, _ = self.api.perform(fresh, call, self.variables)
                if status is None:
                    continue
                self.count += 1
                if status != self.api.OK:
                    self.violation(-1, call, f"replay: status {status} where it was OK")
                    break
                fresh.applied(call, got)
                if result is not None and not same(result, got):
                    self.violation(-1, call, f"replay: {got!r} where it was {result!r}")
                    break
            self.release(fresh)
        self.release(slot)

    def release(self, slot):
        for state in slot.states:
            if state is not None:
                self.api.free_state(slot.handle, state)
        self.api.free(slot.handle)
        self.count += 1


def load(fmi, path, folder):
    api = (Fmi2Calls if fmi == 2 else Fmi3Calls)(path, folder)
    return api, fm.variables(api.description, fmi)


def run_batch(batch):
    total = {"sequences": 0, "calls": 0, "violations": []}
    apis = {}
    with tempfile.TemporaryDirectory() as folder:
        for block, path in batch["fmus"].items():
            apis[block] = load(batch["fmi"], path, f"{folder}/{block}")
        for i, sequence in enumerate(batch["sequences"]):
            print(f"SEQ {i}", flush=True)
            api, variables = apis[sequence["block"]]
            done = Sequence(api, variables).run(sequence["calls"])
            total["sequences"] += 1
            total["calls"] += done.count
            total["violations"] += [{"sequence": i, **v} for v in done.violations]
    return total


def random_batch(fmi, paths, n, seed):
    """n random sequences (fuzz_model.random_calls), for the benchmark."""
    rng = random.Random(seed)
    blocks = {f"b{i}": p for i, p in enumerate(paths)}
    return {"fmi": fmi, "fmus": blocks,
            "sequences": [{"block": rng.choice(list(blocks)),
                           "calls": fm.random_calls(rng)} for _ in range(n)]}


def main(argv):
    if argv[0] == "--random":
        n, seed, fmi = int(argv[1]), int(argv[3]), int(argv[5])
        batch = random_batch(fmi, argv[6:], n, seed)
    else:
        with open(argv[0]) as f:
            batch = json.load(f)
    result = run_batch(batch)
    print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
