"""The Python API: ``heli_cosim.simulate`` and ``heli_cosim.validate`` for scripts and
notebooks, the same runs and checks as ``heli-cosim run`` and ``heli-cosim validate``.

Both go through the code the commands use (runner, validate), so a script gets the
numbers of results.csv and the command's one-line error, raised as a HeliCosimError.
"""
import warnings

from ..helicopter import runner
from ..errors import HeliCosimError, UsageError, error_line


class Result:
    """One run: ``completed`` and ``error`` (the CLI's message of a run that failed part
    way; its rows up to the failure are kept), ``time`` and ``result["plant.travel"]``
    (numpy arrays, one entry per recorded communication point), ``columns``, ``summary``
    (summary.json's dict), ``ended`` (who ended a run before its stop time, and when) and
    ``plot()``."""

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


def spec_of(spec=None, defaults=None, **options):
    """The FlightSpec of the API's arguments: ``spec`` (a FlightSpec, a mapping of its
    keys, or the path of a spec file or of a run's summary.json) under the keywords
    given (``options``, the same keys), over the call's ``defaults``; an unknown key, a
    wrong type: HeliCosimError naming it."""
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
    given = {k: v for k, v in options.items() if v is not None or k in base}
    return FlightSpec.of({**(defaults or {}), **base, **given})


def simulate(mission=None, *, spec=None, **options):
    """Run a mission (``"hover"`` or ``"square"``, default square) through our FMUs, or the
    SSP archive ``system``, as ``heli-cosim run`` does; returns a Result. ``spec``: the
    run's spec (a FlightSpec, a dict of its keys, or a spec file's path, TOML or JSON, or
    a run's summary.json), the keywords given beside it overriding its keys. The
    keywords are the spec's keys (docs/usage.md lists them all):

    ``parameters={"plant.a1_e": 1.2}`` sets parameters or start values (--set),
    ``replace={"plant": "Other.fmu"}`` swaps a block's FMU (--replace), ``rcita=False``
    switches RCITA off, ``fmi_version=3`` flies our FMI 3.0 builds. ``real_time=1`` paces
    the run to the wall clock (10: ten times faster; the figures in
    ``summary["real_time"]``, a warning if it did not keep up), as ``--real-time``;
    ``rt_priority``, ``cpu``, ``deadline_miss`` and ``spin`` (s) are ``--rt-priority``,
    ``--cpu``, ``--deadline-miss`` and ``--spin-us`` (docs/realtime.md). ``native=True``
    flies the native C FMUs (``--native``). ``coupling="jacobi"`` passes every value from
    the previous communication point, as Ecos does, ``"jacobi-ns"`` as libcosim does
    (``--coupling``); ``ssd`` names the archive's SSD to run if not SystemStructure.ssd
    (``--ssd``). Every value set is read back after initialisation: one an FMU does not
    hold raises HeliCosimError naming it, unless ``--allow-ignored-values``'s key is true
    (a warning, and ``summary["values_set"]["ignored"]``). ``isolate=["plant"]`` (or
    "all") runs those components' FMUs in a process of their own, each call within
    ``call_timeout`` seconds (``--isolate``, ``--call-timeout``); a Windows-only FMU runs
    under wine by itself. ``component_steps={"plant": 0.001}`` gives components their own
    steps, whole multiples of ``step_size`` (``--step-size NAME=H``: multi-rate);
    ``implementations={"position_ctrl": "ScheduledExecution"}`` chooses interfaces
    (``--implementation``); ``ticks={"clocks": {"inClock2": [0, 1, 8, 9]}}`` (or
    ``{"clocks.inClock2": [...]}``) ticks triggered input clocks (``--tick``);
    ``clocked=True`` (with ``native=True, fmi_version=3``) flies the controllers as
    clocked FMUs (``--clocked``, docs/clocks.md); ``solve_together=[["s1", "s2"]]``
    integrates those model-exchange FMUs as one ODE (``--solve-together``,
    docs/model-exchange.md). ``record=["output", "plant.*", "local"]`` chooses what is
    recorded (``--record``: patterns over ``component.variable`` or a causality; default
    the outputs), the columns of the Result and of results.csv; one that selects nothing
    raises HeliCosimError. With ``output_dir`` the CLI's files are written there
    (results.csv, summary.json with the spec, responses.png); with None nothing is
    written. Every row is kept in memory. Bad input raises HeliCosimError with the CLI's
    message. Ctrl-C (no handler of ours here: the caller's) ends the run as
    KeyboardInterrupt, the instances freed, or, where it struck inside a Python FMU, as a
    Result with ``interrupted``."""
    flight = _ours(spec_of, spec, mission=mission, **options)
    return Result(_ours(runner.run, flight, warn=_warn, keep_rows=True))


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
