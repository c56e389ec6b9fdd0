"""The modelDescriptions of a native block, FMI 2.0 and FMI 3.0 side by side, and the C
header (variables.h) its model.c is compiled with: all derived from the block's Python
FMU's completed description, so that connectors, parameters, defaults and units are
declared once (fmus/<block>/fmu.py).

FMI 2.0 Real, Integer, Boolean become Float64, Int32, Boolean in FMI 3.0; ModelStructure
names value references instead of indices; the source files go to
sources/buildDescription.xml.

A block with continuous states (the plant) declares model exchange beside co-simulation,
served by the same binary (fmi2Functions.c, fmi3Functions.c over the model's derivatives,
event indicators and event update): <ModelExchange>, its states' derivatives and event
indicators (description.add_model_exchange), and in its variables.h
HELI_MODEL_EXCHANGE with the numbers of states and event indicators.

The clocked FMI 3.0 description (``clocked=True``, the two controllers) is the same one
with one input Clock, ``sample`` (CLOCK_NAME, its value reference the one after time's),
of a fixed interval of 10 ms, clocking every input and output; the parameters stay
unclocked; co-simulation with event mode, model exchange and scheduled execution on the
same binary. Its variables.h defines HELI_CLOCKED, which compiles the same C files into
the clocked FMU.
"""
import xml.etree.ElementTree as ET
import zipfile

from ..fmus.common.facade import TIME, TIME_DESCRIPTION, TIME_UNIT
from ..version import __version__
from ..fmus.common.facade import has_model_exchange
from .description import PYTHON_ONLY_NOTE, add_model_exchange, add_unit
from .python_fmus import facade_class
from ..building.toolchain import BuildError


