"""``heli-cosim validate PATH.fmu --block B``: can this FMU take block B's place?

Three groups of checks, reported line by line: the file (FMI 2.0 or 3.0, co-simulation, a
binary for this platform; fmpy's own validation as warnings, since many usable FMUs,
pythonfmu's among them, miss optional structure); the block's contract (heli_cosim.validation.contract:
connectors, causality, types, units); and, if the contract holds, a short behavioural
smoke test through fmpy that checks the direction of the block's response, so that a
swapped sign or a unit slip shows up before a whole mission is flown.
"""
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from fmpy.validation import validate_fmu

from ..fmi.clocks import has_clocks, variability
from ..fmi.failures import ComponentError
from ..fmi.model_description import load_model_description
from ..fmi.instances import initialised
from ..blocks.python_fmus import BLOCKS
from .contract import block_contract
from ..errors import UsageError
from ..fmi.standards import interface, model_identifier, standard
from ..building.runnable import missing_binary, prepare
from ..building.toolchain import BuildError
from ..system.system import System, SystemDescriptionError
from .references import STEP, drive
from ..fmi.values import kind, shape, unsupported


class Check(NamedTuple):
    """One line of the report: its status (ok, warn, FAIL, skip) and what it found."""
    status: str
    message: str


@dataclass
class Report:
    """What ``validate`` found, check by check; ``passed`` if no check failed (warnings
    do not fail: many usable FMUs miss optional structure)."""
    fmu: Path
    block: str
    lines: list = field(default_factory=list)     # Check(status, message)
    runnable: bool = True                         # it has this machine's binary
    title: str = None                             # the first line, if not an FMU's

    def add(self, status, text):
        self.lines.append(Check(status, text))

    @property
    def checks(self):
        return list(self.lines)

    @property
    def passed(self):
        return not self.failures

    @property
    def failures(self):
        return sum(1 for s, _ in self.lines if s == "FAIL")

    @property
    def warnings(self):
        return sum(1 for s, _ in self.lines if s == "warn")

    def text(self):
        out = [self.title or f"heli-cosim validate: {self.fmu} as block '{self.block}'"]
        out += [f"  [{status:4s}] {text}" for status, text in self.lines]
        verdict = "FAIL" if self.failures else "PASS"
        out.append(f"result: {verdict} ({self.failures} failures, {self.warnings} warnings)")
        return "\n".join(out)


# -- behaviour: (what it shows, parameters, inputs, duration, check(final outputs)) --------

def _smoke_tests(block):
    if block == "plant":
        return [
            ("equal voltages lift the elevation", {}, {"Vf": 3.0, "Vb": 3.0}, 2.0,
             lambda y: (y["elevation"] > 0.01, f"elevation {y['elevation']:.4f} rad after 2 s")),
            ("Vf > Vb tilts the pitch positive", {}, {"Vf": 2.0, "Vb": 0.0}, 1.0,
             lambda y: (y["pitch"] > 0.05, f"pitch {y['pitch']:.4f} rad after 1 s")),
        ]
    if block == "position_ctrl":
        return [
            ("a travel reference ahead asks for a positive pitch", {"rcita": True},
             {"travel_ref": 0.2}, 0.5,
             lambda y: (0 < y["pitch_ref"] < 2.0, f"pitch_ref {y['pitch_ref']:.4f} rad")),
            ("no travel error, no pitch reference", {"rcita": True}, {}, 0.5,
             lambda y: (abs(y["pitch_ref"]) < 1e-6, f"pitch_ref {y['pitch_ref']:.2e} rad")),
        ]
    if block == "attitude_ctrl":
        return [
            ("an elevation reference above raises Vf + Vb", {}, {"elevation_ref": 0.1}, 0.1,
             lambda y: (y["Vf"] + y["Vb"] > 0, f"Vf + Vb = {y['Vf'] + y['Vb']:.3f} V")),
            ("a pitch reference above makes Vf > Vb", {}, {"pitch_ref": 0.1}, 0.1,
             lambda y: (y["Vf"] - y["Vb"] > 0, f"Vf - Vb = {y['Vf'] - y['Vb']:.3f} V")),
        ]
    if block == "reference":
        return [
            ("hover: all references zero", {"mission": 0}, {}, 5.0,
             lambda y: (all(abs(v) < 1e-12 for v in y.values()),
                        f"largest {max(abs(v) for v in y.values()):.1e}")),
            ("square: the travel reference rises towards 20°", {"mission": 1}, {}, 40.0,
             lambda y: (0.25 < y["travel_ref"] < 0.36,
                        f"travel_ref {math.degrees(y['travel_ref']):.2f}° at 40 s")),
        ]
    return []


def _smoke(path, md, block, contract):
    outputs = [p.name for p in contract if p.causality == "output"]
    inputs = [p.name for p in contract if p.causality == "input"]
    results = []
    for what, parameters, values, duration, check in _smoke_tests(block):
        held = {name: values.get(name, 0.0) for name in inputs}
        try:
            if has_clocks(md):             # (its clocks ticked as a run ticks them)
                y = _clocked_smoke(block, path, duration, parameters, held, outputs)
            else:
                with initialised(block, path, md, duration, parameters) as c:
                    n = int(round(duration / STEP))
                    last = drive(c, duration, lambda t: held, outputs, every=n,
                                 step=STEP)[-1]
                y = dict(zip(outputs, last[1:]))
        except (ComponentError, ValueError) as error:
            results.append(("FAIL", f"behaviour: {what}: {error}"))
            continue
        bad = [name for name, v in y.items() if not math.isfinite(v)]
        if bad:
            results.append(("FAIL", f"behaviour: {what}: not finite: {', '.join(bad)}"))
            continue
        ok, detail = check(y)
        results.append(("ok" if ok else "FAIL", f"behaviour: {what} ({detail})"))
    return results


