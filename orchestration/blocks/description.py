"""modelDescription.xml of our Python FMUs, completed from the blocks' declarations.

pythonfmu (FMI 2.0) and pythonfmu3 (FMI 3.0) write a description with the variables and
value references only. Both standards' descriptions are completed here from the same
facade (fmus/<block>/fmu.py): units (UnitDefinitions) on every physical variable, a
description on every variable, a DefaultExperiment, output dependencies and the initial
unknowns with theirs. FMI 2.0 names variables by index in its ModelStructure, FMI 3.0 by
value reference; the dependencies are the same.

A block with continuous states (the plant) declares its model-exchange interface where
its FMU serves it (``model_exchange_parts``): each state's derivative variable
``der(<state>)`` with its ``derivative`` attribute, the Derivatives (FMI 2.0) or
ContinuousStateDerivative and EventIndicator elements (FMI 3.0) of the ModelStructure,
and the outputs' dependencies on the states they are computed from.
"""
import importlib
import importlib.util
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from ..version import __version__
from ..building.toolchain import BuildError
from ..fmus.common.facade import TIME, TIME_UNIT     # FMI 3.0's independent variable
from ..fmus.common.facade import has_model_exchange, output_states, state_derivatives

# unit -> SI base-unit exponents (BaseUnit attributes, the same in FMI 2.0 and 3.0)
UNITS = {
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
    "s": {"s": 1},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "rad/(s2.V)": {"rad": 1, "kg": -1, "m": -2, "s": 1, "A": 1},
}

# The Python FMUs carry the one binary we run them with (x86_64 Linux, our launcher over
# pythonfmu's); they say so, and where the portable ones are.
PYTHON_ONLY_NOTE = (" This Python FMU runs on x86_64 Linux with the CPython it was built for;"
                    " the native FMUs of the same block (heli-cosim build --native) run on"
                    " Windows, ARM and x86 Linux.")

# Every block's DefaultExperiment: the square mission (200 s) at the master's 10 ms step.
DEFAULT_EXPERIMENT = {"startTime": "0", "stopTime": "200", "stepSize": "0.01"}


def add_unit(units, name):
    """A UnitDefinitions element gets the Unit ``name`` (from UNITS) unless it has it."""
    if all(unit.get("name") != name for unit in units.findall("Unit")):
        ET.SubElement(ET.SubElement(units, "Unit", name=name), "BaseUnit",
                      {k: str(v) for k, v in UNITS[name].items()})


