"""An instance of any FMU the master runs: a co-simulation Component, an
ExchangeComponent (exchange.py) for the FMU's model-exchange interface, or a
ScheduledComponent (scheduled.py) for its scheduled execution."""
import contextlib

from .component import Component
from .failures import ComponentError, IgnoredValueError
from .model_description import load_model_description
from .exchange import ExchangeComponent
from .scheduled import ScheduledComponent
from .standards import IMPLEMENTATIONS, interface, offered


def chosen_interface(name, path, model_description, implementation="any"):
    """The interface the component runs (standards.interface), or a ComponentError naming
    the component, the FMU, what was asked and what the FMU offers."""
    chosen = interface(model_description, implementation)
    if chosen is None:
        raise ComponentError(
            f"{name}: implementation=\"{implementation}\" asks for "
            f"{IMPLEMENTATIONS[implementation]}; the FMU {getattr(path, 'name', path)} "
            f"offers {' and '.join(offered(model_description)) or 'neither interface'}")
    return chosen


def make_component(name, path, model_description=None, implementation="any"):
    """The component for the FMU's interface that ``implementation`` chooses ("any",
    "CoSimulation", "ModelExchange": standards.IMPLEMENTATIONS)."""
    md = model_description or load_model_description(path, name)
    chosen = chosen_interface(name, path, md, implementation)
    kind = {"model exchange": ExchangeComponent,
            "scheduled execution": ScheduledComponent}.get(chosen, Component)
    return kind(name, path, md)


@contextlib.contextmanager
def initialised(name, path, model_description=None, stop_time=None, parameters=None):
    """One instance, instantiated, its parameters set, initialised and checked (a value it
    does not hold raises IgnoredValueError); freed afterwards."""
    with make_component(name, path, model_description) as c:
        c.instantiate()
        c.start(0.0, stop_time, parameters)
        c.exit_initialization()
        ignored = c.ignored()
        if ignored:
            raise IgnoredValueError(ignored)
        yield c