def native_description(block, python_fmu, guid, identifier, source_names, compiler_name):
    """The block's Python FMU's modelDescription, re-labelled for the native binary
    ``identifier`` compiled from the C files ``source_names`` by ``compiler_name``."""
    with zipfile.ZipFile(python_fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    root.set("guid", "{" + guid + "}")
    root.set("generationTool", f"heli-cosim {__version__} (native C, {compiler_name})")
    root.set("description", root.get("description").replace(PYTHON_ONLY_NOTE, "")
             + " Native C.")
    cs = root.find("CoSimulation")
    cs.attrib.clear()
    cs.attrib.update(modelIdentifier=identifier, needsExecutionTool="false",
                     canHandleVariableCommunicationStepSize="true",
                     canInterpolateInputs="false", canBeInstantiatedOnlyOncePerProcess="false",
                     canNotUseMemoryManagementFunctions="false", canGetAndSetFMUstate="true",
                     canSerializeFMUstate="true", providesDirectionalDerivative="false")
    files = ET.SubElement(cs, "SourceFiles")
    for name in source_names:
        ET.SubElement(files, "File", name=name)
    for python_only in root.findall("ModelExchange"):   # (the Python FMU's, its launcher's)
        root.remove(python_only)
    if has_model_exchange(facade_class(block)):
        add_model_exchange(root, facade_class(block))   # (the co-simulation's capabilities)
    return root


def c_name(name):
    """A variable's name as a C identifier: der(elevation_true) -> der_elevation_true."""
    return "".join(c if c.isalnum() or c == "_" else "_" for c in name).strip("_")


def _x_list(name, entries):
    return "\n".join([f"#define {name}(X)" + (" \\" if entries else ""),
                      " \\\n".join(entries)]).rstrip()


CLOCK_NAME = "sample"
CLOCK_INTERVAL = "0.01"          # s: the paper's sampling period, the master's step
CLOCK_DESCRIPTION = ("the controller's sampling clock: each activation takes a sample "
                     "of the inputs and advances the controller by one interval")


def clock_value_reference(root):
    """The value reference of the clocked description's input clock: the one after
    time's."""
    return time_value_reference(root) + 1


def variables_header(block, model_name, root, clocked=False):
    """variables.h: the value references and X-macro lists of model_interface.h, for the
    block whose Python model is ``model_name``; ``clocked``: with HELI_CLOCKED and the
    input clock (VR_SAMPLE, SAMPLE_NAME, SAMPLE_INTERVAL)."""
    lists = {key: [] for key in ("REAL_PARAMETERS", "INTEGER_PARAMETERS",
                                 "BOOLEAN_PARAMETERS", "REAL_INPUTS", "REAL_OUTPUTS")}
    refs = []
    for sv in root.find("ModelVariables").findall("ScalarVariable"):
        name, vr, causality = sv.get("name"), sv.get("valueReference"), sv.get("causality")
        refs.append(f"#define VR_{c_name(name)} {vr}u")
        kind = next(child.tag for child in sv)
        start = sv.find(kind).get("start")
        if causality == "output" and kind == "Real":
            lists["REAL_OUTPUTS"].append(f"    X({name}, {vr}u)")
        elif causality == "input" and kind == "Real":
            lists["REAL_INPUTS"].append(f"    X({name}, {vr}u, {float(start or 0)!r})")
        elif causality == "parameter" and kind == "Real":
            lists["REAL_PARAMETERS"].append(f"    X({name}, {vr}u, {float(start)!r})")
        elif causality == "parameter" and kind == "Integer":
            lists["INTEGER_PARAMETERS"].append(f"    X({name}, {vr}u, {int(start)})")
        elif causality == "parameter" and kind == "Boolean":
            lists["BOOLEAN_PARAMETERS"].append(
                f"    X({name}, {vr}u, {int(start.lower() in ('true', '1'))})")
        elif causality == "local" and kind == "Real" and root.find("ModelExchange") is not None:
            pass               # (a derivative or event indicator: the model's output function)
        else:
            raise BuildError(f"native {block}: variable '{name}' ({causality} {kind}) is "
                             "not a Real input or output, nor a Real, Integer or Boolean "
                             "parameter")
    return "\n".join([
        f"/* Generated by heli-cosim build --native from {model_name}'s "
        "modelDescription. */",
        "#ifndef HELI_VARIABLES_H", "#define HELI_VARIABLES_H",
        f'#define BLOCK_NAME "{model_name}"',
        f'#define MODEL_GUID "{root.get("guid")}"',
        *refs,
        "/* the independent variable of the FMI 3.0 description: the time */",
        f"#define VR_TIME {time_value_reference(root)}u",
        *(["/* model exchange: the model's continuous states and event indicators */",
           "#define HELI_MODEL_EXCHANGE 1",
           f"#define N_CONTINUOUS_STATES {len(root.find('ModelStructure/Derivatives'))}u",
           f"#define N_EVENT_INDICATORS {root.get('numberOfEventIndicators')}u"]
          if root.find("ModelExchange") is not None else []),
        *(["/* the clocked build: one input clock, clocking every input and output */",
           "#define HELI_CLOCKED 1",
           f"#define VR_SAMPLE {clock_value_reference(root)}u",
           f'#define SAMPLE_NAME "{CLOCK_NAME}"',
           f"#define SAMPLE_INTERVAL {CLOCK_INTERVAL}"] if clocked else []),
        *(_x_list(name, entries) for name, entries in lists.items()),
        "#endif", ""])


def time_value_reference(root):
    """The value reference an FMI 3.0 description gives its independent variable, time:
    the first one after the block's own."""
    return 1 + max(int(sv.get("valueReference"))
                   for sv in root.find("ModelVariables").findall("ScalarVariable"))


TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def fmi3_description(root2, clocked=False, event_indicators=()):
    """The FMI 3.0 modelDescription of the FMI 2.0 one ``root2`` (an Element);
    ``clocked``: with the input clock (see the module's docstring); a root2 with model
    exchange: with it, its event indicators the variables named ``event_indicators``."""
    keep = ("modelName", "description", "generationTool", "generationDateAndTime",
            "version", "variableNamingConvention")
    root = ET.Element("fmiModelDescription", fmiVersion="3.0",
                      instantiationToken=root2.get("guid"),
                      **{k: root2.get(k) for k in keep if root2.get(k)})
    cs2 = root2.find("CoSimulation")
    common = dict(modelIdentifier=cs2.get("modelIdentifier"), needsExecutionTool="false",
                  canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
                  canSerializeFMUState="true", providesDirectionalDerivatives="false",
                  providesAdjointDerivatives="false")
    exchange = root2.find("ModelExchange") is not None
    if clocked or exchange:
        ET.SubElement(root, "ModelExchange", needsCompletedIntegratorStep="false", **common)
    ET.SubElement(root, "CoSimulation", **common,
                  canHandleVariableCommunicationStepSize="true",
                  hasEventMode="true" if clocked else "false",
                  providesIntermediateUpdate="false", canReturnEarlyAfterIntermediateUpdate="false")
    if clocked:
        ET.SubElement(root, "ScheduledExecution", **common)
    units = root2.find("UnitDefinitions")
    if units is None:
        units = ET.Element("UnitDefinitions")
    root.append(units)
    add_unit(units, TIME_UNIT)
    if root2.find("DefaultExperiment") is not None:
        root.append(root2.find("DefaultExperiment"))
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", name=TIME, causality="independent",
                  valueReference=str(time_value_reference(root2)), variability="continuous",
                  description=TIME_DESCRIPTION, unit=TIME_UNIT)
    svs = root2.find("ModelVariables").findall("ScalarVariable")
    vr_of_index = {str(i + 1): sv.get("valueReference") for i, sv in enumerate(svs)}
    for sv in svs:
        typed = next(iter(sv))
        attributes = {k: sv.get(k) for k in ("name", "valueReference", "description",
                                                "causality", "variability") if sv.get(k)}
        if attributes["causality"] == "parameter":
            attributes["variability"] = "fixed"
        elif clocked and attributes["causality"] in ("input", "output"):
            attributes.update(variability="discrete", clocks=str(clock_value_reference(root2)))
        attributes.update({k: v for k, v in typed.attrib.items() if k in ("start", "unit")})
        if typed.get("derivative"):
            attributes["derivative"] = vr_of_index[typed.get("derivative")]
        ET.SubElement(variables, TYPES[typed.tag], attributes)
    if clocked:
        ET.SubElement(variables, "Clock", name=CLOCK_NAME,
                      valueReference=str(clock_value_reference(root2)),
                      description=CLOCK_DESCRIPTION, causality="input", variability="discrete",
                      intervalVariability="fixed", intervalDecimal=CLOCK_INTERVAL)
    structure = ET.SubElement(root, "ModelStructure")
    structure2 = root2.find("ModelStructure")
    # (clocked outputs are no initial unknowns: FMI 3.0 §2.4.8; the clocked build's
    # outputs are all clocked)
    for group, tag in (("Outputs", "Output"),) + (
            (("Derivatives", "ContinuousStateDerivative"),) if exchange else ()) + (
            () if clocked else (("InitialUnknowns", "InitialUnknown"),)):
        for unknown in structure2.find(group):
            element = ET.SubElement(structure, tag,
                                    valueReference=vr_of_index[unknown.get("index")])
            if unknown.get("dependencies") is not None:   # (absent: on every known)
                element.set("dependencies", " ".join(
                    vr_of_index[i] for i in unknown.get("dependencies").split()))
    vr_of_name = {sv.get("name"): sv.get("valueReference") for sv in svs}
    for name in event_indicators if exchange else ():
        ET.SubElement(structure, "EventIndicator", valueReference=vr_of_name[name])
    return root


def build_description(root2):
    """sources/buildDescription.xml: the C files to compile (FMI 3.0 §2.5.2)."""
    cs = root2.find("CoSimulation")
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=cs.get("modelIdentifier"))
    files = ET.SubElement(config, "SourceFileSet", language="C99")
    for source in cs.find("SourceFiles"):
        name = source.get("name")
        ET.SubElement(files, "SourceFile", name=name.replace("fmi2Functions.c",
                                                             "fmi3Functions.c"))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)
