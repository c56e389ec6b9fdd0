"""What a run records: ``--record PATTERN`` (``record=[...]`` in the API), as
OMSimulator's result-file signal filters and libcosim's observers choose what a result
file holds.

Without a pattern the outputs are recorded, as they always were. With patterns, the
variables they select are, and only they (``--record output --record local`` keeps the
outputs and adds the locals). A pattern is

- a name pattern over ``component.variable``, fnmatch-style (``*``, ``?``, ``[...]``;
  the exact name matches too, so a name with brackets, ``clutches.outputs[1]``, needs no
  escaping), e.g. ``plant.*`` or ``*.u_rc_*``; an array is selected by its name and
  recorded element by element;
- a bare causality (``output``, ``input``, ``local``, ``parameter``,
  ``calculatedParameter``, ``structuralParameter``) or variability (``constant``,
  ``fixed``, ``tunable``, ``discrete``, ``continuous``): every variable of every
  component that has it.

A pattern that selects nothing is bad input, named with the nearest names: a misspelt
pattern must not quietly record nothing. The independent variable is the ``time`` column,
always first; a Clock is recorded as its ticks (as without patterns), not selected here;
a clocked variable that is not an output is read only while its clock ticks, so it is not
selectable either. The columns come in the system's component order, then each FMU's
own variable order (its modelDescription.xml), whatever the patterns' order.
"""
from difflib import get_close_matches
from fnmatch import fnmatchcase

from ..errors import UsageError
from ..fmi.values import size

CAUSALITIES = ("output", "input", "local", "parameter", "calculatedParameter",
               "structuralParameter")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")
WORDS = CAUSALITIES + VARIABILITIES


def _selectable(var):
    """Whether --record may choose the variable (see the module's text)."""
    if var.type == "Clock" or var.causality == "independent":
        return False
    return var.causality == "output" or not getattr(var, "clocks", None)


class Selection:
    """The patterns of one run; ``default`` when none were given (the outputs)."""

    def __init__(self, patterns=None):
        if isinstance(patterns, str):
            patterns = [patterns]
        self.patterns = list(patterns or ())
        for pattern in self.patterns:
            if not isinstance(pattern, str) or not pattern.strip():
                raise UsageError(f"--record {pattern!r}: a pattern is COMPONENT.VARIABLE "
                                 f"(wildcards * ? [...]) or one of {', '.join(WORDS)}")
        self.default = not self.patterns

    def shown(self):
        """The patterns as the summary gives them (the default as the word it means)."""
        return ["output"] if self.default else list(self.patterns)

    def variables(self, descriptions):
        """{component: the names of its recorded variables, in its FMU's order} of
        ``descriptions`` ({component: model variables}, in the system's order); a
        UsageError names a pattern that selects nothing."""
        patterns = self.shown()
        used = set()
        chosen = {}
        for component, variables in descriptions.items():
            names = []
            for var in variables:
                if not _selectable(var):
                    continue
                hits = {p for p in patterns if _matches(p, component, var)}
                if hits:
                    names.append(var.name)
                    used |= hits
            chosen[component] = names
        for pattern in patterns if not self.default else ():   # (no outputs: time alone)
            if pattern not in used:
                raise UsageError(_nothing(pattern, descriptions))
        return chosen


class Rows:
    """How a run's rows are made of what its Selection chose. ``recorded``: each
    component's recorded variables (its outputs by default); where they are not its
    outputs as they are, ``extra``: those that are no outputs (inputs, locals,
    parameters), read by ``read[component]`` at each recorded point, after the point's
    inputs are set, and ``pick``: its columns' positions in its outputs' flat values
    followed by the extras' (an array's elements in its place), in the FMU's order.
    The master's two loops make the rows from these (stepper.py: pointers per column)."""

    def __init__(self, selection, components, outputs):
        self.recorded = dict(outputs) if selection.default else \
            selection.variables({n: list(c.variables.values())
                                 for n, c in components.items()})
        self.extra, self.read, self.pick = {}, {}, {}
        for name, c in components.items():
            names = self.recorded[name]
            if names == outputs[name]:
                continue
            extra = [n for n in names if n not in outputs[name]]
            at, position = {}, 0
            for n in outputs[name] + extra:           # (flat: outputs, then the others)
                at[n], position = position, position + size(c.variable(n))
            self.pick[name] = [i for n in names
                               for i in range(at[n], at[n] + size(c.variable(n)))]
            if extra:
                self.extra[name] = extra
                self.read[name] = c.reader(extra)

    def values(self, name, outputs):
        """A component's recorded values, from its outputs' values (a component in
        ``pick``); its others are read here."""
        read = self.read.get(name)
        if read is not None:
            outputs = list(outputs) + list(read())
        return [outputs[i] for i in self.pick[name]]


def _matches(pattern, component, var):
    if pattern in WORDS:
        return var.causality == pattern or var.variability == pattern
    name = f"{component}.{var.name}"
    return pattern == name or fnmatchcase(name, pattern)


def _nothing(pattern, descriptions):
    """The line of a pattern that selects nothing, with the names nearest to it."""
    if pattern == "independent":
        return ("--record independent: the independent variable is the time column, "
                "always recorded first")
    if pattern in WORDS:
        what = "causality" if pattern in CAUSALITIES else "variability"
        return f"--record {pattern}: no FMU of the system has a variable of {what} {pattern}"
    names = [f"{c}.{v.name}" for c, variables in descriptions.items()
             for v in variables if _selectable(v)]
    component, dot, rest = pattern.partition(".")
    near = []
    if dot and component not in descriptions and not any(c in component for c in "*?["):
        near = [f"{c}.{rest}" for c in get_close_matches(component, list(descriptions),
                                                           n=2, cutoff=0.5)]   # misspelt
    near = near or get_close_matches(pattern, names + list(WORDS), n=3, cutoff=0.6)
    hint = (f"; did you mean {' or '.join(near)}?" if near else
            f"; the system's components are {', '.join(descriptions)} "
            f"(COMPONENT.VARIABLE, wildcards * ? [...], or one of {', '.join(WORDS)})")
    return f"--record {pattern}: selects no variable of the system{hint}"
