"""The kinds of value a run's option takes, each one class with one job: turn what a
user gave (a spec file's value, an API keyword) into the one form the run spec holds,
or refuse it in one line naming the key.

The forms held are immutable (tuples, ``Frozen`` mappings) and plain enough for JSON and
TOML, so that a spec written into summary.json reads back as the spec that ran.
"""
import numbers

from ..errors import UsageError


class Frozen(dict):
    """A dict that cannot be changed once made (a run spec's mappings); it pickles (a
    worker receives it) and writes as JSON as a dict does."""

    def _refused(self, *args, **kwargs):
        raise TypeError("a run spec's mapping cannot be changed: make another spec "
                        "(dataclasses.replace)")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _refused
    __ior__ = _refused

    def __reduce__(self):
        return (Frozen, (dict(self),))

    def __hash__(self):
        return hash(tuple(self.items()))


def _name(value):
    return type(value).__name__


class Kind:
    """One kind of value; ``text`` says it in the documentation's table."""
    text = "a value"

    def held(self, value, key, ranged=True):
        """The value as the spec holds it, or a UsageError naming ``key``; ``ranged``:
        also refuse a value of the right type out of its range (a file's; the API's
        and the command line's are checked where they are used, in the options'
        words)."""
        raise NotImplementedError

    def command_line(self):
        """How argparse takes an option of this kind (its keywords): here one text."""
        return {}

    def wrong(self, value, key):
        return UsageError(f"{key}: expected {self.text}, got {value!r} ({_name(value)})")


class Flag(Kind):
    text = "true or false"

    def command_line(self):
        return {"action": "store_true"}

    def held(self, value, key, ranged=True):
        if not isinstance(value, bool):
            raise self.wrong(value, key)
        return value


class OptionalFlag(Flag):
    text = "true, false or none (the system's own)"

    def held(self, value, key, ranged=True):
        return None if value is None else super().held(value, key)


class Number(Kind):
    """A real number; ``positive``: > 0, ``at_least``: the least it may be (None: any)."""

    def __init__(self, optional=True, positive=False, at_least=None):
        self.optional, self.positive, self.at_least = optional, positive, at_least
        bound = " > 0" if positive else f" >= {at_least:g}" if at_least is not None else ""
        self.text = f"a number{bound}" + (" or none" if optional else "")

    def command_line(self):
        return {"type": float}

    def held(self, value, key, ranged=True):
        if value is None and self.optional:
            return None
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise self.wrong(value, key)
        value = float(value)
        if not ranged:
            return value
        if self.positive and not value > 0:
            raise UsageError(f"{key} must be positive, got {value:g}")
        if self.at_least is not None and not value >= self.at_least:
            raise UsageError(f"{key} must be at least {self.at_least:g}, got {value:g}")
        return value


class Integer(Kind):
    def __init__(self, optional=True, low=None, high=None):
        self.optional, self.low, self.high = optional, low, high
        bound = (f" from {low} to {high}" if low is not None and high is not None else
                 f" >= {low}" if low is not None else "")
        self.text = f"a whole number{bound}" + (" or none" if optional else "")

    def command_line(self):
        return {"type": int}

    def held(self, value, key, ranged=True):
        if value is None and self.optional:
            return None
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise self.wrong(value, key)
        value = int(value)
        if ranged and ((self.low is not None and value < self.low) or
                       (self.high is not None and value > self.high)):
            raise UsageError(f"{key} must be {self.text.split(' ', 3)[3]}, got {value}")
        return value


class Choice(Kind):
    def __init__(self, *choices, optional=False):
        self.choices, self.optional = choices, optional
        self.text = "one of " + ", ".join(map(str, choices)) + (" or none" if optional else "")

    def command_line(self):
        return {"choices": self.choices}

    def held(self, value, key, ranged=True):
        if value is None and self.optional:
            return None
        if not ranged:
            return value
        if isinstance(value, bool) or value not in self.choices:
            raise UsageError(f"{key}: {value!r} is not {self.text}")
        return value


class Text(Kind):
    text = "a text or none"

    def held(self, value, key, ranged=True):
        if value is None:
            return None
        if not isinstance(value, str):
            raise self.wrong(value, key)
        return value


