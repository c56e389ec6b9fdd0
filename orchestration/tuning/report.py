"""What a tuning writes beside its journal: tuned.ssv (the best gains and any identified
nominal gains, an SSP parameter set that ``run --parameter-set`` and ``--system`` apply),
tuning.json (the settings, every candidate with its figures and why an infeasible one
failed, the best, the verification) and convergence.png."""
import json
import os
from dataclasses import asdict, dataclass

from ..analysis.jsonable import jsonable


@dataclass
class Tuned:
    """A finished (or interrupted) tuning: ``report`` tuning.json's dict, ``best`` the
    best candidate (a tune.Candidate), ``tuned_ssv`` tuned.ssv's path (None if no
    candidate met the requirements), ``text`` what the command prints."""
    report: dict
    best: object
    tuned_ssv: object
    text: str


def written(out, search, tuning, identified, verification, stopped, wall, resumed):
    best = search.best()
    design = search.design
    start = search.candidates[0] if search.candidates else None
    pset = None
    if best is not None and best.feasible:
        from ..ssp.parameter_set import write
        pset = write(out / "tuned.ssv", search.values_of(best.gains), name="tuned")
    runs = sum(len(search.plants) for c in search.candidates if c.point is not None)
    report = {
        "tuning": asdict(tuning),
        "design": {"variables": [asdict(v) for v in design.variables],
                   "fixed": dict(design.fixed), "ratio": design.ratio,
                   "separation": design.separation},
        "nominal": jsonable(asdict(identified)) if identified else None,
        "plants": search.plants,
        "start": _candidate(start),
        "best": _candidate(best),
        "improvement": (best.objective / start.objective if best and start and best.feasible
                        and start.feasible and start.objective else None),
        "candidates": [_candidate(c) for c in search.candidates],
        "verification": verification,
        "interrupted": stopped or False,
        "generations_resumed": resumed if resumed else 0,
        "runs": runs, "wall_time_s": wall,
        "runs_per_minute": 60 * runs / wall if wall else None,
        "tuned_ssv": str(pset) if pset else None,
    }
    (out / "tuning.json").write_text(json.dumps(jsonable(report), indent=2))
    _convergence(out / "convergence.png", search, tuning.objective)
    return Tuned(report, best, pset, _text(report, tuning, out))


def _candidate(c):
    if c is None:
        return None
    return {"generation": c.generation, "index": c.index, "gains": c.gains,
            "score": c.score, "objective": c.objective, "feasible": c.feasible,
            "reason": c.reason, "worst": c.worst}


def _text(report, tuning, out):
    best, start = report["best"], report["start"]
    lines = [f"{len(report['candidates'])} candidates on {len(report['plants'])} sample plants "
             f"({report['runs']} runs, {report['wall_time_s']:.1f} s), optimizer "
             f"{tuning.optimizer}, seed {tuning.seed}"]
    feasible = sum(c["feasible"] for c in report["candidates"])
    lines.append(f"  feasible: {feasible} of {len(report['candidates'])}")
    for name, c in (("start", start), ("best", best)):
        if c is None:
            continue
        what = f"worst {tuning.objective} {c['objective']:.5g}" if c["feasible"] else \
            f"infeasible: {c['reason']}"
        lines.append(f"  {name:6s} {what}")
    if report["improvement"] is not None:
        lines.append(f"  best / start: {report['improvement']:.3f}")
    if best is not None and best["feasible"] and start is not None:
        names = [v["name"] for v in report["design"]["variables"]]
        lines.append("  gains (start -> best): " + ", ".join(
            f"{n} {start['gains'][n]:.4g} -> {best['gains'][n]:.4g}" for n in names))
    v = report["verification"]
    if v:
        def worst(s):
            return "n/a" if v[s]["worst"] is None else f"{v[s]['worst']:.5g}"
        lines.append(f"  verification on {v['plants']} fresh plants: worst {tuning.objective} "
                     f"start {worst('start')}, tuned {worst('tuned')}"
                     + (f" (x{v['worst_ratio']:.3f})" if v["worst_ratio"] is not None else "")
                     + f"; verdict ok {v['tuned']['verdict_ok']}/{v['plants']}, requirements "
                       f"{'met' if v['tuned']['feasible'] else 'missed: ' + v['tuned']['reason']}")
    if report["tuned_ssv"]:
        lines.append(f"tuned gains: {report['tuned_ssv']} (run --parameter-set)")
    lines.append(f"summary: {out / 'tuning.json'}, figure: {out / 'convergence.png'}"
                 + (f", verification: {out / 'verification.png'}" if v else ""))
    return "\n".join(lines)


def _convergence(path, search, objective):
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.2))
    best, line, ok, bad = None, [], [], []
    for i, c in enumerate(search.candidates):
        if c.feasible:
            ok.append((i, c.objective))
            best = c.objective if best is None else min(best, c.objective)
        else:
            bad.append(i)
        line.append(best)
    if ok:
        ax.plot(*zip(*ok), ".", color="tab:blue", alpha=0.5, label="feasible candidates")
    ax.plot(range(len(line)), [float("nan") if b is None else b for b in line], "-",
            color="tab:red", label="best so far")
    if bad:
        top = max([v for _, v in ok], default=1.0)
        ax.plot(bad, [top * 1.05] * len(bad), "x", color="grey",
                label=f"infeasible ({len(bad)})")
    ax.set_xlabel("candidate")
    ax.set_ylabel(f"worst {objective}")
    ax.set_yscale("log" if ok and min(v for _, v in ok) > 0 else "linear")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
