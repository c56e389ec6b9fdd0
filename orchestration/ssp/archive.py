"""SSP archives out (SSP 1.0, which every SSP 2.0 reader reads) and in (SSP 1.0 and 2.0):
the whole system, FMUs, parameter values and experiment.

Written the way strict readers expect: the prefixes ``ssd:``, ``ssc:``, ``ssv:``; every
connector of a connection, and every bound parameter, declared in its component's
``ssd:Connectors`` with its type; the parameter values in ``resources/parameters.ssv``,
bound at the system level (names ``component.variable``); the DefaultExperiment with the
mission's stop time and the communication step twice, once as the Open Simulation Platform
(libcosim) reads it, ``osp:FixedStepAlgorithm baseStepSize`` in a
``com.opensimulationplatform`` annotation of the DefaultExperiment, and once as
OMSimulator needs it to run the archive at all, ``oms:FixedStepMaster stepSize`` in an
``org.openmodelica`` annotation of the system; names are identifiers (OMSimulator refuses
others).
"""
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from fmpy.ssp.ssd import read_ssd          # (its SSP 1.0 schema checks what we write)

from ..version import __version__
from ..fmi.values import kind as value_kind, unsupported
from ..fmi import bounded
from ..system.ssd import SsdError, read_structure
from ..system.system import System, SystemDescriptionError, connections_of
from .parameter_set import element, value_element, xml

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
OSP_ANNOTATION = "com.opensimulationplatform"
OMS_ANNOTATION = "org.openmodelica"
ARCHIVE_NAME = "heli_cosim"
# OMSimulator's rule for model, system and component names (ComRef.cpp, re_ident)
IDENTIFIER = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
PARAMETERS = "resources/parameters.ssv"
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def _q(tag):
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def _sub(parent, tag, **attributes):
    return ET.SubElement(parent, _q(tag), {k: str(v) for k, v in attributes.items()})


@dataclass
class Experiment:
    start_time: float = 0.0
    stop_time: float = None
    step_size: float = None


# -- writing ----------------------------------------------------------------------------

# FMI 3.0 kinds as SSP 1.0 writes their values (it has no type of their own)
SSP1_VALUE = {"Float32": "Real", "Int8": "Integer", "UInt8": "Integer", "Int16": "Integer",
              "UInt16": "Integer", "UInt32": "Integer", "Int64": "Integer", "UInt64": "Integer",
              "Enumeration": "Integer"}


def _typed_value(parent, prefix, var, value):
    """<ssv:Real value=..> or <ssc:Real/> style element of the variable's type. SSP 1.0
    has no FMI 3.0 type of its own: such a connector is written untyped (SSP 1.0 allows
    it), a value as an ssv:Real or ssv:Integer that holds it exactly (an integer beyond
    32 bits is refused), Binary as hex; arrays are not written."""
    kind = value_kind(var)                 # FMI 3.0's Float64 is an ssc:Real, ...
    if kind is None or getattr(var, "dimensions", None):
        raise SystemDescriptionError(f"{var.name}: {unsupported(var) or 'an array'}: "
                                     "export-ssp writes SSP 1.0, which has no such value")
    if value is None:
        return None if kind in SSP1_VALUE and kind != "Enumeration" else \
            _sub(parent, f"{prefix}:{SSP1_VALUE.get(kind, kind)}")
    kind = SSP1_VALUE.get(kind, kind)
    if kind == "Integer" and not -2**31 <= int(value) < 2**31:
        raise SystemDescriptionError(f"{var.name}: the {var.type} value {value} does not fit "
                                     "SSP 1.0's 32-bit ssv:Integer")
    return value_element(parent, prefix, kind, value)


