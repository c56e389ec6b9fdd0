"""The verification of a tuning: the start gains and the tuned ones, side by side, on
``verify`` fresh sample plants that the search never flew (run numbers from
flying.VERIFY_FIRST), written as verification.csv (a row a plant and gain set) and
verification.png (the objective's distribution, and the travel of the plant worst for the
tuned gains under both)."""
import csv
import math
import os

from .requirements import NUMERIC, scored
from .flying import VERIFY_FIRST, centre_of, fly_candidates, sample_plants

SETS = ("start", "tuned")


def verified(client, search, tuning, ranges, best, out):
    plants = sample_plants(tuning, ranges, VERIFY_FIRST, tuning.verify, centre_of(search.runs))
    gains = {"start": search.design.values(search.design.start()), "tuned": best.gains}
    results = fly_candidates(client, search.fmus, search.runs,
                             [search.values_of(gains[s]) for s in SETS], plants)
    report, table = {"plants": len(plants), "first_plant": VERIFY_FIRST}, []
    for name, flown in zip(SETS, results):
        rows = [r[0] if r else {"status": "failed", "error": "not run"} for r in flown]
        s = scored(rows, search.objective, search.requirements, search.runs.stop_time)
        report[name] = {"worst": s.objective, "feasible": s.feasible, "reason": s.reason,
                        "verdict_ok": sum(r.get("verdict") == "ok" for r in rows),
                        "completed": sum(r.get("status") == "completed" for r in rows),
                        "worst_figures": s.worst}
        for i, row in enumerate(rows):
            table.append({"gains": name, "plant": VERIFY_FIRST + i,
                          **{k: row.get(k, "") for k in ("status", "error", "verdict",
                                                         *NUMERIC)}})
    start, tuned = report["start"]["worst"], report["tuned"]["worst"]
    report["worst_ratio"] = tuned / start if start and tuned is not None else None
    _table(out / "verification.csv", table)
    _figure(out / "verification.png", results, search.objective, report)
    return report


def _table(path, rows):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if isinstance(v, float) and math.isnan(v) else v
                             for k, v in row.items()})


def _figure(path, results, objective, report):
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 4.2))
    values = {}
    for name, flown in zip(SETS, results):
        values[name] = [r[0].get(objective, math.nan) if r else math.nan for r in flown]
        left.plot(sorted(values[name]), "o-", ms=3, label=f"{name} gains (worst "
                  f"{_shown(report[name]['worst'])})")
    left.set_xlabel("fresh sample plants, sorted")
    left.set_ylabel(objective)
    left.legend(fontsize=8)
    tuned = [v if v == v else -math.inf for v in values["tuned"]]
    worst = max(range(len(tuned)), key=tuned.__getitem__)
    reference = None
    for name, flown in zip(SETS, results):
        r = flown[worst]
        if r and r[1] is not None:
            right.plot(r[1]["time"], r[1]["plant.travel"], label=f"{name} gains")
            reference = r[1]["time"], r[1]["reference.travel_ref"]
    if reference is not None:
        right.plot(*reference, "k--", lw=1, label="reference")
    right.set_xlabel("time [s]")
    right.set_ylabel("travel [°]")
    right.set_title(f"plant {VERIFY_FIRST + worst}, the tuned gains' worst")
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _shown(value):
    return "n/a" if value is None else f"{value:.4g}"
