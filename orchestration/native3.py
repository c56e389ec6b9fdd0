"""The FMI 3.0 description of a native block, made from its FMI 2.0 one (native.py), so
that both list the same variables, value references, units, defaults and dependencies.
The C code is the same model.c; fmus/common/native/fmi3Functions.c maps FMI 3.0's calls
onto it (``heli_cosim.native.build_native(block, out, fmi_version="3.0")``).

FMI 2.0 Real, Integer, Boolean become Float64, Int32, Boolean; ModelStructure names value
references instead of indices; the source files go to sources/buildDescription.xml.
"""
import xml.etree.ElementTree as ET

from .description import add_unit
from .fmus.common.facade import TIME, TIME_DESCRIPTION, TIME_UNIT
from .native import time_value_reference

TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def fmi3_description(root2):
    """The FMI 3.0 modelDescription of the FMI 2.0 one ``root2`` (an Element)."""
    keep = ("modelName", "description", "generationTool", "generationDateAndTime",
            "version", "variableNamingConvention")
    root = ET.Element("fmiModelDescription", fmiVersion="3.0",
                      instantiationToken=root2.get("guid"),
                      **{k: root2.get(k) for k in keep if root2.get(k)})
    cs2 = root2.find("CoSimulation")
    ET.SubElement(root, "CoSimulation", modelIdentifier=cs2.get("modelIdentifier"),
                  needsExecutionTool="false", canBeInstantiatedOnlyOncePerProcess="false",
                  canGetAndSetFMUState="true", canSerializeFMUState="true",
                  providesDirectionalDerivatives="false", providesAdjointDerivatives="false",
                  canHandleVariableCommunicationStepSize="true", hasEventMode="false",
                  providesIntermediateUpdate="false", canReturnEarlyAfterIntermediateUpdate="false")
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
        attributes.update({k: v for k, v in typed.attrib.items() if k in ("start", "unit")})
        ET.SubElement(variables, TYPES[typed.tag], attributes)
    structure = ET.SubElement(root, "ModelStructure")
    structure2 = root2.find("ModelStructure")
    for group, tag in (("Outputs", "Output"), ("InitialUnknowns", "InitialUnknown")):
        for unknown in structure2.find(group):
            dependencies = " ".join(vr_of_index[i] for i in unknown.get("dependencies").split())
            ET.SubElement(structure, tag, valueReference=vr_of_index[unknown.get("index")],
                          dependencies=dependencies)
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
