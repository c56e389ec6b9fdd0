"""The system: components (name -> FMU file), connections, parameter values.

The structure comes from an SSP 1.0 or 2.0 System Structure Description, read by
``ssd.read_structure`` (which carries out or refuses every element). Ours ships beside
this module; its component sources name the FMU files, which the caller maps to built or
replacing FMUs. A connection may change its value on the way (an SSP transformation or a
unit conversion: ``Connection.transformation``).
Before anything is instantiated, ``check`` compares every connection with the FMUs'
model descriptions, so a replacement with a missing connector, a wrong causality or an
incompatible type fails with an error that names them. Components may be FMI 2.0 or 3.0
FMUs, mixed. Connections carry any FMI 2.0 type (Real, Integer or Enumeration, Boolean,
String) and every FMI 3.0 type but Clock (Float32, Float64, the eight integer types,
Enumeration, Boolean, String, Binary), scalars and arrays; a connection joins one type
(an Enumeration and an Integer/Int32 either way, as before FMI 3.0) and arrays of one
shape, element by element. FMI 3.0 clocks: a clock connection joins an output clock to a
triggered input clock (clocking.py); a clocked variable connects as any other. Every
output is a connector (the master records them all; a clock's ticks). An input that no connection feeds keeps its start value or the
value set for it (``unconnected_inputs`` lists them).

The system describes; it builds nothing. Which file the master loads for a component
and how it runs (in this process, compiled from its sources, in a process of its own,
under wine) is the building step's (``building.runnable.prepare``), which hands its
answers to the system; ``route`` gives them.
"""
from dataclasses import dataclass, field
from pathlib import Path

from ..fmi.clocks import (attributes as clock_attributes, has_clocks, variability,
                          without_event_mode)
from ..fmi.failures import ComponentError
from ..fmi.model_description import load_model_description
from ..fmi.instances import chosen_interface
from ..fmi.standards import standard
from ..errors import HeliCosimError, did_you_mean
from ..fmi.values import mismatch, narrowing, unfit, unsupported
from .ssd import read_structure


class SystemDescriptionError(HeliCosimError, ValueError):
    """The system description or its parameters are wrong; names what is."""


@dataclass(frozen=True)
class Connection:
    source: str          # component
    output: str          # its variable
    target: str
    input: str
    transformation: object = None     # ssd_units.Transformation: the value changed on the way
    unit: str = None                  # the unit the SSD says the value arrives in

    def __str__(self):
        return f"{self.source}.{self.output} -> {self.target}.{self.input}"


