"""The live view (``run --real-time --live [PORT]``, report/live.py): its stream read with
urllib (the head, every row kept and every period's lateness, the end naming the report,
which the server then serves; the command ends promptly), its refusals, its feed's rows
the same whichever loop handed them over, and a real browser (Debian's chromium, driven
by Playwright: support/browser.py) attached to a 20 s real-time run: at least 20 updates a
second, the angles drawn as they come, the page turning into the report, which still
works once the command has ended. The run's p99.9 lateness with and without the browser
(the loop isolated where SCHED_FIFO is allowed) is printed, not asserted: this virtual
machine's host takes CPU time from an isolated loop in most 20 s runs here and moves the
p99.9 of identical runs by more than the issue's 0.1 ms (docs/measured.md, "The live
view"; benchmarks/bench_live.py measures the bound)."""
import json
import os
import queue
import re
import subprocess
import sys
import threading
import time
import urllib.request
from types import SimpleNamespace

import numpy as np
import pytest

from heli_cosim.errors import UsageError
from heli_cosim.report import live
from support.browser import PIXELS, READY, chromium
from support.cli import cli

URL = re.compile(r"heli-cosim: live view: (http://127\.0\.0\.1:\d+/)")
STOP = 20.0                      # s: the browser's run (the 20 s)
PRIORITY = 80                    # the timed runs' SCHED_FIFO priority
FLOWN = ("alone", "watched", "alone again")
# the rightmost pixel column of each plot holding the angle's colour (report.js's first,
# #1f77b4): where the curve drawn has got to
REACHED = """(selector) => Array.from(document.querySelectorAll(selector + ' canvas')).map(c => {
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let right = -1;
  for (let i = 0; i < d.length; i += 4)
    if (d[i + 3] > 128 && Math.abs(d[i] - 31) < 30 && Math.abs(d[i + 1] - 119) < 30 &&
        Math.abs(d[i + 2] - 180) < 30) right = Math.max(right, (i / 4) % c.width);
  return right; })"""


