"""A real browser for the report's tests: Debian's chromium, driven by Playwright for
Python (its own browser download never used: the system's binary is launched). Where
either is missing the tests skip naming it (system.missing: under
HELI_COSIM_REQUIRE_SYSTEM=1 a failure). Each page opened collects its console errors and
uncaught exceptions; the screenshots go to the test's folder and, where
HELI_COSIM_REPORT_SHOTS names a folder, a copy there to be looked at."""
import os
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

from support.system import missing, need_program

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
READY = "window.heliReport && window.heliReport.ready"
SHOTS = "HELI_COSIM_REPORT_SHOTS"
# the pixels of a page's plots that are not background, per canvas
PIXELS = """(selector) => Array.from(document.querySelectorAll(selector + ' canvas')).map(c => {
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let i = 3; i < d.length; i += 4) if (d[i] > 0) n++;
  return n; })"""


@contextmanager
def chromium():
    path = need_program("chromium")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("playwright is not installed (pip install playwright; its browser "
                "download is not needed)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=path, args=ARGS)
        try:
            yield browser
        finally:
            browser.close()


class Opened:
    """A report page open in the browser: ``page``, ``problems`` (console errors, page
    errors), ``seconds`` (from navigation to the page's ready)."""

    def __init__(self, browser, path, width=1400, height=900):
        self.page = browser.new_page(viewport={"width": width, "height": height})
        self.problems = []
        self.page.on("console", lambda m: self.problems.append(m.text)
                     if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.problems.append(str(e)))
        began = time.perf_counter()
        self.page.goto(Path(path).resolve().as_uri())
        self.page.wait_for_function(READY, timeout=120_000)
        self.seconds = time.perf_counter() - began
        self.problems += self.page.evaluate("window.heliReport.errors")

    def pixels(self, selector="body"):
        return self.page.evaluate(PIXELS, selector)

    def shot(self, folder, name):
        path = Path(folder) / f"{name}.png"
        self.page.screenshot(path=str(path), full_page=True)
        kept = os.environ.get(SHOTS)
        if kept:
            Path(kept).mkdir(parents=True, exist_ok=True)
            shutil.copy(path, Path(kept) / path.name)
        return path

    def close(self):
        self.page.close()