@dataclass
class System:
    components: dict                      # name -> FMU path
    connections: list
    parameters: dict = field(default_factory=dict)   # component -> {variable: value}
    # component -> the interface it asks for (an SSP component's implementation: any,
    # CoSimulation, ModelExchange; absent: any)
    implementations: dict = field(default_factory=dict)
    # components run in a process of their own ("all": every one), as --isolate asks
    isolated: set = field(default_factory=set)
    # multi-rate: component -> its communication step (s), a whole multiple of the base
    # step (the system description's or --step-size NAME=H); absent: the base step
    step_sizes: dict = field(default_factory=dict)
    # FMI 3.0: the ticks the user gives triggered input clocks (--tick): component ->
    # {clock: [t, ...]}
    ticks: dict = field(default_factory=dict)
    # model-exchange FMUs solved together, one CVODE over their states (fmi.together):
    # Together(names, ...) of an SSD's VariableStepSolver or --solve-together
    together: list = field(default_factory=list)
    # what the SSD asked for that a run replaces (ssd_solvers): lines for the terminal
    replaced: list = field(default_factory=list)
    # each component's runnable FMU as the building step prepared it (building.runnable):
    # (path, isolated, interface) -> Runnable
    _routes: dict = field(default_factory=dict, repr=False)
    _descriptions: dict = field(default_factory=dict, repr=False)   # path -> read once
    _by_name: dict = field(default_factory=dict, repr=False)        # path -> {name: var}
    _checked: tuple = field(default=None, repr=False)   # the structure last found right

    def description(self, component):
        """The component's model description, read once per FMU file."""
        path = self.components[component]
        if path not in self._descriptions:
            self._descriptions[path] = load_model_description(path, component)
        return self._descriptions[path]

    def set_parameter(self, component, variable, value):
        if component not in self.components:
            raise SystemDescriptionError(
                f"unknown component '{component}'; the system has "
                f"{', '.join(self.components)}{did_you_mean(component, self.components)}")
        self.parameters.setdefault(component, {})[variable] = value

    def replace(self, component, path):
        if component not in self.components:
            raise SystemDescriptionError(
                f"cannot replace '{component}': no such component; the system "
                f"has {', '.join(self.components)}{did_you_mean(component, self.components)}")
        self.components[component] = Path(path)
        self.description(component)          # a missing or corrupt FMU is named now

    def implementation(self, component):
        """What the component asks for: any, CoSimulation or ModelExchange (a member of a
        group solved together: ModelExchange, unless it asks for another; an SSD's
        component says "any" where it names none, which asks for no other)."""
        asked = self.implementations.get(component, "any")
        if asked == "any" and any(component in g.names for g in self.together):
            return "ModelExchange"
        return asked

    def interface(self, component):
        """The FMU's interface the component runs (standards.interface), or a
        SystemDescriptionError naming what it asks for and what the FMU offers."""
        try:
            return chosen_interface(component, self.components[component],
                                    self.description(component),
                                    self.implementation(component))
        except ComponentError as error:
            raise SystemDescriptionError(str(error)) from None

    def check(self):
        """Connectors exist with the right causality and type, every input is fed once, and
        every parameter set exists; returns the model descriptions by component."""
        mds = {name: self.description(name) for name in self.components}
        variables = {name: self._variables(name) for name in mds}
        structure = (tuple((n, str(p), self.implementation(n), self.is_isolated(n))
                           for n, p in self.components.items()),
                     tuple((c.source, c.output, c.target, c.input, id(c.transformation),
                            c.unit) for c in self.connections))
        if structure != self._checked:           # (a campaign checks it once, not a run)
            self._check_structure(mds, variables)
            self._checked = structure
        self._check_parameters(variables)
        return mds

    def _variables(self, component):
        path = self.components[component]
        if path not in self._by_name:
            self._by_name[path] = {v.name: v for v in self.description(component).modelVariables}
        return self._by_name[path]

    def _check_structure(self, mds, variables):

        def lookup(component, name, causality, role):
            var = variables[component].get(name)
            if var is None:
                raise SystemDescriptionError(
                    f"{component}: the FMU {self.components[component].name} "
                    f"has no {causality} '{name}' ({role})")
            if var.causality != causality:
                raise SystemDescriptionError(
                    f"{component}.{name}: causality is '{var.causality}', "
                    f"'{causality}' expected ({role})")
            return var

        for name, md in mds.items():
            self._check_clocks(name, md)
            for var in md.modelVariables:
                if var.causality == "output" and var.type != "Clock":
                    self._refuse_unsupported(name, var, "the master records every output")
        fed = {}
        for c in self.connections:
            for end in (c.source, c.target):
                if end not in self.components:
                    raise SystemDescriptionError(f"connection {c}: unknown component '{end}'")
            out = lookup(c.source, c.output, "output", f"connection {c}")
            inp = lookup(c.target, c.input, "input", f"connection {c}")
            if "Clock" in (out.type, inp.type):
                _check_clock_connection(c, out, inp)
                fed[c.target, c.input] = c
                continue
            self._refuse_unsupported(c.target, inp, f"connection {c}")
            problem = mismatch(out, inp)
            if problem:
                raise SystemDescriptionError(f"connection {c}: {problem}")
            narrow = narrowing(out, standard(mds[c.source]).version, inp,
                               standard(mds[c.target]).version)
            if narrow:
                raise SystemDescriptionError(f"connection {c}: {narrow}")
            if c.unit and _unit(inp) and _unit(inp) != c.unit:
                raise SystemDescriptionError(
                    f"connection {c}: the system delivers {c.unit}, the FMU "
                    f"{self.components[c.target].name} takes {_unit(inp)}")
            if c.transformation is not None and inp.type not in ("Real", "Float64", "Float32") \
                    and c.transformation.kind == "linear":
                raise SystemDescriptionError(
                    f"connection {c}: a linear transformation into a {inp.type} input")
            if (c.target, c.input) in fed:
                raise SystemDescriptionError(
                    f"{c.target}.{c.input} is fed twice: by {fed[c.target, c.input]} "
                    f"and by {c}")
            fed[c.target, c.input] = c

    def _check_parameters(self, variables):
        for component, values in self.parameters.items():
            if component not in variables:
                raise SystemDescriptionError(f"unknown component '{component}' to set values "
                                             f"of; the system has {', '.join(variables)}")
            for name in values:
                var = variables[component].get(name)
                if var is None:
                    raise SystemDescriptionError(f"{component}: no variable '{name}' to set")
                if var.type == "Clock":
                    _check_interval(component, var, values[name], clock_attributes(
                        self.components[component]).get(name, {}))
                    continue
                self._refuse_unsupported(component, var, "a value set")
                problem = unfit(var, values[name])
                if problem:
                    raise SystemDescriptionError(f"{component}.{name}: the value set "
                                                 f"{values[name]!r}: {problem}")
                if var.causality not in ("parameter", "input") and var.initial != "exact":
                    raise SystemDescriptionError(
                        f"{component}.{name}: is an {var.causality}; only "
                        "parameters and start values can be set")

    def is_isolated(self, component):
        return component in self.isolated or "all" in self.isolated

    def _route_key(self, component):
        return (str(self.components[component]), self.is_isolated(component),
                self.interface(component))

    def prepared(self, component):
        """The Runnable the building step prepared for the component as the system now
        describes it (its FMU file, isolation, interface), or None."""
        return self._routes.get(self._route_key(component))

    def run_as(self, component, runnable):
        """Takes the building step's answer for the component (building.runnable)."""
        self._routes[self._route_key(component)] = runnable

    def route(self, component):
        """(the FMU file the master loads for the component, how it runs: None in this
        process as it is, or a phrase for the terminal and the summary): the Runnable
        that building.runnable.prepare made of its FMU (compiled from its sources, in a
        process of its own, under wine), which refused one that cannot run here."""
        runnable = self.prepared(component)
        if runnable is None:
            raise RuntimeError(f"{component}: not prepared to run; "
                               "building.runnable.prepare(system) prepares it")
        return runnable

    def _check_clocks(self, component, md):
        """What of an FMU's clocks the master cannot carry out, refused naming it: clocks
        in co-simulation without event mode (FMI 3.0 §4.2.1 requires it), a connector
        clocked by a local clock (the FMU's own, whose ticks the master does not see)."""
        fmu = self.components[component].name
        if self.interface(component) == "scheduled execution" and not any(
                v.type == "Clock" and v.causality == "input" for v in md.modelVariables):
            raise SystemDescriptionError(
                f"{component}: the FMU {fmu} runs in scheduled execution but declares no "
                "input clock, so nothing of it would ever run (FMI 3.0 §5 requires one)")
        if not has_clocks(md):
            return
        refusal = without_event_mode(md, fmu)
        if self.interface(component) == "co-simulation" and refusal:
            raise SystemDescriptionError(f"{component}: {refusal}")
        for var in md.modelVariables:
            if var.causality not in ("input", "output"):
                continue
            for clock in getattr(var, "clocks", None) or ():
                if clock.causality not in ("input", "output"):
                    raise SystemDescriptionError(
                        f"{component}: the FMU {fmu}: {var.causality} '{var.name}' is "
                        f"clocked by the {clock.causality} clock '{clock.name}', whose ticks "
                        "the master does not see (only input and output clocks)")

    def _refuse_unsupported(self, component, var, role):
        problem = unsupported(var)
        if problem:
            raise SystemDescriptionError(
                f"{component}: the FMU {self.components[component].name}: {var.causality} "
                f"'{var.name}' is {problem} ({role})")

    def unconnected_inputs(self):
        """``component.input`` of every input no connection feeds: it keeps its start
        value, or the value the system's parameters give it (an input clock that ticks
        on its own, time-based, or by the user's ticks is none of them)."""
        fed = {(c.target, c.input) for c in self.connections}
        return [f"{name}.{var.name}" for name in self.components
                for var in self.description(name).modelVariables
                if var.causality == "input" and (name, var.name) not in fed
                and not (var.type == "Clock" and (
                    variability(var) != "triggered"
                    or var.name in self.ticks.get(name, {})))]


