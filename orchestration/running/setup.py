"""A system set up as a run spec asks: its components replaced and its values set (as it
is opened), then, once, in ``prepared``: the components isolated, their own steps, their
interfaces, the groups solved together, the clocks' ticks; the system checked and the
inputs no connection feeds told. Every name is checked against the system: bad input is
one UsageError naming the option and the culprit.

``Setup`` is what a prepared system carries of all this, so that a worker's copy of the
system (its FMUs written there) is set up as the client's was without doing it again.
"""
import os
from dataclasses import dataclass

from ..building.runnable import prepare
from ..errors import UsageError, did_you_mean
from ..fmi import values
from ..master.clocking import whole_steps
from .kinds import Frozen


def parameter_name(name):
    """(component, variable) of a values-set key, COMPONENT.VARIABLE."""
    component, dot, variable = str(name).partition(".")
    if not (dot and component and variable):
        raise UsageError(f"--set '{name}': expected COMPONENT.VARIABLE=VALUE")
    return component, variable


def replaced(system, replace):
    """Give the system the FMUs of ``replace`` ({component: path})."""
    for component, path in replace.items():
        if not path:
            raise UsageError(f"--replace '{component}={path}': expected COMPONENT=PATH.fmu")
        system.replace(component, path)


@dataclass(frozen=True)
class FromFile:
    """A value that the spec's SSP parameter set gives, with its file, so that an error
    names the file (``values_given``)."""
    value: object
    file: str


def values_given(spec):
    """The values a run of ``spec`` sets, {"component.variable": value}: those of its SSP
    parameter set (``parameter_set``, an .ssv file; each a FromFile) first, then its own
    (``parameters``, --set), which win over them."""
    given = {}
    if spec.parameter_set is not None:
        from ..ssp.parameter_set import read
        for component, variables in read(spec.parameter_set).items():
            for variable, value in variables.items():
                given[f"{component}.{variable}"] = FromFile(value, str(spec.parameter_set))
    return {**given, **spec.parameters}


def values_set(system, parameters):
    """Give the system the values of ``parameters`` ({"component.variable": value}; a
    text as --set gives it, or a value, converted to the variable's type; a FromFile:
    its error names the file)."""
    for name, value in parameters.items():
        component, variable = parameter_name(name)
        where = f"--set {component}.{variable}"
        if isinstance(value, FromFile):
            where, value = f"{value.file}: {component}.{variable}", value.value
        if component not in system.components:
            raise UsageError(f"{where}: unknown component '{component}'; "
                             f"the system has {', '.join(system.components)}"
                             f"{did_you_mean(component, system.components)}")
        system.set_parameter(component, variable,
                             typed(system, component, variable, value, where))


def typed(system, component, variable, value, where=None):
    """The value set converted to the variable's FMI type (values.from_text of its text:
    every FMI 2.0 and 3.0 type; an array's elements separated by spaces); a Clock's value
    is its interval in seconds (fixed and tunable clocks: system.py). ``where``: what an
    error names (default: the --set option)."""
    where = where or f"--set {component}.{variable}"
    text = value if isinstance(value, str) else value.hex() if isinstance(value, bytes) \
        else str(value)
    md = system.description(component)
    var = next((v for v in md.modelVariables if v.name == variable), None)
    if var is None:
        raise UsageError(f"{where}: {component} has no variable '{variable}'"
                         f"{did_you_mean(variable, [v.name for v in md.modelVariables])}")
    if var.type == "Clock":
        try:
            return float(text)
        except ValueError:
            raise UsageError(f"{where}={text}: a clock's value is its interval, in "
                             "seconds") from None
    problem = values.unsupported(var)
    if problem:
        raise UsageError(f"{where}: {problem}")
    try:
        return values.from_text(var, text)
    except ValueError as error:
        why = str(error)
        because = f" ({why})" if why and "invalid literal" not in why and \
            "could not convert" not in why and "non-hexadecimal" not in why else ""
        raise UsageError(f"{where}={text}: not a valid {var.type} value{because}") from None


def prepared(system, spec, step, warn=None):
    """Set the system up as ``spec`` asks (its base communication step ``step``), check
    it, and tell ``warn`` of the inputs that no connection feeds: the one place a run, a
    comparison or a campaign does it."""
    isolated(system, spec.isolate, spec.call_timeout)
    multirate(system, spec.component_steps, step)
    chosen_implementations(system, spec.implementations)
    solved_together(system, spec.solve_together, warn)
    given_ticks(system, spec.ticks)
    system.check()
    prepare(system)              # each FMU made runnable here, or refused, before the run
    unconnected = system.unconnected_inputs()
    if unconnected and warn:
        warn(f"{len(unconnected)} input(s) not connected, kept at their start or set "
             f"values: {', '.join(unconnected)}")
    return system


def archived(system, spec, step):
    """Set the system up for an SSP archive to be written of it: what an archive holds
    of ``spec``'s set-up, the components' own steps and their interfaces."""
    multirate(system, spec.component_steps, step)
    chosen_implementations(system, spec.implementations)
    return system


def _unknown(option, name, system, more=""):
    known = list(system.components) + (["all"] if more else [])
    return UsageError(f"{option}: unknown component; the system has "
                      f"{', '.join(system.components)}{more}{did_you_mean(name, known)}")


def isolated(system, isolate, call_timeout=None):
    """The components to run in a process of their own (names, or "all"), checked;
    ``call_timeout``: seconds each call there may take (the proxy reads
    HELI_COSIM_CALL_TIMEOUT when an instance is made)."""
    if call_timeout is not None:
        if not call_timeout > 0:
            raise UsageError(f"--call-timeout must be positive, got {call_timeout:g}")
        os.environ["HELI_COSIM_CALL_TIMEOUT"] = repr(float(call_timeout))
    for name in isolate:
        if name != "all" and name not in system.components:
            raise _unknown(f"--isolate {name}", name, system, " (or all)")
    if isolate:
        system.isolated = set(isolate)


