"""The report page's size and load time in headless chromium (docs/measured.md), and the
same plots drawn by Plotly for comparison:

    python benchmarks/bench_report.py [--stop-times 200,3600] [--plotly PATH/plotly.min.js]

For each stop time a native square run is flown, its report written and opened --repeat times
in Debian's chromium (Playwright): the wall time from navigation to the page's ready
(every plot drawn), the main thread's busy time (Chrome's TaskDuration), and the time
of one zoom (every plot's data reduced again and redrawn). With --plotly (npm pack
plotly.js-dist-min), a page holding the same data blob draws the paper's five plots with
Plotly (scatter, every point: it has no reduction of its own) and is timed the same way.
"""
import argparse
import json
import os
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
PLOTLY_SCRIPT = """
(async function () {
  const M = JSON.parse(document.getElementById("model").textContent), r = M.runs[0];
  const text = document.getElementById("blob-" + r.blob).textContent, bin = atob(text);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
  const planes = new Uint8Array(await new Response(stream).arrayBuffer()), cols = {};
  let offset = 0; const rows = r.rows;
  for (const [name, kind] of r.layout) {
    const size = kind === "f8" ? 8 : 4, b8 = new Uint8Array(rows * size);
    for (let b = 0; b < size; b++) for (let i = 0; i < rows; i++) b8[i * size + b] = planes[offset + b * rows + i];
    cols[name] = size === 8 ? new Float64Array(b8.buffer) : new Float32Array(b8.buffer);
    offset += rows * size;
  }
  const DEG = 180 / Math.PI, t = cols.time, deg = y => Array.from(y, v => v * DEG);
  const plots = [["plant.elevation_true", "reference.elevation_ref"], ["plant.travel_true", "reference.travel_ref"],
                 ["plant.pitch_true", "position_ctrl.pitch_ref"]];
  const div = () => { const d = document.createElement("div"); document.body.append(d); return d; };
  for (const [a, ref] of plots)
    await Plotly.newPlot(div(), [{x: t, y: deg(cols[ref]), name: "reference", line: {dash: "dash"}},
                                 {x: t, y: deg(cols[a]), name: a}], {height: 260, width: 1100});
  for (const [a, ref] of plots.slice(0, 2))
    await Plotly.newPlot(div(), [{x: t, y: Array.from(cols[a], (v, i) => (v - cols[ref][i]) * DEG), name: a + " error"}],
                         {height: 260, width: 1100});
  window.heliReport = {ready: true, errors: []};
})();
"""


def fly(stop, folder):
    import heli_cosim
    from heli_cosim.report.write import report
    heli_cosim.simulate("square", native=True, stop_time=float(stop), output_dir=str(folder))
    return report([folder])


def plotly_page(ours, plotly, out):
    text = ours.read_text()
    data = "\n".join(re.findall(r'<script type="application/(?:json|octet-stream)".*?</script>',
                                text, re.S))
    out.write_text(f"<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>{data}"
                   f"<script>{Path(plotly).read_text()}</script><script>{PLOTLY_SCRIPT}"
                   f"</script></body></html>")
    return out


def timed(browser, path, zoom):
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    cdp = page.context.new_cdp_session(page)
    cdp.send("Performance.enable")
    began = time.perf_counter()
    page.goto(path.resolve().as_uri())
    page.wait_for_function("window.heliReport && window.heliReport.ready", timeout=300_000)
    page.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    wall = time.perf_counter() - began
    metrics = {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}
    zoomed = None
    if zoom:
        zoomed = page.evaluate("""() => new Promise(done => {
            const t0 = performance.now(), v = heliReport.view();
            heliReport.setView(v[0] + (v[1] - v[0]) * 0.3, v[0] + (v[1] - v[0]) * 0.6);
            requestAnimationFrame(() => requestAnimationFrame(() => done(performance.now() - t0))); })""")
    errors = page.evaluate("window.heliReport.errors")
    page.close()
    return wall, metrics["TaskDuration"], zoomed, errors


def main(argv=None):
    a = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    a.add_argument("--stop-times", default="200,3600")
    a.add_argument("--plotly", help="plotly.min.js (npm pack plotly.js-dist-min)")
    a.add_argument("--repeat", type=int, default=5)
    args = a.parse_args(argv)
    from playwright.sync_api import sync_playwright
    results = []
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        empty = Path(tmp) / "empty.html"          # what the browser and machine take anyway
        empty.write_text("<script>window.heliReport = {ready: true, errors: []}</script>")
        runs = [timed(browser, empty, False) for _ in range(args.repeat)]
        print(json.dumps({"library": "(an empty page)", "open_s": statistics.median(r[0] for r in runs),
                          "busy_s": statistics.median(r[1] for r in runs)}), flush=True)
        for stop in args.stop_times.split(","):
            ours = fly(stop, Path(tmp) / f"square-{stop}")
            pages = [("uPlot", ours, True)]
            if args.plotly:
                pages.append(("Plotly", plotly_page(ours, args.plotly,
                                                    Path(tmp) / f"plotly-{stop}.html"), False))
            print(f"load average {os.getloadavg()[0]:.1f}", flush=True)
            rows = json.loads(re.search(r'id="model">(.*?)</script>', ours.read_text(),
                                        re.S).group(1))["runs"][0]["rows"]
            for name, page, zoom in pages:
                runs = [timed(browser, page, zoom) for _ in range(args.repeat)]
                row = {"library": name, "rows": rows, "page_MB": page.stat().st_size / 1e6,
                       "open_s": statistics.median(r[0] for r in runs),
                       "busy_s": statistics.median(r[1] for r in runs),
                       "zoom_ms": statistics.median(r[2] for r in runs) if zoom else None,
                       "errors": runs[0][3]}
                results.append(row)
                print(json.dumps(row), flush=True)
        browser.close()
    return results


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