def _check_interval(component, var, value, attributes):
    """A value set for a clock is its interval (fmi3SetIntervalDecimal in initialisation
    mode): a positive number of seconds, for a fixed or tunable periodic clock that gives
    an interval (FMI 3.0 §2.2.9.1: the others' intervals are the FMU's)."""
    kind = variability(var)
    if var.causality != "input" or kind not in ("fixed", "tunable") or \
            attributes.get("intervalDecimal") is None:
        raise SystemDescriptionError(
            f"{component}.{var.name}: is a {kind} {var.causality} clock; only a fixed or "
            "tunable input clock with an intervalDecimal takes an interval from the importer")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0 \
            or value == float("inf"):
        raise SystemDescriptionError(f"{component}.{var.name}: the interval set, {value!r}, "
                                     "is not a positive number of seconds")


def _check_clock_connection(c, out, inp):
    """A clock connection joins an output clock (triggered, FMI 3.0 §2.2.9.1) to a
    triggered input clock: a time-based input clock ticks on its own interval, so one fed
    by another clock would tick twice over (FMI 3.0 allows no such connection)."""
    if out.type != "Clock" or inp.type != "Clock":
        clock, other = (out, inp) if out.type == "Clock" else (inp, out)
        raise SystemDescriptionError(
            f"connection {c}: joins the Clock '{clock.name}' to the {other.type} "
            f"'{other.name}'; a clock connects to a clock only")
    kind = variability(inp)
    if kind != "triggered":
        source = variability(out)
        raise SystemDescriptionError(
            f"connection {c}: {c.target}.{c.input} is a {kind} (time-based) clock, which "
            f"ticks on its own interval; only a triggered input clock can be driven by "
            f"another clock (here the {source} clock {c.source}.{c.output})")


def _unit(var):
    """The unit an FMU declares for a variable (its own, or its declared type's)."""
    unit = getattr(var, "unit", None)
    if unit is None and getattr(var, "declaredType", None) is not None:
        unit = getattr(var.declaredType, "unit", None)
    return unit


def connections_of(structure):
    """The system's connections from a read Structure's links."""
    return [Connection(link.source, link.output, link.target, link.input,
                       link.transformation, link.unit) for link in structure.connections]


def read_system(ssd_file, fmus=None):
    """System from an SSD file. ``fmus`` maps each component to its FMU path (defaults to
    the component's source, relative to the SSD's folder)."""
    ssd_file = Path(ssd_file)
    if not ssd_file.is_file():
        raise SystemDescriptionError(f"system structure not found: {ssd_file}")
    structure = read_structure(ssd_file)
    components = {name: Path((fmus or {}).get(name) or ssd_file.parent / source)
                  for name, source in structure.components.items()}
    return System(components, connections_of(structure), structure.parameters,
                  dict(structure.implementations), step_sizes=dict(structure.step_sizes),
                  together=list(structure.together), replaced=list(structure.replaced))


__all__ = ["System", "Connection", "SystemDescriptionError", "read_system", "ComponentError"]
