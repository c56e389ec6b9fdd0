"""A run specified once: ``RunSpec``, the typed, immutable value of everything one run of
an SSP system is (the system and its set-up, the master, pacing, recording, output), with
one name per option. The command line, the Python API, the campaigns, the Dask worker
and summary.json all carry this value; a spec file (TOML or JSON) holds its keys.

Each field says its kind (``kinds``: what it accepts and how it is held), its command
line spelling and a line of help, so that a file's keys are checked, and documented
(docs/usage.md), from this one place. A layer above (the helicopter) adds its own fields
by subclassing.
"""
import dataclasses
import difflib
import json
import os
from dataclasses import dataclass, field, fields

from ..errors import UsageError
from ..master.master import COUPLINGS
from . import kinds, texts


def option(default, kind, help, cli=None, group="one", **command_line):
    """A field of a run spec: its default, its kind (kinds.Kind), its help line and its
    command line option (None: the key itself, --key-with-dashes; "": none; an option
    another field has already, as ``--step-size NAME=H``: that option's NAME=H form).

    ``group``: which runs have it, so that each command takes the options it can carry
    out: "setup" (the system's set-up, which an SSP archive written can hold too), "run"
    (every run's: the master, isolation, the output), "rows" (what results.csv holds),
    "one" (a single run's: an archive of its own, pacing, loops, integration).
    ``command_line``: how the option reads, where its kind alone does not say it:
    ``usage`` (its --help, if more than the help line), ``metavar``, ``const`` (the
    value of the option given bare), ``reads`` (its text(s) into the key's value)."""
    factory = dict(default_factory=lambda: kind.held(None, "")) \
        if isinstance(default, type(dataclasses.MISSING)) else dict(default=default)
    return field(**factory, metadata={"kind": kind, "help": help, "cli": cli,
                                      "group": group, **command_line})


HELD = dataclasses.MISSING        # the kind's own empty value (an empty table, no names)


