"""The Python API: ``heli_cosim.simulate`` and ``heli_cosim.validate`` for scripts and
notebooks, the same runs and checks as ``heli-cosim run`` and ``heli-cosim validate``.

Both go through the code the commands use (runner, validate), so a script gets the
numbers of results.csv and the command's one-line error, raised as a HeliCosimError.
"""
import warnings
from pathlib import Path

from ..helicopter import runner
from ..errors import HeliCosimError, UsageError, error_line


class Result:
    """One run: ``completed`` and ``error`` (the CLI's message of a run that failed part
    way; its rows up to the failure are kept), ``time`` and ``result["plant.travel"]``
    (numpy arrays, one entry per recorded communication point), ``columns``, ``summary``
    (summary.json's dict), ``ended`` (who ended a run before its stop time, and when) and
    ``plot()`` and ``report()``."""

    def __init__(self, done):
        self._run = done
        self.completed = done.result.completed
        self.error = done.result.error
        self.interrupted = done.result.interrupted     # Ctrl-C, not a failure
        # an FMU ended the (completed) run: summary.json's ended_by_fmu, else None
        self.ended = done.report.get("ended_by_fmu")
        self.summary = done.report
        self._arrays = done.rows.arrays()
        self.columns = list(self._arrays)
        self.output_dir = done.out_dir

    @property
    def time(self):
        return self._arrays["time"]

    def __getitem__(self, column):
        try:
            return self._arrays[column]
        except KeyError:
            raise UsageError(f"no column '{column}'; the run has "
                             f"{', '.join(self.columns)}") from None

    def __contains__(self, column):
        return column in self._arrays

    def __repr__(self):
        state = "completed" if self.completed else f"failed: {self.error}"
        return (f"<heli_cosim.Result {self._run.label}: {len(self.time)} rows, "
                f"{len(self.columns)} columns, {state}>")

    def plot(self):
        """The CLI's responses.png as a matplotlib Figure (the three angles against their
        references), drawn from the same decimated series."""
        if not self._run.data:
            raise UsageError("nothing to plot: the system lacks the paper's loop columns "
                             "or recorded no row")
        from ..analysis.figures import responses_figure
        return responses_figure(self._run.data, self._run.label)

    def report(self, path=None):
        """The run's report (``heli-cosim report``): one self-contained HTML page, written
        to ``path``, by default report.html in the run's output folder (a run without one,
        ``output_dir=None``, needs ``path``). Returns a Report: its ``path``, shown inline
        in Jupyter."""
        from ..report.folders import Run
        from ..report.write import NAME, report, write_page
        if path is None and self.output_dir is None:
            raise UsageError("report(): the run wrote no output folder (output_dir=None): "
                             "give the page's path, report('run.html')")
        if self.output_dir is not None and (Path(self.output_dir) / "summary.json").is_file():
            written = report([self.output_dir], path)
        else:
            run = Run(self._run.label, self.summary, self._arrays)
            written = write_page([run], None, path or Path(self.output_dir) / NAME)
        return Report(written)


class Report:
    """A report page written: ``path``; in Jupyter the page itself, inline (an iframe
    holding it, so that its script and style stay its own)."""

    def __init__(self, path):
        self.path = Path(path)

    def __repr__(self):
        return f"<heli_cosim report {self.path}>"

    def __fspath__(self):
        return str(self.path)

    def _repr_html_(self):
        import html
        page = html.escape(self.path.read_text(), quote=True)
        return (f'<iframe srcdoc="{page}" style="width: 100%; height: 900px; border: 1px '
                f'solid #ccc" sandbox="allow-scripts"></iframe>')


def spec_of(spec=None, defaults=None, **options):
    """The FlightSpec of the API's arguments: ``spec`` (a FlightSpec, a mapping of its
    keys, or the path of a spec file or of a run's summary.json) under the keywords
    given (``options``, the same keys; one given as None keeps the spec's), over the
    call's ``defaults``; an unknown key (even given as None), a wrong type:
    HeliCosimError naming it."""
    from ..helicopter.spec import FlightSpec
    from ..running.spec import read_spec_file
    where = None
    if spec is None:
        base = {}
    elif isinstance(spec, FlightSpec):
        base = spec.as_dict()
    elif isinstance(spec, dict):
        base = dict(spec)
    else:
        where, base = read_spec_file(spec)
        FlightSpec.of(base, where=where)
    FlightSpec.of({k: v for k, v in options.items() if k not in FlightSpec.keys()})
    given = {k: v for k, v in options.items() if v is not None or k in base}
    return FlightSpec.of({**(defaults or {}), **base, **given})


def simulate(mission=None, *, spec=None, **options):
    """Run a mission (``"hover"`` or ``"square"``, default square) through our FMUs, or the
    SSP archive ``system``, as ``heli-cosim run`` does; returns a Result. ``spec``: the
    run's spec (a FlightSpec, a dict of its keys, or a spec file's path, TOML or JSON, or
    a run's summary.json), the keywords given beside it overriding its keys.

    The keywords are the spec's keys, each the command line's option in Python's
    spelling, its dashes underscores (but ``--set`` is ``parameters``, ``--out``
    ``output_dir``): docs/usage.md's table of the spec keys lists every one, what it
    takes, its default and its option, generated from the spec. For example
    ``parameters={"plant.a1_e": 1.2}`` sets a parameter or start value, ``replace={"plant":
    "Other.fmu"}`` swaps a block's FMU, ``rcita=False`` switches RCITA off. An unknown
    key, or a value of the wrong kind, raises HeliCosimError naming it (and the key
    meant).

    With ``output_dir`` the CLI's files are written there (results.csv, summary.json
    with the spec, responses.png); with None nothing is written. Every row is kept in
    memory. ``live_view`` (of a paced run): the run served live as ``--live`` serves it,
    its address on stderr. Bad input raises HeliCosimError with the CLI's message.
    Ctrl-C (no handler of ours here: the caller's) ends the run as KeyboardInterrupt, the
    instances freed, or, where it struck inside a Python FMU, as a Result with
    ``interrupted``."""
    flight = _ours(spec_of, spec, mission=mission, **options)
    from ..report.live import serving          # (live_view: the command line's --live)
    with serving(flight.live_view, tell=_tell) as view:
        done = Result(_ours(runner.run, flight, warn=_warn, keep_rows=True,
                            live=view and view.feed))
        if view:
            view.finish(flight.output_dir)
    return done


def validate(path, block):
    """Check an FMU against block ``block``'s contract and behaviour, as ``heli-cosim
    validate`` does; returns its Report: ``passed``, ``checks`` (each a status, one of ok,
    warn, FAIL, skip, and a message) and ``text()``, the command's output. An FMU that is
    not there, an unreadable one or an unknown block raises HeliCosimError."""
    from ..validation.validate import validate as checked
    return _ours(checked, path, block)


def _ours(call, *args, **kwargs):
    """call(...), with the command line's sorting of its errors: bad input (our checks'
    HeliCosimError) raised as it is, a file's error (OSError) as HeliCosimError with the
    CLI's line; any other exception is a bug of ours and reaches the caller as it is, with
    its traceback (the CLI's exit 70), never dressed as the user's mistake."""
    try:
        return call(*args, **kwargs)
    except HeliCosimError:
        raise
    except OSError as error:
        raise HeliCosimError(error_line(error)) from error


def _warn(text):
    warnings.warn(text, stacklevel=4)


def _tell(line):
    import sys
    print(f"heli-cosim: {line}", file=sys.stderr, flush=True)
