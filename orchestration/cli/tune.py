"""``heli-cosim tune``: its options (and a --spec file's keys) read into the spec of every
run, a Cluster and the tuning's own TuneSpec, the search run (heli_cosim.tuning), the
result printed. Its run and cluster options are the campaigns'."""
import sys
from dataclasses import fields
from pathlib import Path

from ..tuning.design import GAINS, RATIO, SEPARATION
from ..tuning.requirements import DEFAULT_OBJECTIVE
from ..tuning.search import OPTIMIZERS
from ..tuning.tune import TuneSpec, tune
from .campaigns import CLUSTER_KEYS, _cluster_kept, _common, cluster_of
from .specs import campaign_keys, spec_of

OWN = {f.name: f.name for f in fields(TuneSpec)}
LISTS = ("vary", "tune", "fix", "bounds", "require")


def _names(text):
    return tuple(n for n in str(text).replace(",", " ").split() if n)


def tuning_of(args):
    values = {}
    for f in fields(TuneSpec):
        value = getattr(args, f.name)
        if f.name in ("tune", "fix") and isinstance(value, str):
            value = _names(value)
        elif f.name in LISTS and value is not None:
            value = tuple(value)
        values[f.name] = value
    if not values["require"]:
        values["require"] = TuneSpec.require
    return TuneSpec(**values)


@_cluster_kept
def cmd_tune(args):
    campaign_keys(args, {**OWN, **CLUSTER_KEYS})
    spec, cluster = spec_of(args, {**OWN, **CLUSTER_KEYS}), cluster_of(args)
    args.written_to = spec.output_dir                  # (--report: report.py)
    tuning = tuning_of(args)

    bar = _bar(tuning.evaluations)

    def progress(generation, total, best, candidates):
        if bar is not None:
            bar.update(candidates - bar.n)
            bar.set_postfix_str("best: none feasible" if not best.feasible else
                                f"best {tuning.objective} {best.objective:.5g}")

    try:
        done = tune(spec.output_dir, tuning, spec, cluster, args.resume, progress)
    finally:
        if bar is not None:
            bar.close()
    report = done.report
    if report["interrupted"]:
        print(f"heli-cosim: tune interrupted by {report['interrupted']} after "
              f"{len(report['candidates'])} candidates; the generations done are kept in "
              f"{Path(spec.output_dir) / 'tuning.jsonl'} (--resume goes on)", file=sys.stderr)
        import signal
        return 128 + signal.Signals[report["interrupted"]]
    print(done.text)
    if done.tuned_ssv is None:
        print("heli-cosim: no candidate met the requirements (the nearest: "
              f"{report['best']['reason']})", file=sys.stderr)
        return 1
    return 0


def _bar(total):
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc="tune", unit="candidate")


def add_parser(sub, add_run_options, add_fmi_version):
    t = sub.add_parser("tune", help="the controllers' gains searched for the system over its "
                       "uncertainty, on Dask (docs/tuning.md)")
    d = TuneSpec()
    t.add_argument("--plants", type=int, default=d.plants,
                   help=f"sample plants an evaluation (default: {d.plants})")
    t.add_argument("--spread", type=float, default=d.spread, help="relative spread of our "
                   f"plant's coefficients, as montecarlo's; 0: none (default: {d.spread})")
    t.add_argument("--vary", action="append", default=[], metavar="C.V=LOW:HIGH",
                   help="a parameter of the system drawn uniformly in [LOW, HIGH] for each "
                   "sample plant; repeatable")
    t.add_argument("--evaluations", type=int, default=d.evaluations,
                   help=f"candidates flown, the start included (default: {d.evaluations})")
    t.add_argument("--population", type=int, help="candidates a generation (default: the "
                   "optimizer's, 4 + 3 ln n)")
    t.add_argument("--optimizer", choices=list(OPTIMIZERS), default=d.optimizer,
                   help=f"(default: {d.optimizer}; tpe needs optuna)")
    t.add_argument("--seed", type=int, default=d.seed, help="the plants' and the "
                   f"optimizer's seed (default: {d.seed})")
    t.add_argument("--tune", metavar="NAMES", help=f"the gains tuned (default: all of "
                   f"{' '.join(GAINS)} but --fix)")
    t.add_argument("--fix", metavar="NAMES", default=(), help="gains held at their start "
                   "values")
    t.add_argument("--bounds", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="a gain's bounds (default: its start / 10 .. x 10); repeatable")
    t.add_argument("--ratio", type=float, default=RATIO, help="Lemma 1: f >= ratio x g in "
                   f"each compensator (default: the paper's {RATIO:g})")
    t.add_argument("--separation", type=float, default=SEPARATION, help="Lemma 2: "
                   "min(f_p, g_p) >= separation x max(f_t, g_t) (default: the paper's "
                   f"{SEPARATION:g})")
    t.add_argument("--require", action="append", default=[], metavar="FIGURE<=VALUE",
                   help="what each sample plant's run must meet, e.g. "
                   "travel_steady_max_deg<=0.1, saturation_time_s<=1, verdict==ok; "
                   "repeatable (default: verdict==ok)")
    t.add_argument("--objective", default=DEFAULT_OBJECTIVE, metavar="FIGURE",
                   help=f"the figure whose worst case is minimised (default: {DEFAULT_OBJECTIVE})")
    t.add_argument("--identify", action="store_true", help="estimate the plant's nominal "
                   "gains bN first and set them in the controllers (docs/tuning.md)")
    t.add_argument("--verify", type=int, default=d.verify, help="fresh sample plants the "
                   f"result is checked on, start and tuned gains side by side (default: "
                   f"{d.verify}; 0: none)")
    _common(t, add_run_options, add_fmi_version)
    t.add_argument("--python", dest="native", action="store_false",
                   help="fly our Python FMUs instead of the native ones (tune's default: "
                   "native, about 15x faster)")
    t.set_defaults(run=cmd_tune, mission="square", native=True)
