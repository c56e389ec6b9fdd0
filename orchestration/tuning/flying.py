"""The runs of a tuning: its sample plants (drawn as montecarlo's, by run number) and a
set of candidates flown on each, as one campaign's runs on the cluster (run_cases)."""
import numpy as np

from ..campaigns.montecarlo import COEFFICIENTS, draw
from ..campaigns.worker import Case

VERIFY_FIRST = 1_000_000      # the verification's plants: run numbers the search never has


def sample_plants(tuning, ranges, first, count, centre=None):
    """The values of sample plants ``first`` .. ``first + count - 1``: {component: {V: x}}.
    Plant i depends only on (seed, i): the search's are 0.., the verification's
    VERIFY_FIRST.., never the same. ``spread`` draws as montecarlo's, around ``centre``
    (the plant's values the run sets, e.g. a plant 2x off) where it has the coefficient.
    Without ``spread`` or ``ranges`` there is one plant, the system as it is."""
    from ..campaigns.worker import default_of
    if not (tuning.spread or ranges):
        count = min(count, 1)                  # no uncertainty: one plant, the nominal one
    plants = []
    for i in range(first, first + count):
        values = {}
        if tuning.spread:
            drawn = draw(tuning.seed, i, tuning.spread)
            for name, value in (centre or {}).items():
                if name in COEFFICIENTS:
                    drawn[name] *= float(value) / default_of("plant", name)
            values["plant"] = drawn
        rng = np.random.default_rng([int(tuning.seed), int(i), 1])
        for (component, variable), (low, high) in sorted(ranges.items()):
            values.setdefault(component, {})[variable] = float(rng.uniform(low, high))
        plants.append(values)
    return plants


def centre_of(runs):
    return dict(runs.setup.parameters.get("plant", {}))


def variables_of(path, component):
    """The variables of ``component``'s FMU, by name (its description read once per content:
    fmi.model_description)."""
    from ..fmi.model_description import load_model_description
    return {v.name: v for v in load_model_description(path, component).modelVariables}


def merged(*sets):
    out = {}
    for values in sets:
        for component, more in values.items():
            out.setdefault(component, {}).update(more)
    return out


def fly_candidates(client, fmus, runs, candidates, plants, interrupted=None):
    """rows[c][p]: the run of candidate ``c`` ({component: values}) on plant ``p``; all
    of them one task list on the cluster (run_cases)."""
    from ..campaigns.cluster import run_cases
    cases = [Case(c * len(plants) + p, merged(plant, values))
             for c, values in enumerate(candidates) for p, plant in enumerate(plants)]
    found = {}
    run_cases(client, cases, fmus, runs, progress=False, interrupted=interrupted,
              on_result=lambda result: found.__setitem__(result[0]["run"], result))
    return [[found.get(c * len(plants) + p) for p in range(len(plants))]
            for c in range(len(candidates))]


