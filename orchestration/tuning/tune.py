"""``tune``: the controllers' gains searched for a system over its uncertainty. Every
candidate of a generation is flown on every sample plant at once, as one campaign's runs on
the Dask cluster (campaigns.cluster: the same workers, isolation and instance reuse as
``montecarlo``), scored on its worst case (requirements), told to the optimizer (search),
journaled (journal); the best is verified on fresh plants (verify) and written (report).
"""
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..campaigns.flight import Cluster, manifest_of, prepared
from ..campaigns.montecarlo import COEFFICIENTS
from ..errors import UsageError, did_you_mean
from ..helicopter.spec import FlightSpec
from ..master.interrupt import catching_sigint
from .flying import centre_of, fly_candidates, merged, sample_plants, variables_of
from .design import GAINS, OWNER, RATIO, SEPARATION, design_of, parse_bounds, range_text
from .journal import TuneJournal
from .report import written
from .requirements import DEFAULT_OBJECTIVE, INFEASIBLE, objective_of, requirement_of, scored
from .search import OPTIMIZERS, optimizer_of
from .verify import verified

STEADY_FIGURES = ("_steady_",)
UNREPAIRABLE = 2 * INFEASIBLE     # a point the bounds leave outside the paper's conditions


@dataclass(frozen=True)
class TuneSpec:
    """A tuning's own settings (beside the FlightSpec every run flies and the Cluster):
    ``plants`` sample plants an evaluation, drawn as montecarlo's within ``spread`` of our
    plant's coefficients and/or uniformly within ``vary`` ("C.V=LOW:HIGH"); the budget
    (``evaluations`` candidates, ``population`` a generation, the optimizer's default if
    None), the ``optimizer`` and ``seed``; the design (``tune`` the gains tuned, default all
    but ``fix``; ``bounds`` "NAME=LOW:HIGH"; Lemma 1's ``ratio``, Lemma 2's
    ``separation``); the requirements each plant's run must meet and the figure whose worst
    case is minimised; ``identify`` the nominal gains first; ``verify`` fresh plants the
    result is checked on."""
    plants: int = 20
    spread: float = 0.3
    vary: tuple = ()
    evaluations: int = 200
    population: int = None
    optimizer: str = "cmaes"
    seed: int = 0
    tune: tuple = None
    fix: tuple = ()
    bounds: tuple = ()
    ratio: float = RATIO
    separation: float = SEPARATION
    require: tuple = ("verdict==ok",)
    objective: str = DEFAULT_OBJECTIVE
    identify: bool = False
    verify: int = 50

    def checked(self):
        """(requirements, ranges, bounds) read; every bad setting one UsageError."""
        for name, least in (("plants", 1), ("evaluations", 1), ("verify", 0)):
            if not getattr(self, name) >= least:
                raise UsageError(f"--{name} must be at least {least}, got {getattr(self, name)}")
        if self.population is not None and self.population < 2:
            raise UsageError(f"--population must be at least 2, got {self.population}")
        if not 0 <= self.spread < 1:
            raise UsageError(f"--spread must be in [0, 1), got {self.spread:g}")
        if self.optimizer not in OPTIMIZERS:
            raise UsageError(f"--optimizer {self.optimizer}: unknown; known: "
                             f"{', '.join(OPTIMIZERS)}{did_you_mean(self.optimizer, OPTIMIZERS)}")
        objective_of(self.objective)
        return [requirement_of(t) for t in self.require], parse_vary(self.vary), \
            parse_bounds(self.bounds)


def parse_vary(texts):
    """--vary C.V=LOW:HIGH texts -> {(component, variable): (low, high)}."""
    out = {}
    for text in texts or ():
        key, low, high = range_text(text, "--vary", "COMPONENT.VARIABLE=LOW:HIGH",
                                    "plant.a1_e=0.08:0.11", dotted=True)
        component, _, variable = key.partition(".")
        if not low <= high:
            raise UsageError(f"--vary {text}: the bounds are inverted")
        out[component, variable] = (low, high)
    return out


def start_gains(runs, fmus):
    """The controllers' gains the runs fly: set by the spec, else the FMUs' start values;
    a controller without one of them is one UsageError (name the gains it has)."""
    starts, variables = {}, {}
    for name in GAINS:
        component = OWNER[name]
        given = runs.setup.parameters.get(component, {})
        if name in given:
            starts[name] = float(given[name])
            continue
        if component not in variables:
            variables[component] = variables_of(fmus[component], component)
        var = variables[component].get(name)
        if var is None or var.start is None:
            starts[name] = None
        else:
            starts[name] = float(var.start)
    return starts


def _check_sampled(ranges, tuning, fmus):
    wanted = {(c, v) for c, v in ranges}
    if tuning.spread:
        wanted |= {("plant", n) for n in COEFFICIENTS}
    for component, variable in sorted(wanted):
        if component not in fmus:
            raise UsageError(f"--vary {component}.{variable}: the system has no component "
                             f"'{component}'{did_you_mean(component, fmus)}")
        names = variables_of(fmus[component], component)
        if variable not in names:
            where = f"{component} ({Path(fmus[component]).name}) has no parameter '{variable}'"
            if (component, variable) in ranges:
                raise UsageError(f"--vary {component}.{variable}: {where}"
                                 f"{did_you_mean(variable, names)}")
            raise UsageError(f"{where}: --spread draws our plant's coefficients; for another "
                             f"plant give --spread 0 and --vary ranges of its own parameters")


@dataclass
class Candidate:
    generation: int
    index: int
    point: list
    gains: dict
    score: float
    objective: float
    feasible: bool
    reason: str
    worst: dict


