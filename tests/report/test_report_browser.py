"""The report's pages in a real browser (Debian's chromium, driven by Playwright): each
kind (a run, a real-time run, compare, runs overlaid, montecarlo, sweep, steps, tune)
opens with no console error and draws its plots; a zoom on one plot moves every plot's
time axis, a chosen column is drawn, the cursor reads every column, a click on a
campaign's row opens that run. Screenshots of each kind: support/browser.py."""
import subprocess
import sys
import warnings

import pytest

import heli_cosim
from heli_cosim.api.runs import Report
from heli_cosim.report.write import report
from support.browser import Opened, chromium

CAMPAIGNS = {
    "compare": ["compare", "--mission", "square", "--native"],
    "montecarlo": ["montecarlo", "--runs", "3", "--stop-time", "30", "--native", "--workers", "1"],
    "sweep": ["sweep", "--parameter", "attitude_ctrl.g_e", "--values", "1,5", "--mission",
              "hover", "--stop-time", "40", "--native", "--workers", "1"],
    "steps": ["steps", "--steps", "0.01,0.05", "--resolution", "0.04", "--stop-time", "40",
              "--native", "--workers", "1"],
    "tune": ["tune", "--evaluations", "2", "--plants", "1", "--verify", "1", "--population",
             "2", "--stop-time", "40", "--workers", "1"],
}


@pytest.fixture(scope="module")
def browser():
    with chromium() as opened:
        yield opened


