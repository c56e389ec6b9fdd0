"""``heli_cosim.tune``: the search of ``heli-cosim tune`` for scripts and notebooks, through
the same call (heli_cosim.tuning.tune) with the same TuneSpec, spec of the run and Cluster,
its result's report (tuning.json's dict), best gains and parameter set."""
from dataclasses import fields, replace

from ..campaigns.flight import Cluster
from ..campaigns.isolation import DEFAULT_RUN_TIMEOUT
from ..tuning.tune import TuneSpec
from .campaigns import _campaign_spec, _folder, _ours, _resumed


class TuneResult:
    """``best``: the best gains {name: value} (None if none met the requirements);
    ``report``: tuning.json's dict (every candidate, the verification); ``tuned_ssv``:
    tuned.ssv's path (in output_dir; None without one); ``text``: what the command
    prints."""

    def __init__(self, done, output_dir):
        self.report, self.text, self.output_dir = done.report, done.text, output_dir
        feasible = done.best is not None and done.best.feasible
        self.best = dict(done.best.gains) if feasible else None
        self.tuned_ssv = done.tuned_ssv if output_dir is not None else None


def tune(mission=None, *, workers=None, scheduler=None, run_timeout=DEFAULT_RUN_TIMEOUT,
         resume=False, output_dir=None, spec=None, tuning=None, **options):
    """Tune the controllers' gains as ``heli-cosim tune``: ``tuning`` a TuneSpec, or its
    keys among the keywords (plants, spread, vary, evaluations, population, optimizer,
    seed, tune, fix, bounds, ratio, separation, require, objective, identify, verify);
    the other keywords and ``spec``: what every run flies (default the square mission,
    our native FMUs);
    on ``workers`` local processes or the Dask ``scheduler``. Returns a TuneResult."""
    from ..tuning.tune import tune as tuned
    own = {f.name for f in fields(TuneSpec)}
    if spec is None:
        options.setdefault("native", True)             # (our blocks native, as the command)
    keys = {k: options.pop(k) for k in list(options) if k in own}
    with _folder(output_dir) as out:
        flight = _campaign_spec(tune, spec, "square", mission, out, options)
        settings = replace(tuning or TuneSpec(), **{k: _listed(k, v) for k, v in keys.items()})
        done = _ours(tuned, out, settings, flight, Cluster(workers, scheduler, run_timeout),
                     _resumed(resume, output_dir))
    return TuneResult(done, output_dir)


def _listed(key, value):
    """A list key given as one text: names ("k_t1 k_t2") for tune and fix, one entry
    ("travel_steady_max_deg<=0.1") for vary, bounds and require."""
    if key not in ("vary", "tune", "fix", "bounds", "require") or value is None:
        return value
    if isinstance(value, str):
        return tuple(value.replace(",", " ").split()) if key in ("tune", "fix") else (value,)
    return tuple(value)
