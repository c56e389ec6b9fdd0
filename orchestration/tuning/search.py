"""The optimizers a tuning can use, behind one ask/tell interface over unit points: CMA-ES
(pycma, the default) and TPE (optuna's, where optuna is installed). Both are told a
generation's scores at once, after its candidates were flown together, and each draws
from a random state of its own seeded by the tuning's seed, so that a tuning replayed from
its journal asks exactly what it asked before (``--resume``). Why CMA-ES: docs/tuning.md.
"""
import math

import numpy as np

from ..errors import UsageError, did_you_mean


class Optimizer:
    """``ask()`` -> a generation of unit points (arrays in [0, 1]^n); ``tell(points,
    scores)`` the points flown (repaired ones may differ from those asked) and their
    scores, lower better."""
    name = None

    def ask(self):
        raise NotImplementedError

    def tell(self, points, scores):
        raise NotImplementedError


class CmaEs(Optimizer):
    """pycma's CMA-ES in the unit box (its own bound handling), step size ``sigma``
    (unit box widths: 0.15 spans a factor of about 2 of the default bounds' 100), the
    population pycma's default 4 + 3 ln n unless given. pycma draws from numpy's global
    random state: it is kept here between calls and put back after each."""
    name = "cmaes"

    def __init__(self, start, seed, population=None, sigma=0.15):
        import cma
        saved = np.random.get_state()
        options = {"bounds": [0.0, 1.0], "seed": int(seed) + 1, "verbose": -9}
        if population:
            options["popsize"] = int(population)
        self._es = cma.CMAEvolutionStrategy(list(map(float, start)), sigma, options)
        self._state = np.random.get_state()
        np.random.set_state(saved)
        self.population = self._es.popsize

    def _own(self, call):
        saved = np.random.get_state()
        np.random.set_state(self._state)
        try:
            return call()
        finally:
            self._state = np.random.get_state()
            np.random.set_state(saved)

    def ask(self):
        return [np.asarray(x, dtype=float) for x in self._own(self._es.ask)]

    def tell(self, points, scores):
        self._own(lambda: self._es.tell([np.asarray(p, dtype=float) for p in points],
                                        [float(s) for s in scores]))


class Tpe(Optimizer):
    """optuna's TPE sampler (seeded; a generation asked as pending trials, the constant
    liar keeping them apart), told the same scores."""
    name = "tpe"

    def __init__(self, start, seed, population=None, sigma=None):
        try:
            import optuna
        except ImportError:
            raise UsageError("--optimizer tpe needs optuna: pip install optuna") from None
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        sampler = optuna.samplers.TPESampler(seed=int(seed), constant_liar=True,
                                             n_startup_trials=10)
        self._study = optuna.create_study(sampler=sampler, direction="minimize")
        self._n = len(start)
        self.population = int(population or 4 + math.floor(3 * math.log(self._n)))
        self._study.enqueue_trial({f"x{i}": float(v) for i, v in enumerate(start)})
        self._pending = []

    def ask(self):
        self._pending = [self._study.ask() for _ in range(self.population)]
        return [np.array([t.suggest_float(f"x{i}", 0.0, 1.0) for i in range(self._n)])
                for t in self._pending]

    def tell(self, points, scores):
        for trial, score in zip(self._pending, scores):
            self._study.tell(trial, float(score))
        self._pending = []


OPTIMIZERS = {kind.name: kind for kind in (CmaEs, Tpe)}


def optimizer_of(name, start, seed, population=None):
    if name not in OPTIMIZERS:
        raise UsageError(f"--optimizer {name}: unknown; known: {', '.join(OPTIMIZERS)}"
                         f"{did_you_mean(name, OPTIMIZERS)}")
    return OPTIMIZERS[name](start, seed, population)