@pytest.fixture(scope="module")
def pages(tmp_path_factory, browser):
    """kind -> its report page: the campaigns flown side by side, each with --report."""
    root = tmp_path_factory.mktemp("reports")
    flying = {kind: subprocess.Popen([sys.executable, "-m", "heli_cosim.cli", *args,
                                      "--report", "--out", str(root / kind)],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
              for kind, args in CAMPAIGNS.items()}
    heli_cosim.simulate("square", native=True, output_dir=str(root / "run"))
    with warnings.catch_warnings():          # (this loaded machine keeps no real time)
        warnings.simplefilter("ignore")
        heli_cosim.simulate("hover", native=True, stop_time=10.0, real_time=20.0,
                            output_dir=str(root / "realtime"))
    found = {kind: report([root / kind]) for kind in ("run", "realtime")}
    for kind, process in flying.items():
        out, err = process.communicate(timeout=600)
        assert process.returncode == 0, f"{kind}: {err}"
        assert f"report: {root / kind / 'report.html'}" in out
        found[kind] = root / kind / "report.html"
    found["overlay"] = report([root / "run", root / "compare" / "no_rcita"])
    return found


def opened(browser, pages, kind):
    page = Opened(browser, pages[kind])
    assert page.problems == [], f"{kind}: {page.problems}"
    return page


@pytest.mark.parametrize("kind", ["run", "realtime", "compare", "overlay", "montecarlo",
                                  "sweep", "steps", "tune"])
def test_each_kind_opens_without_an_error_and_draws_its_plots(kind, browser, pages, tmp_path):
    page = opened(browser, pages, kind)
    drawn = page.pixels(".plot")
    assert drawn and min(drawn) > 1000, f"{kind}: a plot with no pixels: {drawn}"
    expected = {"run": 5, "realtime": 7, "compare": 5, "overlay": 5, "sweep": 1, "steps": 1,
                "tune": 1}.get(kind, 10)
    assert len(drawn) >= expected
    page.shot(tmp_path, f"report-{kind}")
    page.close()


def _scales(page):
    return page.page.evaluate("heliReport.charts.map(c => [c.u.scales.x.min, c.u.scales.x.max])")


def test_a_zoom_on_one_plot_zooms_every_plot(browser, pages, tmp_path):
    page = opened(browser, pages, "overlay")
    before = _scales(page)
    assert before[0] == [0, 200]
    box = page.page.locator(".plot .u-over").first.bounding_box()
    y = box["y"] + box["height"] / 2
    page.page.mouse.move(box["x"] + box["width"] * 0.25, y)
    page.page.mouse.down()
    page.page.mouse.move(box["x"] + box["width"] * 0.5, y, steps=5)
    page.page.mouse.up()
    page.page.wait_for_timeout(200)
    after = _scales(page)
    low, high = after[0]
    assert 40 < low < 60 and 90 < high < 110, after[0]
    assert all(scale == after[0] for scale in after), after
    page.shot(tmp_path, "report-zoomed")
    page.page.locator(".plot .u-over").nth(3).dblclick()
    page.page.wait_for_timeout(200)
    assert all(scale == [0, 200] for scale in _scales(page))
    page.close()


def test_a_chosen_column_is_drawn_and_the_cursor_reads_every_column(browser, pages, tmp_path):
    page = opened(browser, pages, "run")
    assert page.pixels("#chosen") == []
    page.page.select_option("#columns", ["plant.travel_rate", "attitude_ctrl.Vf"])
    page.page.wait_for_timeout(200)
    drawn = page.pixels("#chosen")
    assert len(drawn) == 2 and min(drawn) > 1000
    titles = page.page.locator("#chosen .u-title").all_inner_texts()
    assert titles == ["attitude_ctrl.Vf", "plant.travel_rate"]      # (the list's order)
    box = page.page.locator("#paper .u-over").first.bounding_box()
    page.page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.page.wait_for_timeout(200)
    rows = page.page.locator("#readout-table tr").all_inner_texts()
    columns = page.page.evaluate("heliReport.model.runs[0].layout.length")
    assert len(rows) == 1 + columns - 1                   # the time's row, then each column
    t = page.page.evaluate("heliReport.readoutTime")
    assert 90 < t < 110 and f"t = {t:.6g}"[:6] in rows[0]
    page.shot(tmp_path, "report-column-and-cursor")
    page.close()


def test_a_click_on_a_campaign_row_opens_that_run_the_worst_first(browser, pages, tmp_path):
    page = opened(browser, pages, "montecarlo")
    model = page.page.evaluate("heliReport.model.campaign")
    worst = model["rows"][model["worst_first"][0]][model["columns"].index("run")]
    assert page.pixels("#run-view") == []
    page.page.locator("#runs tr.clickable").first.click()
    page.page.wait_for_timeout(200)
    assert page.page.evaluate("heliReport.opened") == worst
    drawn = page.pixels("#run-view")
    assert len(drawn) == 4 and min(drawn) > 1000      # elevation, travel, pitch, the errors
    assert f"run {worst:g}" in page.page.locator("#run-view h3").inner_text()
    titles = page.page.locator("#run-view .u-title").all_inner_texts()
    assert [t.split(":")[1].split()[0] for t in titles] == ["elevation", "travel", "pitch",
                                                            "tracking"], titles
    assert 15 < page.page.evaluate("heliReport.charts[1].u.scales.y.max") < 40   # degrees
    page.shot(tmp_path, "report-montecarlo-run")
    page.close()


def test_runs_overlaid_share_each_plot_and_a_real_time_run_shows_its_late_periods(browser,
                                                                                 pages):
    page = opened(browser, pages, "overlay")
    legends = page.page.locator("#paper .plot").first.locator(".u-series").all_inner_texts()
    assert legends == ["reference", "run: elevation", "no_rcita: elevation"]
    page.close()
    page = opened(browser, pages, "realtime")
    assert len(page.pixels("#realtime")) == 2
    late = page.page.evaluate("heliReport.model.runs[0].summary.real_time.periods_late")
    assert page.page.evaluate("heliReport.marks") == late
    page.close()


def test_the_inline_view_of_a_notebook_draws_the_page(browser, pages, tmp_path):
    notebook = tmp_path / "notebook.html"
    notebook.write_text(f"<html><body>{Report(pages['run'])._repr_html_()}</body></html>")
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.goto(notebook.as_uri())
    inner = page.frames[1]
    inner.wait_for_function("window.heliReport && window.heliReport.ready", timeout=120_000)
    assert inner.evaluate("heliReport.errors") == []
    assert inner.evaluate("heliReport.charts.length") == 5
    page.close()