def complete_model_description(xml_bytes, facade, exchange=False):
    """The description pythonfmu or pythonfmu3 wrote, completed (FMI 2.0 §2.2.8,
    FMI 3.0 §2.4.8); ``exchange``: the FMU serves model exchange (python_fmus
    model_exchange_served), so it is declared (FMI 2.0: by us, pythonfmu 0.7 knows
    none)."""
    root = ET.fromstring(xml_bytes)
    fmi3 = root.get("fmiVersion", "").startswith("3")
    tool = f"PythonFMU3 {packager_version('pythonfmu3')}" if fmi3 else \
        f"PythonFMU {packager_version('pythonfmu')}"
    root.set("generationTool", f"heli-cosim {__version__} ({tool})")
    root.set("version", __version__)
    root.set("description", (root.get("description") or "") + PYTHON_ONLY_NOTE)
    if fmi3:
        # pythonfmu3 0.3.4 writes the last of its common options' values here (false);
        # our blocks take any positive communication step, as their FMI 2.0 builds say.
        root.find("CoSimulation").set("canHandleVariableCommunicationStepSize", "true")
    if exchange and fmi3:
        # (the same defect: its completedIntegratorStep does nothing, so it is not needed)
        root.find("ModelExchange").set("needsCompletedIntegratorStep", "false")
    declared = {v.name: v for v in (*facade.inputs, *facade.outputs, *facade.parameters,
                                    *state_derivatives(facade), *facade.indicators)}
    variables = list(root.find("ModelVariables"))
    if fmi3:
        key = {sv.get("name"): sv.get("valueReference") for sv in variables}
    else:
        key = {sv.get("name"): str(i + 1) for i, sv in enumerate(variables)}

    used_units = []
    model = facade.model_class()
    for sv in variables:
        if fmi3 and sv.get("name") == TIME:
            sv.set("unit", TIME_UNIT)
            if TIME_UNIT not in used_units:
                used_units.append(TIME_UNIT)
            continue
        decl = declared.get(sv.get("name"))
        if decl is None:
            raise BuildError(f"{facade.__name__}: variable '{sv.get('name')}' is not declared")
        sv.set("description", decl.description)
        _exact_start(sv if fmi3 else sv.find("Real"), sv, model)
        if decl.unit:
            if decl.unit not in UNITS:
                raise BuildError(f"{facade.__name__}.{decl.name}: unit '{decl.unit}' "
                                 "has no UnitDefinition")
            real = sv if fmi3 and sv.tag == "Float64" else sv.find("Real")
            if real is None:
                raise BuildError(f"{facade.__name__}.{decl.name}: a unit needs a real type")
            real.set("unit", decl.unit)
            if decl.unit not in used_units:
                used_units.append(decl.unit)

    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    units = ET.Element("UnitDefinitions")
    for unit in used_units:
        add_unit(units, unit)
    position = list(root).index(root.find("CoSimulation")) + 1
    root.insert(position, units)
    _set_default_experiment(root)
    _write_structure(root.find("ModelStructure"), facade, key, fmi3)
    if exchange:
        (add_model_exchange3 if fmi3 else add_model_exchange)(root, facade)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _exact_start(real, sv, model):
    """A real start value that reads back as the model's own default: pythonfmu writes
    "%.16g", which lost the last digit of e.g. pitch_max = 85° (1.48352986419518 for
    1.4835298641951802), so a tool starting from the description, or a native block
    generated from it, ran with another stop."""
    if real is None or real.tag not in ("Real", "Float64") or real.get("start") is None:
        return
    name = sv.get("name")
    owner = model.p if sv.get("causality") == "parameter" else model
    real.set("start", repr(float(getattr(owner, name))))


def _write_structure(structure, facade, key, fmi3, exchange=False):
    """Outputs with the inputs they depend on directly (``exchange``: and the states they
    are computed from); the initial unknowns, which in initialisation mode may depend on
    the parameters too; ``exchange``: the state derivatives and event indicators."""
    parameters = [key[p.name] for p in facade.parameters]
    structure.clear()
    if fmi3:
        outputs = derivatives = initial = structure
        output_tag, derivative_tag, initial_tag = ("Output", "ContinuousStateDerivative",
                                                   "InitialUnknown")
        attribute = "valueReference"
    else:
        outputs = ET.SubElement(structure, "Outputs")
        derivatives = ET.SubElement(structure, "Derivatives") if exchange else None
        initial = ET.SubElement(structure, "InitialUnknowns")
        output_tag = derivative_tag = initial_tag = "Unknown"
        attribute = "index"
    ordered = sorted(facade.outputs, key=lambda o: int(key[o.name]))

    def knowns(out, states=()):
        return sorted((key[name] for name in (*out.depends_on, *states)), key=int)
    for out in ordered:
        states = output_states(facade, out) if exchange else ()
        ET.SubElement(outputs, output_tag, {attribute: key[out.name],
                                            "dependencies": " ".join(knowns(out, states))})
    # (a derivative depends on the inputs and on several states: no dependencies
    # attribute, which says "on every known")
    rates = [key[d.name] for d in state_derivatives(facade)] if exchange else []
    for rate in rates:
        ET.SubElement(derivatives, derivative_tag, {attribute: rate})
    for out in ordered:           # (FMI 3.0: every Output before the first InitialUnknown)
        ET.SubElement(initial, initial_tag, {
            attribute: key[out.name],
            "dependencies": " ".join(sorted(knowns(out) + parameters, key=int))})
    for rate in rates:
        ET.SubElement(initial, initial_tag, {attribute: rate})
    if fmi3 and exchange:
        for indicator in facade.indicators:
            ET.SubElement(structure, "EventIndicator", valueReference=key[indicator.name])


