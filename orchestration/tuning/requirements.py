"""What a tuned loop must do, on the figures a campaign's row has (campaigns.montecarlo's
FIGURE_COLUMNS: summary.json's, flattened), and what it minimises: the requirements each
sample plant's run must meet (``figure<=bound``, ``figure>=bound``, ``verdict==ok``), the
objective the worst case of one figure over the sample plants, and a candidate's score.

A candidate is *feasible* when every run completed and met every requirement; its score
is then the objective. An infeasible one scores above every feasible score, by how far it
missed (Deb's feasibility rule as one number): INFEASIBLE plus its shortfall, a failed run
counting FAILED_RUN. The optimizers rank by score, so that order is all they see.
"""
import math
import re
from dataclasses import dataclass

from ..analysis.verdict import PAPER_ENVELOPE, SATURATION_FRACTION, STEADY_LIMIT_DEG
from ..campaigns.montecarlo import FIGURE_COLUMNS
from ..errors import UsageError, did_you_mean

NUMERIC = [c for c in FIGURE_COLUMNS if c not in ("status", "error", "verdict",
                                                    "within_paper_envelope")]
VERDICTS = ("ok", "degraded", "lost")
INFEASIBLE = 1e6
FAILED_RUN = 100.0
DEFAULT_OBJECTIVE = "travel_steady_max_deg"
_TEXT = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(<=|>=|==)\s*(\S+)\s*$")


@dataclass(frozen=True)
class Requirement:
    figure: str
    op: str
    bound: object            # a number, or the verdict's word

    def __str__(self):
        return f"{self.figure}{self.op}{self.bound:g}" if self.op != "==" else \
            f"{self.figure}=={self.bound}"

    def shortfall(self, row, duration=None):
        """How far ``row`` misses (0: met); relative to the bound where it is a number; a
        verdict missed by 1 (degraded) or 10 (lost) plus how far the run is from the
        verdict's criteria (verdict_distance), so that the search sees a slope."""
        value = row.get(self.figure)
        if self.op == "==":
            if value == self.bound:
                return 0.0
            return (10.0 if value == "lost" else 1.0) + verdict_distance(row, duration)
        if value is None or isinstance(value, str) or math.isnan(value):
            return 1.0                              # (a figure the run could not have)
        miss = value - self.bound if self.op == "<=" else self.bound - value
        return max(0.0, miss) / max(abs(self.bound), 1e-12) if miss > 0 else 0.0


def verdict_distance(row, duration=None):
    """The relative excess of a run's figures over the verdict's criteria for ``ok``
    (analysis.verdict: the paper's envelope, the steady limit, the saturation fraction of
    a run of ``duration`` seconds); 0 where they are within."""
    excess = 0.0
    for axis, (low, high) in PAPER_ENVELOPE.items():
        lo, hi = row.get(f"{axis}_min_deg"), row.get(f"{axis}_max_deg")
        if isinstance(lo, float) and lo == lo and lo < low:
            excess += (low - lo) / abs(low)
        if isinstance(hi, float) and hi == hi and hi > high:
            excess += (hi - high) / high
        steady = row.get(f"{axis}_steady_max_deg")
        if isinstance(steady, float) and steady == steady and steady > STEADY_LIMIT_DEG:
            excess += (steady - STEADY_LIMIT_DEG) / STEADY_LIMIT_DEG
    saturated = row.get("saturation_time_s")
    if duration and isinstance(saturated, float) and saturated == saturated:
        excess += max(0.0, saturated / duration - SATURATION_FRACTION) / SATURATION_FRACTION
    return excess


def requirement_of(text):
    """``figure<=bound``, ``figure>=bound`` or ``verdict==ok``: one UsageError naming a
    figure no run has, or a text that is neither."""
    match = _TEXT.match(str(text))
    if not match:
        raise UsageError(f"--require {text}: expected FIGURE<=VALUE, FIGURE>=VALUE or "
                         f"verdict==ok (e.g. travel_steady_max_deg<=0.1)")
    figure, op, bound = match.groups()
    if figure == "verdict":
        if op != "==" or bound not in VERDICTS:
            raise UsageError(f"--require {text}: the verdict is required as verdict==ok "
                             f"(or ==degraded)")
        return Requirement(figure, op, bound)
    if figure not in NUMERIC:
        raise UsageError(f"--require {text}: no run has a figure '{figure}'; the figures "
                         f"are {', '.join(NUMERIC)}{did_you_mean(figure, NUMERIC)}")
    if op == "==":
        raise UsageError(f"--require {text}: a number is required with <= or >=")
    try:
        value = float(bound)
    except ValueError:
        raise UsageError(f"--require {text}: '{bound}' is not a number") from None
    return Requirement(figure, op, value)


def objective_of(figure):
    if figure not in NUMERIC:
        raise UsageError(f"--objective {figure}: no run has such a figure; the figures are "
                         f"{', '.join(NUMERIC)}{did_you_mean(figure, NUMERIC)}")
    return figure


@dataclass(frozen=True)
class Score:
    """A candidate's outcome over its sample plants: ``score`` what the optimizer is told,
    ``objective`` the worst case of the objective figure (None if a run failed),
    ``feasible``, ``reason`` why not (the first requirement missed, or the run's error),
    ``worst``: each figure's worst case over the plants."""
    score: float
    objective: float
    feasible: bool
    reason: str
    worst: dict


WORSE_IS_LOWER = {"travel_min_deg", "elevation_min_deg"}


def scored(rows, objective, requirements, duration=None):
    """The Score of one candidate's runs (``rows``: one a sample plant, each of
    ``duration`` seconds)."""
    failed = [r for r in rows if r.get("status") != "completed"]
    worst = {}
    for figure in NUMERIC:
        values = [r[figure] for r in rows if isinstance(r.get(figure), float)
                  and not math.isnan(r[figure])]
        if values:
            worst[figure] = min(values) if figure in WORSE_IS_LOWER else max(values)
    reasons, shortfall = [], FAILED_RUN * len(failed)
    if failed:
        reasons.append(f"{len(failed)} of {len(rows)} runs failed: {failed[0].get('error')}")
    for requirement in requirements:
        misses = [requirement.shortfall(r, duration) for r in rows
                  if r.get("status") == "completed"]
        missed = [m for m in misses if m > 0]
        if missed:
            shortfall += sum(missed)
            shown = worst.get(requirement.figure, "n/a") if requirement.op != "==" else \
                next(r.get("verdict") for r in rows if requirement.shortfall(r) > 0)
            reasons.append(f"{requirement} missed on {len(missed)} of {len(rows)} plants "
                           f"(worst {shown if isinstance(shown, str) else f'{shown:.4g}'})")
    value = worst.get(objective) if not failed else None
    if value is None and not failed:
        reasons.append(f"{objective}: no run has it (a steady figure of a run that ends "
                       f"before its steady window)")
        shortfall += FAILED_RUN
    if reasons:
        return Score(INFEASIBLE + shortfall, value, False, "; ".join(reasons), worst)
    return Score(float(value), value, True, "", worst)