class Path(Text):
    """A file's path: held as given (``absolute`` in summary.json, run.py)."""
    text = "a path or none"

    def held(self, value, key, ranged=True):
        import os
        return super().held(os.fspath(value) if isinstance(value, os.PathLike) else value, key)


class Names(Kind):
    """Names: a list of texts, or one text of names separated by commas."""
    text = "a list of names (or one text, NAME,NAME)"

    def __init__(self, split=True):
        self.split = split

    def held(self, value, key, ranged=True):
        if value is None:
            return ()
        if isinstance(value, str):
            value = [n for n in value.split(",") if n.strip()] if self.split else [value]
        if not isinstance(value, (list, tuple)) or \
                not all(isinstance(n, str) for n in value):
            raise self.wrong(value, key)
        return tuple(n.strip() if self.split else n for n in value)


class Patterns(Names):
    text = "a list of patterns"

    def __init__(self):
        super().__init__(split=False)

    def command_line(self):
        return {"action": "append", "default": []}        # (repeatable)


class Groups(Kind):
    """Groups of names: a list of lists of names, or of NAME,NAME texts."""
    text = "a list of groups, each a list of names or one NAME,NAME text"

    def command_line(self):
        return {"action": "append", "default": []}        # (repeatable)

    def held(self, value, key, ranged=True):
        if value is None:
            return ()
        if not isinstance(value, (list, tuple)):
            raise self.wrong(value, key)
        names = Names()
        return tuple(names.held(group, key) for group in value)


class Table(Kind):
    """A mapping of names to values of one kind (``of``; None: a number, a text or
    true/false, a value set)."""

    def __init__(self, of=None, text="a table of NAME = VALUE"):
        self.of, self.text = of, text

    def command_line(self):
        return {"action": "append", "default": []}        # (repeatable)

    def held(self, value, key, ranged=True):
        if value is None:
            return Frozen()
        if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
            raise self.wrong(value, key)
        out = {}
        for name, item in value.items():
            if self.of is not None:
                item = self.of.held(item, f"{key} {name}", ranged)
            elif isinstance(item, (list, tuple, dict)) or item is None:
                raise UsageError(f"{key} {name}: expected a number, a text or true/false, "
                                 f"got {item!r}")
            elif not isinstance(item, (bool, str)):     # (numpy's numbers: plain ones)
                item = int(item) if isinstance(item, numbers.Integral) else \
                    float(item) if isinstance(item, numbers.Real) else str(item)
            out[name] = item
        return Frozen(out)


class Ticks(Kind):
    """Ticks of triggered input clocks: {NAME: {CLOCK: [T, ...]}} or {"NAME.CLOCK": [T,
    ...]} (both held as the first)."""
    text = 'a table {NAME = {CLOCK = [T, ...]}} or {"NAME.CLOCK" = [T, ...]}'

    def command_line(self):
        return {"action": "append", "default": []}        # (repeatable)

    def held(self, value, key, ranged=True):
        if value is None:
            return Frozen()
        if not isinstance(value, dict):
            raise self.wrong(value, key)
        out = {}
        for name, clocks in value.items():
            if not isinstance(name, str):
                raise self.wrong(value, key)
            if isinstance(clocks, (list, tuple)):
                component, dot, clock = name.rpartition(".")
                if not dot or not component or not clock:
                    raise UsageError(f"{key} {name!r}: a list of times belongs to a clock, "
                                     "NAME.CLOCK, or give {NAME: {CLOCK: [T, ...]}}")
                clocks = {clock: clocks}
                name = component
            if not isinstance(clocks, dict):
                raise UsageError(f"{key} {name}: expected {{CLOCK: [T, ...]}}, got "
                                 f"{clocks!r} ({_name(clocks)})")
            for clock, times in clocks.items():
                if not isinstance(times, (list, tuple)) or not all(
                        isinstance(t, numbers.Real) and not isinstance(t, bool) for t in times):
                    raise UsageError(f"{key} {name}.{clock}: expected a list of times in "
                                     f"seconds, got {times!r}")
                held = out.setdefault(name, {})
                held[clock] = held.get(clock, ()) + tuple(float(t) for t in times)
        return Frozen({n: Frozen(c) for n, c in out.items()})
