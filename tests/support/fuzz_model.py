"""The vocabulary of the fuzzed calls and what FMI's state machine expects of each
(tests/support/fuzz_driver.py runs them; test_fuzz_state_machine.py draws them with hypothesis,
benchmarks/bench_fuzz.py with ``random_calls``).

A call is a JSON list, ``[op, slot, ...]``:
  inst, free, reset, term, exit, cancel, deriv  [op, k]
  setup  [op, k, start]            (FMI 2.0 only; FMI 3.0 gives the start to enter)
  enter  [op, k, start]
  set    [op, k, kind, which, value]   kind: "real", "int", "bool"; which >= 0 picks a
                                       variable of that kind, < 0 a wrong reference
  get    [op, k, kind, which]
  step   [op, k, t, h]             t: "now" (the end of the last step) or a number
  save, restore, ser  [op, k, j]   the slot's FMU state j (0 or 1); ser serialises and
                                   deserialises it
  many   [op, n]                   n more instances at once, then freed
"""
import math

from fmpy import read_model_description

OK, ERROR, ANY = "ok", "error", "any"
INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED = range(4)

# values a host might send, the absurd ones included
REALS = [0.0, 1.0, -1.0, 0.5, 3.0, -7.25, 1e-300, 5e-324, 1e300, -1e300, 1.7976931348623157e308,
         math.nan, math.inf, -math.inf]
INTS = [0, 1, -1, 2, 3, 10, 100, -2 ** 31, 2 ** 31 - 1]
STEPS = [0.01, 0.01, 0.01, 0.001, 0.1, 1.0, 0.0, -0.0, -0.01, math.nan, math.inf, -math.inf,
         1e300, 5e-324, 1e-12]
WRONG = [-1, -2, -3, -4]      # which < 0: another kind's variable, an output, 10**6, 2**32-1
KINDS = ("real", "int", "bool")


def variables(description, fmi):
    """{kind: [(vr, causality)]} of an FMU's variables, and the wrong references."""
    kinds = {"Real": "real", "Float64": "real", "Integer": "int", "Int32": "int",
             "Boolean": "bool"}
    found = {kind: [] for kind in KINDS}
    outputs = []
    for v in description.modelVariables:
        kind = kinds.get(v.type)
        if kind and v.causality in ("parameter", "input", "output"):
            found[kind].append((v.valueReference, v.causality))
            if v.causality == "output":
                outputs.append(v.valueReference)
    found["outputs"] = outputs
    taken = {v.valueReference for v in description.modelVariables}
    found["unknown"] = [r for r in (10 ** 6, 2 ** 32 - 1) if r not in taken]
    return found


def target(call, variables):
    """(vr, causality or None for a wrong one) of a set or get."""
    kind, which = call[2], call[3]
    mine = variables[kind]
    if which >= 0 and mine:
        return mine[which % len(mine)]
    others = [vr for k in KINDS if k != kind for vr, _ in variables[k]]
    choices = [others[0] if others else None,
               variables["outputs"][0] if call[0] == "set" and kind == "real" else None,
               *variables["unknown"]]
    pick = choices[(-which - 1) % len(choices)]
    if pick is None:
        pick = variables["unknown"][0]
    causality = "output-set" if pick in variables["outputs"] and kind == "real" \
        and call[0] == "set" else None
    return pick, causality


def expected(call, slot, variables, fmi):
    """OK, ERROR (FMI or the variables forbid the call), or ANY (it depends on values:
    parameters validated at exitInitializationMode, a model overflowing)."""
    op, phase = call[0], slot.phase
    if op in ("setup", "enter"):
        return OK if phase == INSTANTIATED else ERROR
    if op == "exit":
        return ANY if phase == INITIALIZATION else ERROR
    if op == "term":
        return OK if phase == STEPPING else ERROR
    if op == "reset":
        return OK
    if op in ("cancel", "deriv"):
        return ERROR
    if op == "get":
        return OK if target(call, variables)[1] in ("parameter", "input", "output") else ERROR
    if op == "set":
        _, causality = target(call, variables)
        value = call[4]
        if causality not in ("parameter", "input") or phase == TERMINATED:
            return ERROR
        if causality == "parameter" and phase >= STEPPING:
            return ERROR
        if call[2] == "real" and not math.isfinite(value):
            return ERROR
        return OK
    if op == "step":
        h = call[3]
        if phase != STEPPING or not (math.isfinite(h) and h > 0):
            return ERROR
        return ANY
    return OK                         # save, restore, ser


class Slot:
    """An instance, its phase as the calls that returned OK left it, its FMU states and
    its history (the OK calls, with what each get returned) for the replay."""

    def __init__(self, handle):
        self.handle, self.phase, self.time = handle, INSTANTIATED, 0.0
        self.states, self.saved = [None, None], [None, None]
        self.history = []

    def step_time(self, call):
        return self.time if call[2] == "now" else float(call[2])

    def applied(self, call, result):
        op = call[0]
        self.history.append((call, result))
        if op in ("setup", "enter"):
            self.time = float(call[2])
        if op == "enter":
            self.phase = INITIALIZATION
        elif op == "exit":
            self.phase = STEPPING
        elif op == "term":
            self.phase = TERMINATED
        elif op == "reset":
            self.phase, self.time = INSTANTIATED, 0.0
        elif op == "step":
            self.time = self.step_time(call) + call[3]
        elif op in ("save", "ser"):
            self.saved[call[2]] = (self.phase, self.time) if op == "save" \
                else self.saved[call[2]]
        elif op == "restore":
            self.phase, self.time = self.saved[call[2]]


def random_calls(rng, length=None):
    """A random sequence in the same vocabulary (the benchmark's; the test draws with
    hypothesis): mostly the legal life cycle, with every kind of mistake mixed in."""
    calls = [["inst", 0]]
    for _ in range(length or rng.randint(5, 60)):
        k = rng.randrange(3)
        op = rng.choice(("inst", "free", "reset", "term", "exit", "cancel", "deriv", "setup",
                         "enter", "set", "set", "set", "get", "get", "step", "step", "step",
                         "step", "save", "restore", "ser", "many"))
        if op == "many":
            calls.append([op, rng.randint(1, 20)])
        elif op in ("setup", "enter"):
            calls.append([op, k, rng.choice([0.0, 0.0, 1.5, -3.0, 1e300])])
        elif op in ("set", "get"):
            kind = rng.choice(KINDS)
            which = rng.choice(WRONG) if rng.random() < 0.15 else rng.randrange(64)
            call = [op, k, kind, which]
            if op == "set":
                call.append(rng.choice(REALS) if kind == "real" else
                            rng.choice(INTS) if kind == "int" else rng.randint(0, 1))
            calls.append(call)
        elif op == "step":
            calls.append([op, k, "now" if rng.random() < 0.8 else rng.choice(REALS[:10]),
                          rng.choice(STEPS)])
        elif op in ("save", "restore", "ser"):
            calls.append([op, k, rng.randrange(2)])
        else:
            calls.append([op, k])
    return calls
