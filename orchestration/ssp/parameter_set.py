"""SSP parameter sets on their own (.ssv files): values for a run's components kept in a
file of the standard's, to set on a system as ``--set`` does (the run spec's key names
such a file) or to give another SSP tool.

``write`` writes SSP 1.0 (which every SSP 2.0 reader reads), each value typed as it is
(float: Real, int: Integer, bool: Boolean, str: String), named ``component.variable``;
``element`` builds the same ParameterSet from values typed by their variables (the one an
archive binds, ``archive.parameter_values``). ``read`` reads an SSP 1.0 or 2.0 file with the
SSD reader's own checks (``system.ssd.read_values``), so that a file an archive may bind
and a file given to a run are read alike; what it cannot carry out is one HeliCosimError
naming the file and the parameter.
"""
import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import UsageError
from ..system.ssd import read_values
from ..system.ssd_units import SsdError

NS = {"ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
NAME = "heli_cosim"
INT32 = (-2**31, 2**31 - 1)                   # SSP 1.0's ssv:Integer (xs:int)
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def q(tag, namespaces=NS):
    prefix, name = tag.split(":")
    return f"{{{namespaces[prefix]}}}{name}"


def sub(parent, tag, namespaces=NS, **attributes):
    return ET.SubElement(parent, q(tag, namespaces), {k: str(v) for k, v in attributes.items()})


def value_element(parent, prefix, kind, value):
    """``<prefix:kind value=".."/>`` of an SSP 1.0 type (Real, Integer, Boolean, String,
    Binary), the value as the standard writes it (a Real exactly: repr; Binary as hex)."""
    text = (("true" if value else "false") if kind == "Boolean"
            else str(int(value)) if kind == "Integer"
            else str(value) if kind == "String"
            else (value.hex() if isinstance(value, bytes) else str(value)) if kind == "Binary"
            else repr(float(value)))
    return sub(parent, f"{prefix}:{kind}", value=text)


def as_given(parent, component, variable, value):
    """A value's element typed as the value is (bool before int: a bool is an int)."""
    where = f"{component}.{variable}"
    kind = ("Boolean" if isinstance(value, bool) else "Integer" if isinstance(value, int)
            else "Real" if isinstance(value, float) else "String" if isinstance(value, str)
            else None)
    if kind is None:
        raise UsageError(f"{where}: a {type(value).__name__} value; a parameter set holds "
                         "a float (Real), an int (Integer), a bool (Boolean) or a str (String)")
    if kind == "Integer" and not INT32[0] <= value <= INT32[1]:
        raise UsageError(f"{where}: {value} does not fit SSP 1.0's 32-bit ssv:Integer "
                         "(give it as a float)")
    return value_element(parent, "ssv", kind, value)


def element(values, name=NAME, typed=as_given):
    """The ssv:ParameterSet element of ``values`` ({component: {variable: value}}), each
    value's element written by ``typed(parent, component, variable, value)``."""
    root = ET.Element(q("ssv:ParameterSet"), version="1.0", name=name)
    parameters = sub(root, "ssv:Parameters")
    for component, variables in values.items():
        for variable, value in variables.items():
            p = sub(parameters, "ssv:Parameter", name=f"{component}.{variable}")
            typed(p, component, variable, value)
    return root


def xml(root):
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def grouped(values):
    """{component: {variable: value}} of values given so, or flat, {"component.variable":
    value} (the run spec's ``parameters``), or both."""
    out = {}
    for key, value in values.items():
        if isinstance(value, dict):
            out.setdefault(str(key), {}).update(value)
            continue
        component, dot, variable = str(key).partition(".")
        if not (dot and component and variable):
            raise UsageError(f"'{key}': a parameter is named COMPONENT.VARIABLE")
        out.setdefault(component, {})[variable] = value
    return out


def write(path, values, name=NAME):
    """Write ``values`` ({component: {variable: value}}, or {"component.variable": value})
    as an SSP 1.0 parameter set named ``name`` at ``path``; returns the path."""
    path = Path(path)
    text = xml(element(grouped(values), name))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(text)
    return path


def read(path):
    """{component: {variable: value}} of the SSP 1.0 or 2.0 parameter set at ``path``, in
    the file's order; a parameter named without a component (no dot), a malformed file,
    a type or element the reader does not carry out, a value with a unit (nothing here
    knows the unit of the variable it is set on, to convert it): one SsdError naming the
    file and the parameter. A name is split at its first dot, as ``--set`` splits it."""
    path = Path(path)
    if not path.is_file():
        raise UsageError(f"parameter set {path}: " +
                         ("a folder, not an .ssv file" if path.is_dir() else "not found"))
    out = {}
    for name, (value, unit) in read_values(path).items():
        component, dot, variable = name.partition(".")
        if not (dot and component and variable):
            raise SsdError(f"{path}: parameter '{name}': not named COMPONENT.VARIABLE")
        if unit is not None:
            raise SsdError(f"{path}: parameter '{name}': unit=\"{unit}\": values in a unit "
                           "are not converted here; give the value in the variable's own "
                           "unit, without unit=")
        out.setdefault(component, {})[variable] = value
    return out
