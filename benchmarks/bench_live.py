"""What the live view costs a paced run (docs/measured.md, "The live view"):

    python benchmarks/bench_live.py [--stop-time 20] [--repeat 3] [--options "..."]
    python benchmarks/bench_live.py --options "--rt-priority 80 --cpu 1"   # isolated

The same native square run (``run --native --real-time``, plus --options) flown in turn
without --live, with --live and no page attached, and with --live and a page open in
Debian's chromium (headless, driven by Playwright), --repeat rounds: each run's lateness
p50, p99, p99.9 and max and its periods late (summary.json), and for the page the
updates received and the frames drawn a second (from 1 s after it opened to the end).
"""
import argparse
import json
import queue
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
URL = re.compile(r"heli-cosim: live view: (http://127\.0\.0\.1:\d+/)")


def _rate(stamps, skip_ms=1000.0):
    kept = [s for s in stamps if s >= stamps[0] + skip_ms]
    return (len(kept) - 1) / ((kept[-1] - kept[0]) / 1e3) if len(kept) > 1 else 0.0


def fly(folder, stop, options, live, browser=None):
    command = [sys.executable, "-m", "heli_cosim.cli", "run", "--native", "--mission",
               "square", "--stop-time", str(stop), "--real-time", *options,
               *(["--live"] if live else []), "--out", str(folder)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True)
    lines = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in process.stderr],
                     daemon=True).start()
    page_figures = {}
    if browser is not None:
        url = None
        while url is None:
            found = URL.search(lines.get(timeout=300))
            url = found and found.group(1)
        page = browser.new_page(viewport={"width": 1400, "height": 1600})
        page.goto(url)
        page.wait_for_function("window.heliReport && heliReport.ready && heliReport.live")
        page.wait_for_function(f"heliReport.live.t > {stop - 1.5}",     # (before it reloads)
                               timeout=(stop + 60) * 1000, polling=200)
        stamps = page.evaluate("[heliReport.live.stamps, heliReport.live.drawn]")
        page_figures = {"updates_per_s": _rate(stamps[0]), "frames_per_s": _rate(stamps[1])}
        page.wait_for_url("**/report.html")
        page.close()
    process.wait(timeout=stop + 120)
    assert process.returncode == 0, process.returncode
    figures = json.loads((Path(folder) / "summary.json").read_text())["real_time"]
    return dict(figures["lateness_ms"], late=figures["periods_late"], **page_figures)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--stop-time", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--options", default="", help="more options of run, e.g. "
                        "'--spin-us 300'")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright
    import shutil
    options = args.options.split()
    found = {"no --live": [], "--live, no page": [], "--live, a page attached": []}
    with tempfile.TemporaryDirectory() as root, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=ARGS)
        for r in range(args.repeat):
            for i, name in enumerate(found):
                folder = Path(root) / f"{r}-{i}"
                found[name].append(fly(folder, args.stop_time, options, i > 0,
                                       browser if i == 2 else None))
                print(name, {k: round(v, 3) for k, v in found[name][-1].items()}, flush=True)
        browser.close()
    print(f"\n{args.stop_time:g} s native square runs, --real-time {' '.join(options)}; "
          f"medians of {args.repeat}:")
    print("| run | lateness p50 | p99 | p99.9 | max [ms] | periods late | updates/s | "
          "frames/s |")
    print("|---|---|---|---|---|---|---|---|")
    for name, runs in found.items():
        med = {k: statistics.median(run[k] for run in runs) for k in runs[0]}
        print(f"| {name} | {med['p50']:.3f} | {med['p99']:.3f} | {med['p99.9']:.3f} | "
              f"{med['max']:.3f} | {med['late']:g} | {med.get('updates_per_s', 0):.1f} | "
              f"{med.get('frames_per_s', 0):.1f} |")
        print("  p99.9 of each:", ", ".join(f"{run['p99.9']:.3f}" for run in runs))


if __name__ == "__main__":
    main()