class Search:
    """One tuning's state: what it flies (runs, fmus, plants, the gains set beside the
    design's), how it scores, its optimizer, journal and candidates so far."""

    def __init__(self, design, runs, fmus, plants, nominal, objective, requirements):
        self.design, self.runs, self.fmus, self.plants = design, runs, fmus, plants
        self.nominal, self.objective, self.requirements = nominal, objective, requirements
        self.candidates = []

    def values_of(self, gains):
        return merged(self.design.parameters(gains), self.nominal)

    def evaluate(self, client, generation, points, interrupted):
        """The candidates of ``points`` (None: not repairable), flown and scored."""
        flyable = [p for p in points if p is not None]
        gains = [self.design.values(p) for p in flyable]
        rows = fly_candidates(client, self.fmus, self.runs,
                              [self.values_of(g) for g in gains], self.plants, interrupted)
        if interrupted is not None and interrupted():
            return None
        out, flown = [], iter(zip(flyable, gains, rows))
        for i, point in enumerate(points):
            if point is None:
                out.append(Candidate(generation, i, None, {}, UNREPAIRABLE, None, False,
                                     "the bounds leave no point meeting the paper's "
                                     "conditions near it", {}))
                continue
            point, g, results = next(flown)
            s = scored([r[0] if r else {"status": "failed", "error": "not run"}
                        for r in results], self.objective, self.requirements,
                       self.runs.stop_time)
            out.append(Candidate(generation, i, list(map(float, point)), g, s.score,
                                 s.objective, s.feasible, s.reason, s.worst))
        return out

    def best(self):
        return min(self.candidates, key=lambda c: c.score) if self.candidates else None


def tune(out, tuning=None, spec=None, cluster=None, resume=False, progress=None):
    """Search the controllers' gains of ``spec``'s system (a FlightSpec) on ``cluster``
    with ``tuning`` (a TuneSpec); writes into ``out`` tuning.jsonl (the journal; ``resume``
    goes on with it), tuned.ssv, tuning.json, convergence.png and the verification's
    table and figure. ``progress(generation, generations, best, candidates)`` is told
    after each generation. Returns a Tuned (report)."""
    from ..campaigns.cluster import dask_client
    tuning, spec, cluster = tuning or TuneSpec(), spec or FlightSpec(), cluster or Cluster()
    requirements, ranges, bounds = tuning.checked()
    began = time.perf_counter()
    identified = None
    if tuning.identify:
        from .identify import identify
        identified = identify(spec)
    runs, fmus = prepared(spec, cluster)
    _steady_window(tuning, requirements, runs.stop_time)
    design = design_of(start_gains(runs, fmus), tuning.tune, tuning.fix, bounds,
                       tuning.ratio, tuning.separation)
    _check_sampled(ranges, tuning, fmus)
    nominal = identified.parameters() if identified else {}
    plants = sample_plants(tuning, ranges, 0, tuning.plants, centre_of(runs))
    out = Path(out)
    manifest = {"kind": "tune", "tuning": asdict(tuning), **manifest_of(spec, cluster),
                "nominal": nominal}
    journal = TuneJournal(out / "tuning.jsonl", manifest, resume)
    search = Search(design, runs, fmus, plants, nominal, tuning.objective, requirements)
    optimizer = optimizer_of(tuning.optimizer, design.start(), tuning.seed, tuning.population)
    generations = 1 + math.ceil((tuning.evaluations - 1) / optimizer.population)
    stopped, replayed = False, 0
    with catching_sigint() as interrupted, \
            dask_client(cluster.workers, cluster.scheduler, cluster.tls) as client:
        for g in range(generations):
            asked = [design.start()] if g == 0 else optimizer.ask()
            points = asked if g == 0 else [design.repaired(x) for x in asked]
            if g < len(journal.generations):
                found = _replayed(journal.generations[g], points, g)
                replayed += 1
            else:
                found = search.evaluate(client, g, points, interrupted)
                if found is None:
                    stopped = interrupted.name
                    break
                journal.add({"generation": g, "candidates": [c.__dict__ for c in found]})
            search.candidates.extend(found)
            if g:
                optimizer.tell([p if p is not None else x for p, x in zip(points, asked)],
                               [c.score for c in found])
            if progress is not None:
                progress(g + 1, generations, search.best(), len(search.candidates))
        verification = None
        best = search.best()
        if not stopped and best.feasible and tuning.verify:
            verification = verified(client, search, tuning, ranges, best, out)
    journal.close()
    return written(out, search, tuning, identified, verification, stopped,
                   time.perf_counter() - began, resumed=replayed)


def _replayed(record, points, g):
    """A journaled generation's candidates, after checking the optimizer asked the same
    points again (else the journal is not this search's)."""
    kept = [Candidate(**c) for c in record["candidates"]]
    for c, point in zip(kept, points):
        same = (c.point is None) == (point is None) and (
            point is None or np.allclose(c.point, point, rtol=0, atol=1e-12))
        if not same or len(kept) != len(points):
            raise UsageError(f"--resume: generation {g} of the journal is not what this "
                             f"search asks (another version of the optimizer?); start anew")
    return kept


def _steady_window(tuning, requirements, stop_time):
    from ..analysis.tracking import STEADY_START_S
    figures = [tuning.objective] + [r.figure for r in requirements]
    steady = [f for f in figures if "_steady_" in f]
    if steady and stop_time <= STEADY_START_S:
        raise UsageError(f"{steady[0]}: a steady figure, which a run of {stop_time:g} s "
                         f"cannot have (the steady window starts at {STEADY_START_S:g} s); "
                         f"fly longer (--stop-time) or choose another figure")