def mark_derivatives(root, facade, key, fmi3):
    """Each state's derivative variable names its state (FMI 2.0 by index, on its Real;
    FMI 3.0 by value reference)."""
    variables = {sv.get("name"): sv for sv in root.find("ModelVariables")}
    for state, rate in zip(facade.continuous_states, state_derivatives(facade)):
        sv = variables[rate.name]
        (sv if fmi3 else sv.find("Real")).set("derivative", key[state])


def _set_default_experiment(root):
    """The DefaultExperiment (FMI 2.0 §2.2.5, FMI 3.0 §2.4.6) in its place in the schema's
    order: before VendorAnnotations and ModelVariables, after UnitDefinitions,
    TypeDefinitions and LogCategories. Importing tools take their start, step and stop
    time from it."""
    for old in root.findall("DefaultExperiment"):
        root.remove(old)
    after = next(c for c in root if c.tag in ("VendorAnnotations", "ModelVariables"))
    root.insert(list(root).index(after), ET.Element("DefaultExperiment", DEFAULT_EXPERIMENT))


def packager_version(name):
    """pythonfmu's or pythonfmu3's __version__, which their __init__ takes from their
    _version.py: read from that file where the package is not imported yet (importing
    it, ~20 ms each, is what a native run or a cache check would otherwise pay for a
    version string), else the module's."""
    module = sys.modules.get(name)
    if module is None:
        try:
            spec = importlib.util.find_spec(name)
            path = Path(spec.submodule_search_locations[0]) / "_version.py"
            namespace = {}
            exec(compile(path.read_text(), str(path), "exec"), namespace)
            return str(namespace["__version__"])
        except Exception:                     # (any layout but 0.7's and 0.3's: import it)
            pass
        module = importlib.import_module(name)
    return module.__version__


# FMI 2.0's attributes of <CoSimulation> that <ModelExchange> has not
_CO_SIMULATION_ONLY = ("canHandleVariableCommunicationStepSize", "canInterpolateInputs",
                       "maxOutputDerivativeOrder", "canRunAsynchronuously")


def add_model_exchange(root, facade):
    """An FMI 2.0 description completed as above, co-simulation only, made to declare
    model exchange as well, for a binary that serves it (the native blocks, our Python
    FMUs' launcher): <ModelExchange> with the capabilities and source files of its
    <CoSimulation> (no step events), the derivatives marked, the ModelStructure with its
    Derivatives and the outputs' dependencies on the states, the number of event
    indicators."""
    key = {sv.get("name"): str(i + 1) for i, sv in enumerate(root.find("ModelVariables"))}
    cs = root.find("CoSimulation")
    me = ET.Element("ModelExchange", {k: v for k, v in cs.attrib.items()
                                      if k not in _CO_SIMULATION_ONLY})
    me.set("completedIntegratorStepNotNeeded", "true")
    for files in cs.findall("SourceFiles"):
        me.append(ET.fromstring(ET.tostring(files)))
    root.insert(list(root).index(cs), me)
    _write_structure(root.find("ModelStructure"), facade, key, False, True)
    mark_derivatives(root, facade, key, False)
    root.set("numberOfEventIndicators", str(len(facade.indicators)))


def add_model_exchange3(root, facade):
    """The same for FMI 3.0, whose <ModelExchange> pythonfmu3 writes."""
    key = {sv.get("name"): sv.get("valueReference") for sv in root.find("ModelVariables")}
    _write_structure(root.find("ModelStructure"), facade, key, True, True)
    mark_derivatives(root, facade, key, True)
