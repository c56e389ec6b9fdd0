"""The report as one self-contained HTML page: the model (what to show, JSON), the data
(each run's columns packed into one blob: the time as little-endian float64, then every
other column as little-endian float32, each column's bytes shuffled into planes,
deflate-compressed (zlib) and base64-encoded, each blob in a script element of its own,
decoded in the browser by atob and DecompressionStream), uPlot's script and style inlined (assets/, its version and
licence beside it) and the page's own script (assets/report.js). Nothing is fetched
from the network to open it."""
import base64
import html
import json
import zlib
from datetime import datetime, timezone
from importlib import resources

import numpy as np

from ..analysis.jsonable import jsonable
from ..version import __version__
from ..analysis.tracking import KEPT_RESPONSES
from .folders import worst_first

UPLOT_VERSION = "1.6.32"            # assets/uPlot.iife.min.js (npm: uplot), MIT


def _asset(name):
    return resources.files(__package__).joinpath("assets", name).read_text()


def packed(arrays, first_double=True):
    """(base64 text, layout) of arrays of one length: the first as float64, the rest as
    float32, little-endian, one after the other, each column's bytes shuffled (its
    values' first bytes, then their second bytes, ...: a third smaller deflated, as the
    high bytes of a smooth signal repeat), deflated."""
    parts, layout = [], []
    for i, (name, values) in enumerate(arrays.items()):
        kind = "<f8" if i == 0 and first_double else "<f4"
        column = np.ascontiguousarray(values, dtype=kind)
        parts.append(column.view(np.uint8).reshape(-1, column.itemsize).T.tobytes())
        layout.append([name, kind[1:]])
    raw = b"".join(parts)
    return base64.b64encode(zlib.compress(raw, 6)).decode("ascii"), layout


def model_and_blobs(runs, campaign, title):
    """The page's model (JSON-able) and its blobs (id -> base64 text)."""
    blobs, model_runs = {}, []
    for i, run in enumerate(runs):
        arrays = dict(run.arrays)
        rows = len(arrays.get("time", ()))
        blob, layout = packed(arrays)
        blobs[f"run{i}"] = blob
        entry = {"label": run.label, "summary": run.summary, "rows": rows,
                 "blob": f"run{i}", "layout": layout}
        if run.lateness_ms is not None:
            late_blob, _ = packed({"lateness_ms": run.lateness_ms}, first_double=False)
            blobs[f"late{i}"] = late_blob
            entry["lateness"] = {"blob": f"late{i}", "points": len(run.lateness_ms),
                                 "step_s": run.lateness_step_s}
        model_runs.append(entry)
    model = {"title": title, "version": __version__, "uplot": UPLOT_VERSION,
             "written": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
             "runs": model_runs, "campaign": None}
    if campaign is not None:
        entry = {"kind": campaign.kind, "summary": campaign.summary,
                 "columns": campaign.columns, "rows": campaign.rows,
                 "worst_first": worst_first(campaign) if "status" in campaign.columns
                 else list(range(len(campaign.rows)))}
        if campaign.trajectories:
            arrays = {"time": campaign.trajectory_time,
                      "reference": campaign.trajectory_reference}
            arrays.update({f"run {r}": t for r, t in campaign.trajectories.items()})
            if campaign.responses:
                arrays["elevation_ref"] = campaign.elevation_reference
                arrays.update({f"{angle} run {r}": y for r, angles in
                               campaign.responses.items() for angle, y in angles.items()})
            blob, layout = packed(arrays)
            blobs["trajectories"] = blob
            entry["trajectories"] = {"blob": "trajectories", "layout": layout,
                                     "rows": len(campaign.trajectory_time),
                                     "most_responses": KEPT_RESPONSES}
        model["campaign"] = entry
    return jsonable(model), blobs


def page(runs, campaign, title):
    """The HTML text of the report."""
    model, blobs = model_and_blobs(runs, campaign, title)
    data = "\n".join(f'<script type="application/octet-stream" id="blob-{name}">{text}'
                     f"</script>" for name, text in blobs.items())
    return _html(title, model, data)


def live_page(title):
    """The HTML text of a live view's page (live.py): the report's page with no run in
    it, its data coming from the server's stream (assets/live.js)."""
    model = {"title": title, "version": __version__, "uplot": UPLOT_VERSION,
             "written": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
             "runs": [], "campaign": None, "live": {"feed": "feed"}}
    return _html(title, model, f"<script>{_asset('live.js')}</script>")


def _html(title, model, data):
    model_text = json.dumps(model, separators=(",", ":")).replace("</", "<\\/")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{html.escape(title)}</title>
<!-- uPlot {UPLOT_VERSION} (https://github.com/leeoniya/uPlot), MIT licence:
{html.escape(_asset("uPlot.LICENSE"))} -->
<style>{_asset("uPlot.min.css")}</style>
<style>{_asset("report.css")}</style>
</head><body>
<div id="app"><h1>{html.escape(title)}</h1><p id="loading">Loading&hellip;</p></div>
<script type="application/json" id="model">{model_text}</script>
{data}
<script>{_asset("uPlot.iife.min.js")}</script>
<script>{_asset("report.js")}</script>
</body></html>
"""
