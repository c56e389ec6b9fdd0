"""``heli_cosim.compare``, ``heli_cosim.montecarlo``, ``heli_cosim.sweep`` and
``heli_cosim.steps``: the
commands' runs for scripts and notebooks, with their tables as numpy structured arrays.

Each calls the function the command calls (heli_cosim.campaigns: compare, montecarlo,
sweep, steps) with the same spec of the run and Cluster, so a script gets the numbers of the command's
files and its one-line error as a HeliCosimError. Without ``output_dir`` the files go to a
temporary folder that is removed afterwards.
"""
import contextlib
import tempfile

import numpy as np

from ..campaigns.flight import Cluster
from ..campaigns.isolation import DEFAULT_RUN_TIMEOUT
from .runs import _ours, _warn, spec_of
from ..errors import HeliCosimError
from .tables import Table, structured


class CompareResult(Table):
    """``summaries``: both runs' summary.json dicts by label ("with RCITA", "without
    RCITA"), as comparison.json; ``table``: comparison.txt's rows (``quantity``,
    ``with_rcita``, ``without_rcita``, degrees) as a structured array; ``text`` the
    table as the command prints it; ``frame()`` a DataFrame (needs pandas)."""

    def __init__(self, done, output_dir):
        super().__init__(np.array(done.rows, dtype=[("quantity", "U20"), ("with_rcita", "f8"),
                                                    ("without_rcita", "f8")]))
        self.summaries, self.text, self.output_dir = done.reports, done.text, output_dir


class CampaignResult(Table):
    """``table``: runs.csv's (or sweep.csv's) rows in run order as a structured array, one
    field per column, a failed run's figures NaN; ``summary``: campaign.json's (or
    sweep.json's) dict; ``frame()`` the table as a DataFrame (needs pandas)."""

    def __init__(self, rows, columns, summary, output_dir):
        super().__init__(structured(rows, columns))
        self.summary, self.output_dir = summary, output_dir


def compare(mission="square", *, output_dir=None, spec=None, **options):
    """Fly ``mission`` with and without RCITA, as ``heli-cosim compare``; ``spec`` and the
    keywords (the spec's keys, as ``simulate``'s: ``native``, ``fmi_version``,
    ``parameters``, ``record``, ...) the runs' spec; returns a CompareResult. A run that
    does not complete raises HeliCosimError (there is nothing to compare); its rows are in
    output_dir, if given."""
    from ..campaigns.compare import compare as compared
    with _folder(output_dir) as out:
        flight = _ours(spec_of, spec, dict(mission="square"), mission=mission,
                       output_dir=str(out), **options)
        done = _ours(compared, flight, warn=_warn)
    if done.failed:
        result, _, label = done.failed
        raise HeliCosimError(f"run '{label}' did not complete: {result.error}")
    return CompareResult(done, output_dir)


def montecarlo(mission=None, *, runs=100, spread=0.3, seed=0, workers=None, scheduler=None,
               run_timeout=DEFAULT_RUN_TIMEOUT, resume=False, output_dir=None, spec=None,
               **options):
    """The robustness campaign of ``heli-cosim montecarlo`` on Dask (``workers`` local
    processes, default one per core, or the Dask ``scheduler`` at an address; ``resume``
    goes on with the campaign ``output_dir`` holds, flying its missing runs); returns a
    CampaignResult whose table is runs.csv's. A failing run is a row with status
    "failed", as in the command. ``spec`` and the keywords (the spec's keys: ``rcita``,
    ``parameters``, ``native``, ``fmi_version``, ``coupling``, ...): what every run flies
    (default the square mission)."""
    from ..campaigns.montecarlo import montecarlo as campaign, table_columns
    with _folder(output_dir) as out:
        flight = _campaign_spec(spec, "square", mission, out, options)
        done = _ours(campaign, out, runs, spread, seed, flight,
                     Cluster(workers, scheduler, run_timeout), _resumed(resume, output_dir))
        rows = done.rows                       # (read from runs.csv, before it goes)
    return CampaignResult(rows, table_columns(rows), done.report, output_dir)


def sweep(parameter, values, *, couple=(), mission=None, workers=None, scheduler=None,
          run_timeout=DEFAULT_RUN_TIMEOUT, resume=False, output_dir=None, spec=None,
          **options):
    """The Lemma 1 sweep of ``heli-cosim sweep``: ``parameter`` (e.g.
    "attitude_ctrl.g_e") over ``values`` (numbers, or the command's "1,2,5" text),
    ``couple`` the command's "f=5g" texts; ``spec`` and the keywords: what every run
    flies (default the hover mission); returns a CampaignResult whose table is
    sweep.csv's and whose summary (sweep.json) has the fitted ``slope``."""
    from ..campaigns.montecarlo import table_columns
    from ..campaigns.sweep import sweep as swept
    couples = [couple] if isinstance(couple, str) else list(couple)
    with _folder(output_dir) as out:
        flight = _campaign_spec(spec, "hover", mission, out, options)
        done = _ours(swept, out, parameter, values, couples, flight,
                     Cluster(workers, scheduler, run_timeout), _resumed(resume, output_dir))
    return CampaignResult(done.rows, table_columns(done.rows), done.report, output_dir)


def _resumed(resume, output_dir):
    """``resume`` goes on with the campaign in output_dir, which it needs."""
    if resume and output_dir is None:
        raise HeliCosimError("resume=True goes on with the campaign in output_dir: give it")
    return bool(resume)


def _campaign_spec(spec, mission_default, mission, out, options):
    """The spec every run of a campaign flies: ``spec`` under the keywords, the mission
    ``mission_default`` unless one is given; RCITA on unless switched off."""
    return _ours(spec_of, spec, dict(mission=mission_default), mission=mission,
                 output_dir=str(out), **options)


@contextlib.contextmanager
def _folder(output_dir):
    """output_dir, or a temporary folder removed afterwards: the commands always write
    their files, and the API without output_dir leaves none."""
    if output_dir is not None:
        yield output_dir
        return
    with tempfile.TemporaryDirectory(prefix="heli_cosim_") as folder:
        yield folder


def steps(step_sizes, *, mission=None, resolution=0.001, workers=None, scheduler=None,
          run_timeout=DEFAULT_RUN_TIMEOUT, resume=False, output_dir=None, spec=None,
          **options):
    """The communication-step study of ``heli-cosim steps``: ``mission`` (default square)
    at each of ``step_sizes`` (seconds, or the command's "0.005,0.01" text), the
    stability limit bisected to ``resolution``; ``spec`` and the keywords: what every run
    flies; returns a CampaignResult whose table is steps.csv's and whose summary
    (steps.json) has ``largest_stable_step``."""
    from ..campaigns.steps import COLUMNS, steps as studied
    with _folder(output_dir) as out:
        flight = _campaign_spec(spec, "square", mission, out, options)
        done = _ours(studied, out, step_sizes, flight,
                     Cluster(workers, scheduler, run_timeout), resolution,
                     _resumed(resume, output_dir))
    return CampaignResult(done.rows, COLUMNS, done.report, output_dir)
