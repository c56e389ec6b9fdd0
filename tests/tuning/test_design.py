"""The tuning's parts that fly nothing: the design and the paper's conditions (Remark 5,
Lemmas 1-2), the requirements and scores, the optimizers' replay, the journal."""
import json

import numpy as np
import pytest

from heli_cosim.campaigns.worker import default_of
from heli_cosim.errors import UsageError
from heli_cosim.tuning.design import GAINS, OWNER, design_of, parse_bounds
from heli_cosim.tuning.journal import TuneJournal
from heli_cosim.tuning.requirements import INFEASIBLE, requirement_of, scored
from heli_cosim.tuning.search import CmaEs, Tpe, optimizer_of

PAPER = {name: default_of(OWNER[name], name) for name in GAINS}


def test_the_paper_gains_meet_the_conditions_and_are_the_unit_centre():
    design = design_of(PAPER)
    assert np.allclose(design.start(), 0.5)
    assert design.values(design.start()) == pytest.approx(PAPER)
    assert design.violations(PAPER) == []


@pytest.mark.parametrize("change, words", [
    ({"f_e": 20.0}, "Lemma 1: f_e = 20 < r g_e"),
    ({"g_t": 0.3}, "Lemma 1: f_t = 1 < r g_t"),
    ({"g_p": 4.0, "f_p": 25.0}, "Lemma 2: min(f_p, g_p) = 4 < s max(f_t, g_t)"),
    ({"k_t1": -0.1}, "Remark 5: the nominal travel loop is not Hurwitz"),
])
def test_each_condition_broken_is_named(change, words):
    broken = design_of(PAPER).violations({**PAPER, **change})
    assert any(words in b for b in broken), broken


def test_every_point_is_repaired_into_the_conditions_within_the_bounds():
    design = design_of(PAPER)
    rng = np.random.default_rng(3)
    moved = 0
    for _ in range(300):
        x = rng.uniform(0, 1, len(GAINS))
        fixed = design.repaired(x)
        assert fixed is not None
        assert np.all((0 <= fixed) & (fixed <= 1))
        assert design.violations(design.values(fixed)) == []
        moved += not np.allclose(fixed, x)
        if not design.violations(design.values(x)):
            assert np.allclose(fixed, x)           # a point that meets them stays
    assert moved > 100                             # (most random points break one)


def test_a_fixed_gain_bounds_the_others_through_the_conditions():
    design = design_of(PAPER, tune=["f_t", "g_t"])        # pitch's f_p, g_p fixed at 25, 5
    x = design.repaired(np.ones(2))                       # as fast as the bounds allow
    gains = design.values(x)
    assert gains["f_t"] <= 5 / 5 * (1 + 1e-9)             # Lemma 2: 5 >= 5 max(f_t, g_t)
    assert gains["f_t"] >= 5 * gains["g_t"] * (1 - 1e-9)  # Lemma 1


@pytest.mark.parametrize("kwargs, words", [
    ({"tune": ["k_x1"]}, "design variable 'k_x1': the controllers have no such gain"),
    ({"bounds": {"k_t1": (5.0, 1.0)}}, "needs 0 < low < high"),
    ({"bounds": {"k_t1": (0.6, 5.0)}}, "start value 0.496 outside its bounds"),
    ({"ratio": 6.0}, "the start point breaks the paper's conditions: Lemma 1"),
    ({"fix": GAINS}, "no design variable left"),
])
def test_a_bad_design_is_one_line_naming_it(kwargs, words):
    with pytest.raises(UsageError, match=words.replace("(", r"\(").replace(")", r"\)")):
        design_of(PAPER, **kwargs)


def test_bounds_texts():
    assert parse_bounds(["k_t1=0.1:5"]) == {"k_t1": (0.1, 5.0)}
    with pytest.raises(UsageError, match="NAME=LOW:HIGH"):
        parse_bounds(["k_t1=0.1"])


def test_requirements_read_and_score():
    need = [requirement_of("travel_steady_max_deg<=0.1"), requirement_of("verdict==ok")]
    good = {"status": "completed", "verdict": "ok", "travel_steady_max_deg": 0.05}
    worse = dict(good, travel_steady_max_deg=0.08)
    s = scored([good, worse], "travel_steady_max_deg", need)
    assert s.feasible and s.score == 0.08 and s.objective == 0.08
    missed = scored([good, dict(good, travel_steady_max_deg=0.2, verdict="degraded")],
                    "travel_steady_max_deg", need)
    assert not missed.feasible and missed.score > INFEASIBLE
    assert "travel_steady_max_deg<=0.1 missed on 1 of 2 plants (worst 0.2)" in missed.reason
    assert "verdict==ok missed on 1 of 2 plants (worst degraded)" in missed.reason
    failed = scored([good, {"status": "failed", "error": "plant: fmi2DoStep failed"}],
                    "travel_steady_max_deg", need)
    assert not failed.feasible and failed.score > missed.score
    assert "1 of 2 runs failed: plant: fmi2DoStep failed" in failed.reason
    for text in ("travel_stedy_max_deg<=1", "travel_peak_deg<1", "verdict==great"):
        with pytest.raises(UsageError, match="--require"):
            requirement_of(text)


def test_cma_es_asks_again_what_it_asked_with_the_same_seed_and_scores():
    def generations(seed):
        opt, asked = CmaEs(np.full(4, 0.5), seed), []
        for _ in range(3):
            points = opt.ask()
            np.random.seed(99)                 # someone else's use of numpy's global state
            asked.append(np.array(points))
            opt.tell(points, [float(np.sum((p - 0.3) ** 2)) for p in points])
        return asked
    a, b = generations(5), generations(5)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(generations(6)[0], a[0])


def test_the_journal_keeps_whole_generations_and_refuses_other_settings(tmp_path):
    path = tmp_path / "tuning.jsonl"
    journal = TuneJournal(path, {"seed": 1}, resume=False)
    journal.add({"generation": 0, "candidates": [{"score": float("nan")}]})
    journal.close()
    with open(path, "a") as f:
        f.write('{"generation": 1, "cand')              # torn by a kill
    again = TuneJournal(path, {"seed": 1}, resume=True)
    assert again.generations == [{"generation": 0, "candidates": [{"score": None}]}]
    again.close()
    assert all(json.loads(line) for line in path.read_text().splitlines())
    with pytest.raises(UsageError, match="a tuning of other settings .differs in seed"):
        TuneJournal(path, {"seed": 2}, resume=True)


def test_tpe_asks_again_what_it_asked_with_the_same_seed_and_scores():
    def generations(seed):
        opt, asked = Tpe(np.full(3, 0.5), seed, population=4), []
        for _ in range(4):
            points = opt.ask()
            asked.append(np.array(points))
            opt.tell(points, [float(np.sum((p - 0.3) ** 2)) for p in points])
        return asked
    a, b = generations(2), generations(2)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert np.allclose(a[0][0], 0.5)                     # the start is its first trial


def test_an_unknown_optimizer_is_one_line():
    with pytest.raises(UsageError, match="--optimizer cmaa: unknown; known: cmaes, tpe; "
                                         "did you mean 'cmaes'"):
        optimizer_of("cmaa", np.full(2, 0.5), 0)
