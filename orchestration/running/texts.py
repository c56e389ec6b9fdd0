"""The command line's spellings of a run spec's values, read into the form the spec holds:
``--set C.V=X`` texts into {"C.V": "X"}, ``--replace C=PATH``, ``--implementation
C=KIND``, ``--tick C.CLOCK=T,T``, ``--solve-together A,B``. One door, so that a text
misspelt is one line naming the option and the text, as before there was a spec."""
from ..errors import UsageError


def parameters(texts):
    out = {}
    for text in texts or ():
        name, sep, value = text.partition("=")
        component, dot, variable = name.partition(".")
        if not (sep and dot and component and variable):
            raise UsageError(f"--set '{text}': expected COMPONENT.VARIABLE=VALUE")
        out[name] = value
    return out


def replacements(texts):
    out = {}
    for text in texts or ():
        name, sep, value = text.partition("=")
        if not (sep and name and value):
            raise UsageError(f"--replace '{text}': expected COMPONENT=PATH.fmu")
        out[name] = value
    return out


def implementations(texts):
    return {name.strip(): kind.strip() for name, _, kind in
            (text.partition("=") for text in texts or ())}


def ticks(texts):
    out = {}
    for text in texts or ():
        where, _, times = text.partition("=")
        name, dot, clock = where.rpartition(".")
        try:
            values = [float(t) for t in times.split(",") if t.strip()]
        except ValueError:
            values = None
        if values is None or not dot or not name or not clock:
            raise UsageError(f"--tick {text}: NAME.CLOCK=T[,T...], times in seconds")
        out.setdefault(name, {}).setdefault(clock, []).extend(values)
    return out


def groups(texts):
    return [tuple(n.strip() for n in text.split(",") if n.strip()) for text in texts or ()]