def _clocked_smoke(block, path, duration, parameters, held, outputs):
    """The final outputs of an FMU with clocks, its inputs held at ``held``: flown by the
    master alone (its clocks activated at their ticks, the inputs set before
    initialisation, as start values), as a run flies it."""
    from ..master.master import Master
    from ..output.recorders import MemoryRecorder
    system = System({block: Path(path)}, [], {block: {**parameters, **held}})
    rows = MemoryRecorder()
    result = Master(system, STEP).run(duration, [rows])
    if not result.completed:
        raise ComponentError(result.error)
    data = rows.arrays()
    return {name: float(data[f"{block}.{name}"][-1]) for name in outputs}


# -- the checks ---------------------------------------------------------------------------

def _check_file(report, path):
    # raises ComponentError if unreadable, not FMI 2.0 or 3.0, or with neither interface
    md = load_model_description(path, report.block)
    binary = standard(md).binary(md)
    platforms = carried_platforms(path)
    report.add("ok", f"FMI {md.fmiVersion} {interface(md)}, model identifier "
                     f"{model_identifier(md)}; binaries for "
                     f"{', '.join(platforms) or 'no platform'}")
    report.runnable, report.run_path = True, path
    if missing_binary(path, md):
        try:                      # compiled from its sources, or under wine (vendor-fmus.md)
            report.run_path, how = prepare(System({report.block: path}, []))[report.block]
            report.add("ok", f"no binary for this machine ({binary}): {how}")
        except (SystemDescriptionError, BuildError) as error:
            report.add("warn", f"no binary for this machine ({binary}): its behaviour cannot "
                               f"be checked here ({error})")
            report.runnable = False
    problems = validate_fmu(str(path))
    for problem in problems[:5]:
        report.add("warn", f"fmpy validation: {' '.join(problem.split())}")
    if len(problems) > 5:
        report.add("warn", f"fmpy validation: {len(problems) - 5} more problems")
    if not problems:
        report.add("ok", "fmpy validation: no problems")
    return md


def _check_contract(report, md, contract):
    variables = {v.name: v for v in md.modelVariables}
    failed = False
    for port in contract:
        var = variables.get(port.name)
        label = f"{port.causality} '{port.name}'"
        if var is None:
            report.add("FAIL", f"{label}: missing ({port.description})")
            failed = True
            continue
        causality = var.causality
        if causality != port.causality:
            report.add("FAIL", f"{label}: causality is '{causality}'")
            failed = True
        elif unsupported(var) or kind(var) != port.type or shape(var):
            problem = unsupported(var) or (
                f"an array of {'x'.join(map(str, shape(var)))} elements" if shape(var)
                else f"of type {var.type}")
            report.add("FAIL", f"{label}: {problem}; a scalar {port.type} expected")
            failed = True
        elif port.unit and var.unit and var.unit != port.unit:
            report.add("FAIL", f"{label}: unit is '{var.unit}', '{port.unit}' expected")
            failed = True
        elif port.unit and not var.unit:
            report.add("warn", f"{label}: {var.type}, no unit declared ('{port.unit}' "
                               "assumed)")
        else:
            report.add("ok", f"{label}: {var.type}" + (f", {var.unit}" if var.unit else ""))
    fed = {p.name for p in contract if p.causality == "input"}
    for var in md.modelVariables:
        if var.causality == "input" and var.type == "Clock" and \
                variability(var) != "triggered":
            report.add("ok", f"input clock '{var.name}': "
                             f"{var.intervalVariability}, ticks by itself (docs/clocks.md)")
        elif var.causality == "input" and var.name not in fed:
            report.add("FAIL", f"input '{var.name}': the system has nothing to feed it with")
            failed = True
    return not failed


def validate(path, block):
    """Check an FMU against a block's contract and behaviour; returns the Report. A file
    that is not there or a block that does not exist is bad input (UsageError), not a
    failed check."""
    path = Path(path)
    if block not in BLOCKS:
        raise UsageError(f"unknown block '{block}'; known: {', '.join(BLOCKS)}")
    if not path.is_file():
        raise UsageError(f"FMU not found: {path}")
    contract = block_contract(block)
    report = Report(path, block)
    md = _check_file(report, path)
    if md is None:
        return report
    if not _check_contract(report, md, contract):
        report.add("skip", "behaviour: not run, the contract does not hold")
    elif not report.runnable:
        report.add("skip", "behaviour: not run, no binary for this machine")
    else:
        for status, text in _smoke(report.run_path, md, block, contract):
            report.add(status, text)
    return report


def carried_platforms(path):
    """The platform folders under binaries/ of an FMU that hold a binary."""
    with zipfile.ZipFile(path) as z:
        return sorted({name.split("/")[1] for name in z.namelist()
                       if name.startswith("binaries/") and name.count("/") >= 2
                       and not name.endswith("/")})
