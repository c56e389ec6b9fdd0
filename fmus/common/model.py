"""What every block model shares: parameter checks and a full snapshot of its state.

A block model is a plain class that knows nothing of FMI. Its parameters are attributes
of ``self.p`` (an instance of the block's ``Parameters`` class); everything that evolves
lives in ordinary attributes. ``snapshot``/``restore`` walk that object graph, so the FMU
state (fmi2GetFMUstate) holds the *internal* states too: integrators, compensators,
filters and previous samples, not only the variables the FMU exposes.
"""

class ParameterError(ValueError):
    """A parameter value outside its valid range; names the parameter."""

    def __init__(self, name, value, rule, message=None):
        super().__init__(message or f"parameter '{name}' = {value!r} is invalid: {rule}")
        self.name = name


def require_positive(p, *names):
    for name in names:
        value = getattr(p, name)
        if not value > 0:
            raise ParameterError(name, value, "must be > 0")


def require_non_negative(p, *names):
    for name in names:
        value = getattr(p, name)
        if not value >= 0:
            raise ParameterError(name, value, "must be >= 0")


def require_ordered(p, low, high):
    lo, hi = getattr(p, low), getattr(p, high)
    if not lo < hi:
        raise ParameterError(high, hi, None, f"parameters '{low}' = {lo!r} and '{high}' = "
                             f"{hi!r} are out of order: {low} must be below {high}")


class Parameters:
    """Base of the per-block parameter sets: class attributes are the defaults."""

    def __init__(self, **values):
        for name in self.names():
            setattr(self, name, getattr(type(self), name))
        for name, value in values.items():
            if name not in self.names():
                raise AttributeError(f"{type(self).__name__} has no parameter '{name}'")
            setattr(self, name, value)

    @classmethod
    def names(cls):
        return [n for n, v in vars(cls).items()
                if not n.startswith("_") and isinstance(v, (bool, int, float))]


class Block:
    """Base of the block models: a parameter set ``p`` and a restorable state."""

    Parameters = Parameters

    def __init__(self, **parameters):
        self.p = self.Parameters(**parameters)

    def set_input(self, name, value):
        setattr(self, name, value)

    def validate(self):
        """Raise ParameterError for a parameter out of range (checked by each block)."""

    def snapshot(self):
        """A JSON-serialisable copy of everything that evolves or was set."""
        return _export(self)

    def restore(self, state):
        _import(self, state)


def _export(obj):
    out = {}
    for name, value in vars(obj).items():
        if isinstance(value, (bool, int, float, str)) or value is None:
            out[name] = value
        elif isinstance(value, (list, tuple)):
            out[name] = list(value)
        else:
            out[name] = {"__object__": _export(value)}
    return out


def _import(obj, state):
    for name, value in state.items():
        if isinstance(value, dict) and "__object__" in value:
            _import(getattr(obj, name), value["__object__"])
        elif isinstance(getattr(obj, name, None), tuple):
            setattr(obj, name, tuple(value))
        else:
            setattr(obj, name, value)

