"""Values, units and transformations of SSP 1.0 / 2.0 files, for ``ssd.py``.

A connection or a parameter mapping changes a value on its way: first from the source's
unit to the target's (SSP 2.0, 4.2.2 BaseUnit, the FMI rule: value in SI base units =
factor * value + offset; units convert through their base unit and only between equal
exponents), then by the connection's own ``LinearTransformation`` or mapping table
(SSC "Transformation Choice": the linear transformation applies to the value already in
the target unit). ``suppressUnitConversion="true"`` drops the first step. Both steps
become one ``Transformation``, so the master applies one function per link.

An enumeration mapping names items; the FMUs exchange their integer values, so the
names are turned into values here, through the ``ssc:Enumerations`` of the file that
declares the two connectors' enumeration types. Names that cannot be resolved so are
an error, not a guess.
"""
import math
from dataclasses import dataclass, field

from ..errors import HeliCosimError

SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
FLOATS = {"Real": "Real", "Float64": "Real", "Float32": "Real"}
INTEGERS = {"Integer": (-2**31, 2**31 - 1), "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1),
            "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1),
            "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
            "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1)}
TYPES = set(FLOATS) | set(INTEGERS) | {"Boolean", "String", "Enumeration", "Binary"}
SSP2_TYPES = TYPES - {"Real", "Integer", "Boolean", "String", "Enumeration", "Binary"}


class SsdError(HeliCosimError, ValueError):
    """An SSP file holds something the reader refuses or cannot read; one line naming
    the file, the element and why."""


def local(tag):
    return tag.rpartition("}")[2]


@dataclass(frozen=True)
class Transformation:
    """What a link or a parameter mapping does to a value: ``kind`` 'linear' (y =
    factor * x + offset), or 'boolean' / 'integer' / 'enumeration' (``mapping`` from
    source value to target value; values it does not list pass unchanged, SSC 4.3.x).
    ``text`` says in words what it does (units converted, table)."""
    kind: str
    factor: float = 1.0
    offset: float = 0.0
    mapping: dict = field(default_factory=dict)
    text: str = ""

    def apply(self, value):
        if self.kind == "linear":
            return self.factor * value + self.offset
        return self.mapping.get(value, value)

    def then(self, other):
        """This transformation followed by ``other`` (None: this one)."""
        if other is None:
            return self
        text = f"{self.text}, then {other.text}"
        if self.kind == "linear" and other.kind == "linear":
            return Transformation("linear", other.factor * self.factor,
                                  other.factor * self.offset + other.offset, text=text)
        if "linear" in (self.kind, other.kind) or (
                "boolean" in (self.kind, other.kind) and self.kind != other.kind):
            raise TypeError(f"a {self.kind} and a {other.kind} transformation cannot be "
                             "chained")
        keys = set(self.mapping) | set(other.mapping)
        table = {k: other.apply(self.apply(k)) for k in keys}
        return Transformation(other.kind, mapping={k: v for k, v in table.items() if k != v},
                              text=text)


def chain(first, second):
    return second if first is None else first.then(second)


# -- units ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Unit:
    name: str
    exponents: tuple
    factor: float
    offset: float


def read_units(units_el, where):
    """{name: Unit} of an ``ssc:Units`` element (None: no units)."""
    out = {}
    for unit in [] if units_el is None else units_el:
        name = unit.get("name")
        base = unit.find(f"{{{SSC}}}BaseUnit")
        if local(unit.tag) != "Unit" or base is None or not name:
            raise SsdError(f"{where}/Units: {local(unit.tag)} {name!r} is not a Unit with "
                           "a BaseUnit")
        unknown = set(base.attrib) - set(BASE_UNITS) - {"factor", "offset"}
        if unknown:
            raise SsdError(f"{where}/Units/Unit[{name}]: BaseUnit has unknown attributes "
                           f"{', '.join(sorted(unknown))}")
        try:
            out[name] = Unit(name, tuple(int(base.get(b, 0)) for b in BASE_UNITS),
                             float(base.get("factor", 1)), float(base.get("offset", 0)))
        except ValueError:
            raise SsdError(f"{where}/Units/Unit[{name}]: BaseUnit values are not "
                           "numbers") from None
    return out


def conversion(source_unit, target_unit, units, where):
    """The linear Transformation from one unit to the other; None if they are the same
    name. Both must be defined in ``units`` and have the same base unit exponents."""
    if source_unit == target_unit:
        return None
    for name in (source_unit, target_unit):
        if name not in units:
            raise SsdError(f"{where}: unit '{name}' is not defined in the file's Units, so "
                           f"'{source_unit}' cannot be converted to '{target_unit}'")
    a, b = units[source_unit], units[target_unit]
    if a.exponents != b.exponents:
        def si(u):
            return "*".join(f"{n}^{e}" for n, e in zip(BASE_UNITS, u.exponents) if e) or "1"
        raise SsdError(f"{where}: units '{a.name}' ({si(a)}) and '{b.name}' ({si(b)}) have "
                       "different base units; no conversion exists")
    # x_b = (a.factor * x + a.offset - b.offset) / b.factor
    return Transformation("linear", a.factor / b.factor, (a.offset - b.offset) / b.factor,
                          text=f"converted {a.name} -> {b.name}")


# -- typed values -----------------------------------------------------------------------

def typed(kind, text, where):
    """A parameter's text as the Python value of its SSP type (Real/Float* -> float,
    Integer/Int*/UInt* -> int in its range, Boolean -> bool, String -> str, Binary ->
    bytes from hex); raises SsdError for text the type does not allow."""
    try:
        if kind in FLOATS:
            return float(text)
        if kind in INTEGERS:
            value = int(text)
            low, high = INTEGERS[kind]
            if low <= value <= high:
                return value
        elif kind == "Boolean" and text in ("true", "false", "1", "0"):
            return text in ("true", "1")
        elif kind == "String" and text is not None:
            return text
        elif kind == "Binary":
            return bytes.fromhex(text)
    except (TypeError, ValueError):
        pass
    raise SsdError(f"{where}: the {kind} value {text!r} cannot be used")


def enumeration_items(enums_el):
    """{enumeration name: {item name: value}} of an ``ssc:Enumerations`` element."""
    return {e.get("name"): {i.get("name"): int(i.get("value"))
                            for i in e if local(i.tag) == "Item"}
            for e in ([] if enums_el is None else enums_el)}


# -- transformations --------------------------------------------------------------------

TRANSFORMATIONS = {"LinearTransformation": "linear", "BooleanMappingTransformation": "boolean",
                   "IntegerMappingTransformation": "integer",
                   "EnumerationMappingTransformation": "enumeration"}
ACCEPTS = {"linear": set(FLOATS), "boolean": {"Boolean"},
           "integer": set(INTEGERS) | {"Enumeration"}, "enumeration": {"Enumeration"}}


def transformation(el, where, types=(None, None), items=(None, None)):
    """The Transformation of a ``ssc:*Transformation`` element. ``types``: the declared
    SSP types of source and target (None: undeclared); ``items``: their enumeration
    items {name: value}, needed for an enumeration mapping."""
    kind = TRANSFORMATIONS[local(el.tag)]
    name = local(el.tag)
    for t in types:
        if t is not None and t not in ACCEPTS[kind]:
            raise SsdError(f"{where}/{name}: is not valid for a {t} connector")
    if kind == "linear":
        if set(el.attrib) - {"factor", "offset"} or len(el):
            raise SsdError(f"{where}/{name}: unknown attributes or children")
        factor, offset = float(el.get("factor", 1.0)), float(el.get("offset", 0.0))
        if not (math.isfinite(factor) and math.isfinite(offset)):
            raise SsdError(f"{where}/{name}: factor and offset must be finite")
        return Transformation("linear", factor, offset, text=f"y = {factor:g}*x + {offset:g}")
    if kind == "enumeration" and None in items:
        raise SsdError(f"{where}/{name}: the item names need both connectors typed "
                       "ssc:Enumeration with an enumeration of the file's Enumerations")
    mapping = {}
    for entry in el:
        if local(entry.tag) != "MapEntry" or set(entry.attrib) != {"source", "target"}:
            raise SsdError(f"{where}/{name}: {local(entry.tag)} is not a MapEntry with "
                           "source and target")
        s, t = entry.get("source"), entry.get("target")
        if kind == "boolean":
            s, t = typed("Boolean", s, where), typed("Boolean", t, where)
        elif kind == "integer":         # TGenericInteger: Int64 or UInt64 values
            s, t = (typed("Int64" if v.lstrip().startswith("-") else "UInt64", v, where)
                    for v in (s, t))
        else:
            if s not in items[0] or t not in items[1]:
                raise SsdError(f"{where}/{name}: MapEntry {s} -> {t}: not an item of the "
                               "connectors' enumerations")
            s, t = items[0][s], items[1][t]
        if s in mapping:
            raise SsdError(f"{where}/{name}: two MapEntry for the source value {s!r}")
        mapping[s] = t
    if not mapping:
        raise SsdError(f"{where}/{name}: no MapEntry")
    return Transformation(kind, mapping=mapping,
                          text=f"{kind} mapping {', '.join(f'{s}->{t}' for s, t in mapping.items())}")