def system_structure(system, sources, experiment, name=ARCHIVE_NAME):
    """The SystemStructure.ssd element tree of a system whose FMUs lie at ``sources``."""
    for what in (name, *system.components):
        if not IDENTIFIER.match(what):
            raise SystemDescriptionError(
                f"'{what}' is not a valid name for an SSP archive's model or "
                "component (a letter, then letters, digits or _)")
    root = ET.Element(_q("ssd:SystemStructureDescription"), version="1.0", name=name,
                      generationTool=f"heli-cosim {__version__}")
    sys_el = _sub(root, "ssd:System", name="helicopter",
                  description="Liu, Xi, Zhong 2014: hierarchical control loop")
    if any(system.parameters.values()):          # (schema order: before the Elements)
        bindings = _sub(sys_el, "ssd:ParameterBindings")
        _sub(bindings, "ssd:ParameterBinding", source=PARAMETERS,
             type="application/x-ssp-parameter-set")
    elements = _sub(sys_el, "ssd:Elements")
    for component in system.components:
        md = system.description(component)
        variables = {v.name: v for v in md.modelVariables}
        comp_el = _sub(elements, "ssd:Component", name=component, source=sources[component],
                       type="application/x-fmu-sharedlibrary")
        if system.implementation(component) == "ScheduledExecution":
            raise SystemDescriptionError(
                f"{component}: implementation=\"ScheduledExecution\" is SSP 2.0's; "
                "export-ssp writes SSP 1.0 (give the interface to the run of the archive, "
                "--implementation)")
        if system.implementation(component) != "any":
            comp_el.set("implementation", system.implementation(component))
        connectors = _sub(comp_el, "ssd:Connectors")
        if component in system.step_sizes:        # (multi-rate: OSP's step size hint)
            hint = _sub(_sub(comp_el, "ssd:Annotations"), "ssc:Annotation",
                        type=OSP_ANNOTATION)
            _sub(hint, "osp:StepSizeHint", value=repr(float(system.step_sizes[component])))
        bound = system.parameters.get(component, {})
        clocked = {(c.source, c.output) for c in system.connections} | \
            {(c.target, c.input) for c in system.connections}
        for var in md.modelVariables:
            if var.type == "Clock":          # (SSP 1.0 has no clock connectors: an input
                if (component, var.name) in clocked:     # clock ticks by itself, a clock
                    raise SystemDescriptionError(        # connection is SSP 2.0's)
                        f"{component}.{var.name}: a clock connection; export-ssp writes "
                        "SSP 1.0, which has no clock connectors")
                continue
            if var.causality in ("input", "output") or var.name in bound:
                kind = var.causality if var.causality in ("input", "output") else "parameter"
                connector = _sub(connectors, "ssd:Connector", name=var.name, kind=kind)
                _typed_value(connector, "ssc", var, None)
        for var_name in bound:
            if var_name not in variables:
                raise SystemDescriptionError(f"{component}: no variable '{var_name}' to bind")
    connections = _sub(sys_el, "ssd:Connections") if system.connections else None
    for c in system.connections:
        _sub(connections, "ssd:Connection", startElement=c.source, startConnector=c.output,
             endElement=c.target, endConnector=c.input)
    # OMSimulator types a system only from its own annotation, the first of the system's
    # (Model.cpp), and takes the step from it, not from its command line.
    oms = _sub(_sub(_sub(_sub(sys_el, "ssd:Annotations"), "ssc:Annotation", type=OMS_ANNOTATION),
                    "oms:Annotations"), "oms:SimulationInformation")
    _sub(oms, "oms:FixedStepMaster", description="oms-ma", stepSize=repr(experiment.step_size),
         absoluteTolerance="0.0001", relativeTolerance="0.0001")
    default = _sub(root, "ssd:DefaultExperiment", startTime=repr(experiment.start_time),
                   stopTime=repr(experiment.stop_time))
    annotation = _sub(_sub(default, "ssd:Annotations"), "ssc:Annotation", type=OSP_ANNOTATION)
    _sub(_sub(annotation, "osp:Algorithm"), "osp:FixedStepAlgorithm",
         baseStepSize=repr(experiment.step_size))
    return root