def multirate(system, component_steps, step):
    """Give the system the components' own steps (--step-size NAME=H), checked against
    its components and the base step."""
    for name, H in component_steps.items():
        if name not in system.components:
            raise _unknown(f"--step-size {name}={H:g}", name, system)
        if whole_steps(H, step) is None:
            raise UsageError(f"--step-size {name}={H:g}: a component's step must be a "
                             f"positive whole multiple of the base step {step:g} s")
        system.step_sizes[name] = H


def chosen_implementations(system, implementations):
    """Give the system the interfaces asked for ({NAME: KIND}, --implementation)."""
    from ..fmi.standards import IMPLEMENTATIONS
    for name, kind in implementations.items():
        name, kind = name.strip(), kind.strip()
        if name not in system.components:
            raise _unknown(f"--implementation {name}={kind}", name, system)
        if kind not in IMPLEMENTATIONS:
            raise UsageError(f"--implementation {name}={kind}: the interfaces are "
                             f"{', '.join(IMPLEMENTATIONS)}{did_you_mean(kind, IMPLEMENTATIONS)}")
        system.implementations[name] = kind
        system.interface(name)               # (one the FMU lacks: refused naming both)


def solved_together(system, groups, warn=None):
    """Give the system the groups of model-exchange FMUs to solve together (tuples of
    names, --solve-together), beside those its SSD asks for (fmi.together); every group
    checked: known components, each in one group only, none isolated, each with a
    model-exchange interface. ``warn`` is told of an SSD's solver that a run replaces by
    CVODE."""
    from ..fmi.together import Together
    asked = [Together(tuple(g)) for g in groups]
    seen = {}
    for together in list(system.together) + asked:
        option = f"--solve-together {','.join(together.names)}" \
            if together.asked_by == "--solve-together" else together.asked_by
        if len(together.names) < 2:
            raise UsageError(f"{option}: name two components or more (one alone is "
                             "integrated on its own already)")
        for name in together.names:
            if name not in system.components:
                raise UsageError(f"{option}: {name}: unknown component; the system has "
                                 f"{', '.join(system.components)}"
                                 f"{did_you_mean(name, system.components)}")
            if name in seen:
                raise UsageError(f"{option}: {name} is solved together with "
                                 f"{', '.join(seen[name].names)} already "
                                 f"({seen[name].asked_by})")
            seen[name] = together
            if system.is_isolated(name):
                raise UsageError(f"{option}: {name} runs in a process of its own "
                                 "(--isolate); members of a group run in the master's")
            if system.implementation(name) not in ("any", "ModelExchange"):
                raise UsageError(f"{option}: {name} asks for implementation="
                                 f"\"{system.implementation(name)}\"; solved together it "
                                 "runs its model exchange")
    system.together = list(system.together) + asked
    for name in seen:
        system.interface(name)           # (an FMU without model exchange: refused, named)
    for line in system.replaced if warn else ():
        warn(line)


def given_ticks(system, ticks):
    """Give the system the user's ticks of triggered input clocks ({NAME: {CLOCK:
    times}}, --tick): each must name a component and one of its Clock variables (a tick
    that nothing would carry out is refused, named)."""
    for name, clocks in ticks.items():
        if name not in system.components:
            raise _unknown(f"--tick {name}.{next(iter(clocks), '')}", name, system)
        variables = {v.name: v for v in system.description(name).modelVariables}
        own = [v for v, var in variables.items() if var.type == "Clock"]
        for clock, times in clocks.items():
            where = f"--tick {name}.{clock}"
            if not own:
                raise UsageError(f"{where}: {name} has no clocks (its FMU declares no "
                                 "Clock variable): a tick there would do nothing")
            var = variables.get(clock)
            if var is None:
                raise UsageError(f"{where}: {name} has no clock '{clock}'; its clocks: "
                                 f"{', '.join(own)}")
            if var.type != "Clock":
                raise UsageError(f"{where}: {name}.{clock} is a {var.type} "
                                 f"{var.causality}, not a clock; {name}'s clocks: "
                                 f"{', '.join(own)}")
            system.ticks.setdefault(name, {}).setdefault(clock, []).extend(times)


@dataclass(frozen=True)
class Setup:
    """What a prepared system carries of its set-up, to give another copy of the system
    (a worker's): the values set, the isolated components, their own steps, their
    interfaces and the clocks' ticks."""
    parameters: dict = Frozen()
    isolated: tuple = ()
    step_sizes: dict = Frozen()
    implementations: dict = Frozen()
    ticks: dict = Frozen()

    @classmethod
    def of(cls, system):
        return cls(Frozen({c: Frozen(v) for c, v in system.parameters.items()}),
                   tuple(sorted(system.isolated)), Frozen(system.step_sizes),
                   Frozen(system.implementations),
                   Frozen({n: Frozen({k: tuple(t) for k, t in c.items()})
                           for n, c in system.ticks.items()}))

    def onto(self, system, parameters=None):
        """Give ``system`` this set-up (``parameters``: values set instead of these)."""
        system.isolated = set(self.isolated)
        system.step_sizes = dict(self.step_sizes)
        system.implementations.update(self.implementations)
        system.ticks = {n: {k: list(t) for k, t in c.items()} for n, c in self.ticks.items()}
        system.parameters = {c: dict(v) for c, v in
                             (self.parameters if parameters is None else parameters).items()}
        return system
