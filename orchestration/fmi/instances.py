"""An instance of any FMU the master runs: a co-simulation Component, or an
ExchangeComponent (exchange.py) for an FMU that offers model exchange only."""
import contextlib

from .component import Component, load_model_description
from .exchange import ExchangeComponent
from .standards import interface


def make_component(name, path, model_description=None):
    """The component for the FMU's interface the master drives (standards.interface)."""
    md = model_description or load_model_description(path, name)
    kind = ExchangeComponent if interface(md) == "model exchange" else Component
    return kind(name, path, md)


@contextlib.contextmanager
def initialised(name, path, model_description=None, stop_time=None, parameters=None):
    """One instance, instantiated, its parameters set and initialised; freed afterwards."""
    with make_component(name, path, model_description) as c:
        c.instantiate()
        for variable, value in (parameters or {}).items():
            c.set(variable, value)
        c.setup(0.0, stop_time)
        c.exit_initialization()
        yield c