def parameter_values(system):
    """The archive's ssv:ParameterSet of the system's values set, each typed by its
    variable (a parameter set of our own, written as ``write`` writes one)."""
    variables = {c: {v.name: v for v in system.description(c).modelVariables}
                 for c in system.parameters}
    return element(system.parameters, ARCHIVE_NAME,
                   lambda p, c, name, value: _typed_value(p, "ssv", variables[c][name], value))


def export_ssp(system, out_path, experiment):
    """Write a self-contained SSP 1.0 archive of the system; returns its path."""
    system.check()
    changed = [str(c) for c in system.connections if c.transformation is not None]
    if changed:
        raise SystemDescriptionError(f"export-ssp writes connections as they are; these "
                                     f"change their values on the way: {', '.join(changed)}")
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    sources, used = {}, set()
    for component, path in system.components.items():
        name = Path(path).name
        if name in used:                         # two components, two files of one name
            name = f"{component}_{name}"
        used.add(name)
        sources[component] = f"resources/{name}"
    partial = out_path.with_name(f".{out_path.name}.partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", xml(system_structure(system, sources, experiment)))
        if any(system.parameters.values()):
            z.writestr(PARAMETERS, xml(parameter_values(system)))
        for component, path in system.components.items():
            z.write(path, sources[component])
    try:                                     # what we write, a strict reader must accept
        read_ssd(str(partial), validate=True)
    except Exception as error:
        partial.unlink()
        raise SystemDescriptionError(
            f"{out_path}: the archive written fails SSP validation: "
            f"{' '.join(str(error).split())}") from None
    partial.replace(out_path)
    return out_path


# -- reading ----------------------------------------------------------------------------

def read_ssp(path, workdir, ssd_name=None):
    """System and Experiment of an SSP archive (its FMUs extracted into workdir), of an
    unpacked archive folder or of a bare .ssd (their FMUs used where they are, relative
    to the SSD: ``../fmi2/X.fmu`` beside the folder too, as libcosim reads them);
    ``ssd_name``: an SSD of the archive other than SystemStructure.ssd. Everything the
    SSD says is carried out or refused in one line (ssd.read_structure)."""
    path = Path(path)
    if not path.exists():
        raise SystemDescriptionError(f"SSP archive not found: {path}")
    on_disk = path.is_dir() or path.suffix.lower() == ".ssd"
    if not on_disk and not zipfile.is_zipfile(path):
        raise SystemDescriptionError(f"{path}: not an SSP archive (not a zip file)")
    try:
        structure = read_structure(path, ssd_name)   # its SSD, SSV, SSM read from the zip
    except SsdError as error:                     # the archive named before its SSD
        raise SsdError(f"{path.name}: {error}") from None
    root = path if path.is_dir() else path.parent if on_disk else Path(workdir)
    if not on_disk:                  # only the FMUs the components name, within the limit
        with zipfile.ZipFile(path) as z:
            present = set(z.namelist())
        wanted = sorted({s for s in structure.components.values() if s in present})
        bounded.extract(path, root, path.name, wanted)
    components = {}
    for name, source in structure.components.items():
        fmu = Path(os.path.normpath(root / source))
        if not fmu.is_file():
            raise SystemDescriptionError(
                f"{path}: component '{name}': {source} is not "
                + (f"found ({fmu})" if on_disk else "in the archive"))
        components[name] = fmu
    e = structure.experiment
    system = System(components, connections_of(structure), structure.parameters,
                    dict(structure.implementations), step_sizes=dict(structure.step_sizes),
                    together=list(structure.together), replaced=list(structure.replaced))
    system.structure = structure
    return system, Experiment(e.start_time, e.stop_time, e.step_size)


class OpenedSSP:
    """``with OpenedSSP(path) as (system, experiment):`` FMUs extracted for the run."""

    def __init__(self, path, ssd_name=None):
        self.path, self.ssd_name = path, ssd_name
        self._tmp = None

    def __enter__(self):
        self._tmp = tempfile.mkdtemp(prefix="heli_cosim_ssp_")
        try:
            return read_ssp(self.path, self._tmp, self.ssd_name)
        except BaseException:
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise

    def __exit__(self, *exc):
        bounded.remove_tree(self._tmp)