@dataclass(frozen=True)
class RunSpec:
    """Everything one run of a system is. Build it with ``of`` (checks every key), or as
    a dataclass with values already in their held form. ``usage``: the --help of some
    options as a layer above says them (its own defaults), over the fields' own."""
    usage = {}
    # the system
    system: str = option(None, kinds.Path(), "an SSP archive (or its unpacked folder, "
                         "or a bare .ssd) to run", metavar="FILE.ssp",
                         usage="run an SSP 1.0 or 2.0 archive, an unpacked archive folder "
                         "or a bare .ssd (ours, from export-ssp, or another tool's; a "
                         "folder's sources may lie beside it, ../fmi2/X.fmu)")
    ssd: str = option(None, kinds.Text(), "the archive's SSD to run if not "
                      "SystemStructure.ssd", metavar="NAME", usage="the archive's SSD to "
                      "run, NAME.ssd or NAME, if not SystemStructure.ssd")
    stop_time: float = option(None, kinds.Number(positive=True), "seconds (default: the "
                              "archive's, else the system's own)", group="setup")
    step_size: float = option(None, kinds.Number(positive=True), "the communication step "
                              "in seconds", group="setup", metavar="H|NAME=H",
                              usage="communication step in seconds (default: the archive's); "
                              "NAME=H: that component's own step, a whole multiple of it "
                              "(multi-rate: stepped every H, its outputs held between); "
                              "repeatable")
    component_steps: dict = option(HELD, kinds.Table(kinds.Number(False, positive=True)),
                                   "COMPONENT = H: its own step (multi-rate), a whole "
                                   "multiple of step_size", cli="--step-size NAME=H",
                                   group="setup")
    ticks: dict = option(HELD, kinds.Ticks(), "ticks of triggered input clocks, "
                         "COMPONENT = {CLOCK = [T, ...]}", cli="--tick", group="setup",
                         metavar="NAME.CLOCK=T[,T...]", reads=texts.ticks,
                         usage="FMI 3.0: tick a triggered input clock at these times (s), "
                         "as an importer's own events would; repeatable")
    implementations: dict = option(HELD, kinds.Table(kinds.Text()), "COMPONENT = KIND: the "
                                   "FMU interface it runs (CoSimulation, ModelExchange, "
                                   "ScheduledExecution, any)", cli="--implementation",
                                   group="setup", metavar="NAME=KIND",
                                   reads=texts.implementations,
                                   usage="the FMU interface a component runs: CoSimulation, "
                                   "ModelExchange, ScheduledExecution or any (default: the "
                                   "system description's, else any: co-simulation where "
                                   "offered); repeatable")
    parameter_set: str = option(None, kinds.Path(), "an SSP parameter set (.ssv) whose "
                                "values are set first (parameters override them)",
                                group="setup", metavar="FILE.ssv",
                                usage="set the values of an SSP 1.0 or 2.0 parameter set "
                                "file (parameters named COMPONENT.VARIABLE) before --set's, "
                                "which override them")
    parameters: dict = option(HELD, kinds.Table(), '"COMPONENT.VARIABLE" = VALUE: a '
                              "parameter or start value", cli="--set", group="setup",
                              metavar="COMPONENT.VARIABLE=VALUE", reads=texts.parameters,
                              usage="a parameter or start value; repeatable")
    replace: dict = option(HELD, kinds.Table(kinds.Path()), "COMPONENT = PATH.fmu: "
                           "another FMU (FMI 2.0 or 3.0) for a component", group="setup",
                           metavar="COMPONENT=PATH.fmu", reads=texts.replacements,
                           usage="use another co-simulation FMU (FMI 2.0 or 3.0) for a "
                           "block; repeatable")
    solve_together: tuple = option(HELD, kinds.Groups(), "groups of model-exchange "
                                   "FMUs integrated as one ODE", metavar="NAME,NAME",
                                   reads=texts.groups,
                                   usage="model-exchange FMUs integrated as one ODE (one "
                                   "CVODE over their states, their connections solved at "
                                   "every evaluation), a block stepped at the communication "
                                   "step towards the others; repeatable (one group each)")
    # the master
    coupling: str = option("ordered", kinds.Choice(*COUPLINGS), "ordered, jacobi (as "
                           "Ecos) or jacobi-ns (as libcosim)", group="run",
                           usage="ordered: inputs in dependency order within a "
                           "communication point (default); jacobi: every input from the "
                           "previous point, as Ecos does (its clock and recording); "
                           "jacobi-ns: the same with libcosim's integer-nanosecond clock "
                           "and recording")
    loop_tolerance: float = option(1e-10, kinds.Number(False, at_least=0),
                                   "convergence tolerance of algebraic loops",
                                   usage="convergence tolerance of algebraic loops "
                                   "(default: 1e-10)")
    loop_iterations: int = option(50, kinds.Integer(False, low=1), "iteration cap of "
                                  "algebraic loops", usage="iteration cap of algebraic "
                                  "loops (default: 50)")
    isolate: tuple = option(HELD, kinds.Names(), "components (or all) whose FMUs run in "
                            "a process of their own", group="run",
                            metavar="NAME[,NAME]|all", usage="run these components' FMUs "
                            "in a process of their own: a crash, exit or hang there ends "
                            "the run as an FMU error does")
    call_timeout: float = option(None, kinds.Number(positive=True), "seconds an isolated "
                                 "FMU may take for one call (default 600)", group="run",
                                 metavar="S", usage="seconds an FMU in a process of its "
                                 "own may take for one call (default 600)")
    allow_ignored_values: bool = option(False, kinds.Flag(), "run on where an FMU does not "
                                        "hold a value set (a warning)", group="run",
                                        usage="run on where an FMU does not hold a value "
                                        "set (read back after initialisation): a warning, "
                                        "listed in the summary, instead of an error (for "
                                        "FMUs known to recompute a value)")
    # pacing
    real_time: float = option(None, kinds.Number(positive=True), "pace the run to the "
                              "wall clock, this many times faster (none: as fast as it "
                              "goes)", metavar="FACTOR", const=1.0,
                              usage="pace the run to the wall clock, FACTOR times faster "
                              "(default 1: real time; for hardware- or operator-in-the-loop "
                              "sessions)")
    rt_priority: int = option(None, kinds.Integer(low=1, high=99), "with real_time: "
                              "SCHED_FIFO priority", metavar="N", usage="with --real-time: "
                              "run the loop at SCHED_FIFO priority N (1-99; a warning where "
                              "not allowed)")
    cpu: int = option(None, kinds.Integer(low=0), "with real_time: the CPU the loop is "
                      "pinned to", metavar="N", usage="with --real-time: pin the loop to "
                      "CPU N (the CSV writer and the figure kept off it)")
    spin: float = option(None, kinds.Number(at_least=0), "with real_time: seconds spun "
                         "before each period", cli="--spin-us (microseconds)", metavar="US",
                         reads=lambda us: None if us is None else us * 1e-6,
                         usage="with --real-time: wake US microseconds before each period "
                         "and spin to its start (a late wake-up absorbed, at that much CPU "
                         "per period; default 0: sleep only)")
    deadline_miss: str = option("warn", kinds.Choice("warn", "abort"), "with real_time: "
                                "a late period warned about, or the run's end",
                                usage="with --real-time: a period that starts later than "
                                "10 %% of the period: counted and warned about (default), "
                                "or the run ends there (exit 1, its rows kept)")
    # recording and output
    record_every: int = option(1, kinds.Integer(False, low=1), "record every N-th "
                               "communication point", metavar="N",
                               usage="record every N-th communication point (default: 1)")
    record: tuple = option(HELD, kinds.Patterns(), "what results.csv holds: patterns "
                           "(none: the outputs)", group="rows", metavar="PATTERN",
                           usage="what results.csv holds (default: the outputs): "
                           "COMPONENT.VARIABLE with wildcards (plant.*, *.u_rc_*) or a "
                           "causality or variability (output, input, local, parameter, "
                           "...); repeatable; the variables selected replace the default: "
                           "add --record output to keep the outputs")
    output_dir: str = option(None, kinds.Path(), "the output folder (none: nothing "
                             "written)", cli="--out", group="run",
                             usage="output folder (needed, unless a --spec file has "
                             "output_dir)")

    @classmethod
    def keys(cls):
        return [f.name for f in fields(cls)]

    @classmethod
    def of(cls, values=None, where=None, **more):
        """The spec of ``values`` (a mapping of keys, and ``more``), every key checked:
        an unknown one, a wrong type or (from a file, ``where``) a value out of range is
        one UsageError naming the key."""
        given = dict(values or {}, **more)
        known = {f.name: f for f in fields(cls)}
        prefix = f"{where}: " if where else ""
        for key in given:
            if key not in known:
                raise unknown_key(key, known, prefix)
        held = {}
        for key, value in given.items():
            try:
                held[key] = known[key].metadata["kind"].held(value, key, where is not None)
            except UsageError as error:
                raise UsageError(f"{prefix}{error}") from None
        return cls(**held)

    def but(self, **changes):
        """This spec with some keys changed (checked as ``of`` checks them)."""
        return type(self).of({**self.as_dict(), **changes})

    def as_dict(self):
        """The spec's keys and values, as JSON and TOML hold them (summary.json)."""
        return {f.name: _plain(getattr(self, f.name)) for f in fields(self)}

    def recorded(self):
        """The spec as summary.json records it: its paths made absolute, so that the
        run can be flown again from elsewhere."""
        out = self.as_dict()
        for f in fields(self):
            kind = f.metadata["kind"]
            if isinstance(kind, kinds.Path) and out[f.name] is not None:
                out[f.name] = os.path.abspath(out[f.name])
            elif isinstance(kind, kinds.Table) and isinstance(kind.of, kinds.Path):
                out[f.name] = {k: os.path.abspath(v) for k, v in out[f.name].items()}
        return out


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def read_spec_file(path):
    """The keys of a spec file: TOML (.toml) or JSON, or a run's summary.json (the spec it
    recorded); a file that is not there or not readable is one UsageError."""
    from pathlib import Path
    path = Path(path)
    if path.is_dir() and (path / "summary.json").is_file():
        path = path / "summary.json"
    try:
        text = path.read_bytes()
    except OSError as error:
        raise UsageError(f"spec file {path}: {error.strerror or error}") from None
    try:
        if path.suffix == ".toml":
            import tomllib
            data = tomllib.loads(text.decode())
        else:
            data = json.loads(text)
    except (ValueError, UnicodeDecodeError) as error:
        raise UsageError(f"spec file {path}: not {'TOML' if path.suffix == '.toml' else 'JSON'}: "
                         f"{' '.join(str(error).split())}") from None
    if not isinstance(data, dict):
        raise UsageError(f"spec file {path}: expected a table of keys, got {type(data).__name__}")
    if "completed" in data and "steps" in data:          # a run's summary.json
        if not isinstance(data.get("spec"), dict):
            raise UsageError(f"{path}: a summary without a spec (written before heli-cosim "
                             "recorded the spec of its runs)")
        data = data["spec"]
    return path, data


def keys_table(*classes):
    """docs/usage.md's table of the spec keys (Markdown) of the spec classes given."""
    lines = ["| key | takes | default | command line | what |", "|---|---|---|---|---|"]
    for cls in classes:
        for f in fields(cls):
            if f.name not in cls.__dict__.get("__annotations__", {}):
                continue
            kind, cli = f.metadata["kind"], f.metadata["cli"]
            default = f.default if f.default is not dataclasses.MISSING else \
                _plain(f.default_factory())
            spelled = "--" + f.name.replace("_", "-") if cli is None else cli or "-"
            lines.append(f"| `{f.name}` | {kind.text} | `{json.dumps(default)}` | "
                         f"`{spelled}` | {f.metadata['help']} |")
    return "\n".join(lines)


def unknown_key(key, known, prefix=""):
    """The one line refusing a key that is none of ``known`` (a spec's, or a campaign's
    beside the run's), with the one meant where one is close."""
    close = difflib.get_close_matches(str(key), list(known), 1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return UsageError(f"{prefix}unknown key '{key}'{hint}; the keys are {', '.join(known)}")