class Flying:
    """``heli-cosim run ... --live`` in a process of its own: its page's ``url`` (read
    from stderr as the run starts), ``wait()`` for (exit code, stdout, stderr)."""

    def __init__(self, out, *options):
        self.process = subprocess.Popen(
            [sys.executable, "-m", "heli_cosim.cli", "run", "--native", "--real-time",
             *map(str, options), "--live", "--out", str(out)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines, self._err = queue.Queue(), []
        threading.Thread(target=self._read, daemon=True).start()
        self.url = None
        deadline = time.monotonic() + 300              # (the native FMUs built first)
        while self.url is None and time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=1)
            except queue.Empty:
                assert self.process.poll() is None, "".join(self._err)
                continue
            found = URL.search(line)
            self.url = found and found.group(1)
        assert self.url, "".join(self._err)

    def _read(self):
        for line in self.process.stderr:
            self._err.append(line)
            self.lines.put(line)

    def wait(self, timeout=120):
        out = self.process.stdout.read()
        self.process.wait(timeout)
        time.sleep(0.1)
        return self.process.returncode, out, "".join(self._err)


def events(url, timeout=60):
    """The stream's messages as (event, data, time received), to its end."""
    got, event = [], "message"
    with urllib.request.urlopen(url + "feed", timeout=timeout) as stream:
        for raw in stream:
            line = raw.decode().rstrip("\n")
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: "):
                got.append((event, json.loads(line[6:]), time.perf_counter()))
                event = "message"
    return got


def test_the_stream_sends_every_row_kept_and_period_then_names_the_report(tmp_path):
    flying = Flying(tmp_path / "run", "--mission", "hover", "--stop-time", "3")
    got = events(flying.url)
    page = urllib.request.urlopen(flying.url).read().decode()     # (after the run: the report)
    code, out, err = flying.wait()
    assert code == 0, err
    assert f"report: {tmp_path / 'run' / 'report.html'}" in out.splitlines()
    assert out.count("report: ") == 1
    messages = [data for event, data, _ in got if event == "message"]
    head = messages[0]
    assert head["names"] == ["time", *live.PAPER]
    assert head["stop"] == 3.0 and head["step"] == 0.01 and head["factor"] == 1.0
    assert head["threshold_ms"] == pytest.approx(1.0)
    rows = [row for m in messages for row in m.get("rows", [])]
    assert [round(r[0], 6) for r in rows] == [round(i * live.FEED_S, 6) for i in range(151)]
    late = [v for m in messages for v in m.get("late", [])]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert len(late) == summary["real_time"]["steps"] == 300
    assert max(late) == pytest.approx(summary["real_time"]["lateness_ms"]["max"], abs=1e-3)
    assert got[-1][:2] == ("end", {"report": "/report.html"})
    times = [t for event, data, t in got if "rows" in data]
    rate = (len(times) - 1) / (times[-1] - times[0])
    assert rate >= 20, f"{rate:.1f} updates a second"
    assert "hover mission" in page and '"live":{' not in page      # the report's page
    assert (tmp_path / "run" / "report.html").read_text() == page.replace(
        '<link rel="icon" href="data:,">', "")            # (served with an icon of its own)


@pytest.mark.filterwarnings("ignore:real time x2 not kept")     # (a loaded machine's)
def test_simulate_serves_a_run_live_too(tmp_path, capsys):
    import heli_cosim
    began = time.perf_counter()
    result = heli_cosim.simulate("hover", native=True, stop_time=1.0, real_time=2.0,
                                 live_view=0, output_dir=str(tmp_path))
    assert time.perf_counter() - began < 30                        # (no page: no wait)
    assert result.completed and result.summary["spec"]["live_view"] == 0
    assert URL.search(capsys.readouterr().err)
    assert (tmp_path / "report.html").is_file()


def test_live_needs_real_time_and_a_port(tmp_path, capsys):
    code, _, err = cli(capsys, "run", "--mission", "hover", "--live", "--out", tmp_path)
    assert code == 2 and err.strip().splitlines()[-1] == (
        "heli-cosim: error: --live needs --real-time (it shows a paced run as it flies: a "
        "run as fast as it goes is over before a page draws it)")
    assert not (tmp_path / "results.csv").exists()
    for bad in (-1, 65536, True, 1.5):
        with pytest.raises(UsageError, match=r"^--live must be a port from 0 to 65535"):
            live.checked_port(bad)
    with live.serving(0) as taken:
        port = int(taken.url.rsplit(":", 1)[1].strip("/"))
        code, _, err = cli(capsys, "run", "--mission", "hover", "--real-time", "--live",
                           port, "--out", tmp_path)
    assert code == 2
    assert re.fullmatch(rf"heli-cosim: error: --live {port}: cannot serve on "
                        rf"127\.0\.0\.1:{port}: .*", err.strip().splitlines()[-1])


def test_a_campaign_refuses_a_live_view(tmp_path):
    import heli_cosim
    with pytest.raises(UsageError, match=r"^live_view: a campaign's runs are not served live$"):
        heli_cosim.montecarlo(runs=1, workers=1, live_view=0, output_dir=str(tmp_path))


def test_the_feed_keeps_the_same_rows_from_either_loop():
    columns = ["time", "other", *live.PAPER]
    table = np.column_stack([np.arange(0, 401) * 0.01] + [np.arange(401.0) * k
                                                          for k in range(1, 8)])
    times = SimpleNamespace(stop=4.0, step=0.01, label="x")
    pacer = SimpleNamespace(chunk_wall=0.1)
    one, blocks = live.LiveFeed(), live.LiveFeed()
    for feed in (one, blocks):
        feed.watching(pacer, times)
        feed.open(columns)
    assert pacer.chunk_wall == live.HANDOVER_S
    for row in table.tolist():
        one.record(row)
    for at in range(0, 401, 3):
        blocks.record_rows(table[at:at + 3])
    assert one.count == blocks.count == 201
    assert np.array_equal(one.rows[:one.count], blocks.rows[:blocks.count])
    assert one.names == ["time", *live.PAPER]
    assert np.array_equal(one.rows[:one.count, 1], table[::2, 2])


def _rate(stamps_ms, skip_s=1.0):
    """Updates a second over the stamps, the first ``skip_s`` left out (the page's start)."""
    stamps = [s for s in stamps_ms if s >= stamps_ms[0] + skip_s * 1e3]
    return (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1e3)


def isolation():
    """--rt-priority and --cpu for the timed runs (the loop SCHED_FIFO on the last CPU,
    the page's threads and the browser on the others), or the reason they cannot be."""
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if len(cpus) < 2:
        return None, f"{len(cpus)} CPU: the loop's cannot be kept apart from the browser's"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
    except (OSError, AttributeError) as error:
        return None, f"SCHED_FIFO is not allowed here ({error}): run as root or with " \
                     "CAP_SYS_NICE"
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return ("--rt-priority", PRIORITY, "--cpu", cpus[-1]), None


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    """The same 20 s --live run three times, isolated where the system allows it: without
    a page, with the browser's page attached (what it showed, read as it flew), without a
    page again. Returns (folder, what the page showed)."""
    folder = tmp_path_factory.mktemp("flights")
    isolated, _ = isolation()
    options = ("--mission", "square", "--stop-time", STOP, *(isolated or ()))
    shown = {}
    with chromium() as browser:
        for name in FLOWN:
            flying = Flying(folder / name, *options)
            if name == "watched":
                shown = watch(browser, flying, folder)
            code, out, err = flying.wait()
            assert code == 0, f"{name}: {err}"
    return folder, shown


def watch(browser, flying, folder):
    """The browser's page on a run as it flies, to the report it becomes."""
    page = browser.new_page(viewport={"width": 1400, "height": 1600})
    problems = []
    page.on("console", lambda m: problems.append(f"{m.text} ({m.location.get('url')})")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(str(e)))
    page.goto(flying.url)
    page.wait_for_function(READY + " && heliReport.live.updates > 0", timeout=30_000)
    drawn = []
    for _ in range(2):                       # the angles' plots, twice as the run goes on
        page.wait_for_timeout(6_000)
        drawn.append((page.evaluate(PIXELS, "#paper"), page.evaluate(REACHED, "#paper")))
    shown = page.evaluate("({stamps: heliReport.live.stamps, drawn: heliReport.live."
                          "drawn, figures: heliReport.live.figures})")
    page.wait_for_url("**/report.html", timeout=60_000)
    page.wait_for_function(READY, timeout=60_000)
    flying.process.wait(timeout=120)
    # the page is the run's report now, and works without the server (the command ended)
    shown.update(progress=drawn, problems=problems, url=page.url, base=flying.url,
                 runs=page.evaluate("heliReport.model.runs.length"),
                 report_pixels=page.evaluate(PIXELS, "#paper"))
    page.evaluate("heliReport.setView(5, 10)")
    shown["view"] = page.evaluate("heliReport.view()")
    page.screenshot(path=str(folder / "live-report.png"), full_page=True)
    page.close()
    return shown


def test_a_browser_attached_draws_the_run_as_it_flies_and_becomes_its_report(flights):
    folder, shown = flights
    assert shown["problems"] == []
    # at least 20 updates a second received, each drawn
    rate, frames = _rate(shown["stamps"]), _rate(shown["drawn"])
    print(f"\nlive view: {rate:.1f} updates/s, {frames:.1f} frames/s")
    assert rate >= 20 and frames > 0, f"{rate:.1f} updates, {frames:.1f} frames a second"
    assert shown["figures"]["periods"] > 0
    # the three angles drawn, each further along the time axis as the run went on
    (pixels, reached), (later_pixels, later) = shown["progress"]
    assert len(pixels) == 3 and min(pixels + later_pixels) > 1000, shown["progress"]
    assert all(b > a > 0 for a, b in zip(reached, later)), shown["progress"]
    # the report, in the same page once the run ended
    assert shown["url"] == shown["base"] + "report.html"
    assert shown["runs"] == 1 and min(shown["report_pixels"]) > 1000
    assert shown["view"] == [5, 10]
    # the run's timing with and without the page: printed, not asserted (a timing figure,
    # which the host of this virtual machine moves by more than the 0.1 ms from
    # run to run even with the loop isolated: docs/measured.md, benchmarks/bench_live.py)
    figures = {name: json.loads((folder / name / "summary.json").read_text())["real_time"]
               for name in FLOWN}
    assert all(f["steps"] == figures["alone"]["steps"] > 0 for f in figures.values())
    print("p99.9 lateness [ms]:", {n: round(f["lateness_ms"]["p99.9"], 3)
                                   for n, f in figures.items()},
          "taken by the host [ms]:", {n: f["isolation"]["steal_ms"] for n, f in figures.items()})
