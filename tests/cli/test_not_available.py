"""A figure a short run cannot have (the steady window starts at 30 s): null in the JSON
summaries, "n/a" in every terminal table, its reason said once (issue 36, item 9)."""
import json
import math
import re

from heli_cosim.analysis.tracking import NOT_AVAILABLE, STEADY_NOTE, shown
from heli_cosim.campaigns.montecarlo import PERCENTILE_KEYS, format_percentiles, percentiles
from heli_cosim.cli.main import main


def ran(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


def assert_one_spelling(text):
    """No other spelling of a missing figure ("-", nan, None), and the reason once."""
    assert not re.search(r"(^|\s)-(\s|$)", text, re.M), text
    assert not re.search(r"\b(nan|none)\b", text, re.I), text
    assert text.count(STEADY_NOTE) == 1, text


def test_shown_spells_none_and_nan_alike():
    assert shown(None, "10.4f") == shown(math.nan, "10.4f") == f"{NOT_AVAILABLE:>10s}"
    assert shown(1.25, "10.4f") == "    1.2500" and shown(None) == NOT_AVAILABLE


def test_a_short_runs_summary_says_n_a_and_why_once(capsys, tmp_path):
    out = ran(capsys, "run", "--stop-time", "5", "--out", tmp_path)
    assert "steady max n/a, steady rms n/a" in out
    assert_one_spelling(out)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["errors_deg"]["travel"]["steady_max"] is None


def test_a_short_comparison_says_n_a_and_why_once(capsys, tmp_path):
    out = ran(capsys, "compare", "--stop-time", "5", "--out", tmp_path)
    assert "travel steady_max                     n/a          n/a" in out
    assert_one_spelling(out)
    assert STEADY_NOTE in (tmp_path / "comparison.txt").read_text()


def test_a_campaign_table_without_steady_figures_says_n_a_and_why_once():
    rows = [{"status": "completed", "within_paper_envelope": True,
             **{k: (math.nan if "steady" in k else 1.0 + i) for k in PERCENTILE_KEYS}}
            for i in range(3)]
    text = format_percentiles(rows, percentiles(rows))
    assert "travel_steady_max_deg              n/a       n/a       n/a       n/a" in text
    assert "travel_peak_deg" in text and "3.0000" in text
    assert_one_spelling(text)


def test_a_short_sweep_says_why_it_has_no_slope(capsys, tmp_path):
    out = ran(capsys, "sweep", "--parameter", "attitude_ctrl.g_e", "--values", "1,2",
              "--stop-time", "2", "--workers", "1", "--out", tmp_path)
    assert "log-log slope n/a (Lemma 1 with f ∝ g: -1): fewer than two values have an " \
           "ultimate error" in out
    assert_one_spelling(out)
    text = (tmp_path / "sweep.json").read_text()
    assert "NaN" not in text and json.loads(text)["slope"] is None


def test_a_short_steps_campaign_says_n_a_and_why_once(capsys, tmp_path):
    out = ran(capsys, "steps", "--steps", "0.01,0.02", "--stop-time", "2", "--workers", "1",
              "--out", tmp_path)
    assert_one_spelling(out)
    assert NOT_AVAILABLE in out
