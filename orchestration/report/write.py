"""Write the report: the folders read (folders.py), the page made (page.py), written
beside the results, atomically (a page half written is never left under its name)."""
import os
from pathlib import Path

from ..errors import UsageError
from .folders import read
from .page import page

NAME = "report.html"
OVERLAY_NAME = "overlay.html"


def default_path(folders):
    """report.html in the (first) folder; overlay.html there for several folders."""
    return Path(folders[0]) / (NAME if len(folders) == 1 else OVERLAY_NAME)


def title_of(runs, campaign):
    if campaign is not None:
        mission = campaign.summary.get("mission")
        return f"heli-cosim {campaign.kind}" + (f", {mission} mission" if mission else "")
    if len(runs) == 1:
        mission = runs[0].summary.get("mission")
        return f"heli-cosim run {runs[0].label}" + (f", {mission} mission" if mission else "")
    return "heli-cosim: " + " vs ".join(run.label for run in runs)


def report(folders, out=None):
    """Write the report of ``folders`` (a run's, a compare's, a campaign's; several runs'
    overlaid) to ``out`` (default: default_path); returns its path."""
    folders = [folders] if isinstance(folders, (str, os.PathLike)) else list(folders)
    runs, campaign = read(folders)
    return write_page(runs, campaign, out or default_path(folders))


def write_page(runs, campaign, out, title=None):
    out = Path(out)
    if out.is_dir():
        raise UsageError(f"{out}: a folder; give the report's file name (e.g. {out / NAME})")
    if not out.parent.is_dir():
        raise UsageError(f"{out}: no folder {out.parent} to write the report in")
    text = page(runs, campaign, title or title_of(runs, campaign))
    partial = out.with_name(f".{out.name}.partial")
    partial.write_text(text)
    partial.replace(out)
    return out
