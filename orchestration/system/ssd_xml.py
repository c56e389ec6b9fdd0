"""The XML ground of the SSP reader (``ssd.py``): the SSP namespaces and qualified
names, and ``XmlReader``, what every part of the reader does to an element: parse a file,
refuse an attribute or child that is not carried out, list what has no effect on a run
(presentation, meta data, annotations of types not used), resolve a source URI. Apart
from the elements (``ssd_elements``) and the parameter bindings (``ssd_bindings``), so
that each reads its elements with the same refusals.
"""
import xml.etree.ElementTree as ET

from .ssd_archive import resolve
from .ssd_units import SsdError, local

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
VERSIONS = ("1.0", "2.0")
BASE = {"id", "description"}
TOP = BASE | {"version", "name", "author", "fileversion", "copyright", "license",
              "generationTool", "generationDateAndTime"}
NO_EFFECT = {"ssd:ElementGeometry", "ssd:ConnectorGeometry", "ssd:ConnectionGeometry",
             "ssd:SystemGeometry", "ssd:GraphicalElements", "ssc:MetaData"}
PREFIX = {uri: prefix for prefix, uri in NS.items()}


def q(name):
    prefix, _, tag = name.partition(":")
    return f"{{{NS[prefix]}}}{tag}"


def qname(tag):
    """'ssd:System' for '{...SystemStructureDescription}System'."""
    if not tag.startswith("{"):                  # an element without a namespace
        return tag
    uri, _, name = tag[1:].rpartition("}")
    return f"{PREFIX.get(uri, uri)}:{name}"




class XmlReader:
    """The checks every element of an SSD, .ssv or .ssm goes through; the reader's state
    (``archive``, ``file``, ``base``, ``elements``) is set by ``ssd._Reader``."""

    def resolve(self, uri, where):
        return resolve(self.base, uri, where, inside=self.archive.zip is not None)

    def note(self, where, what):
        self.elements.append((where, what))

    def parse(self, name, where, root_tag):
        try:
            root = ET.fromstring(self.archive.read(name, where))
        except ET.ParseError as error:
            raise SsdError(f"{name}: not well-formed XML: {error}") from None
        if root.tag != q(root_tag):
            raise SsdError(f"{name}: the root element is {root.tag}, not {root_tag} "
                           f"({NS[root_tag.split(':')[0]]})")
        if root.get("version") not in VERSIONS:
            raise SsdError(f"{name}: {local(root.tag)} version=\"{root.get('version')}\": "
                           "only SSP 1.0 and 2.0 are read")
        return root

    def check(self, el, where, attributes, children):
        """Refuse attributes and children not carried out; list those of no effect."""
        for a in el.attrib:
            if a not in attributes and not a.startswith("{http://www.w3.org/2001/XMLSchema"):
                raise SsdError(f"{where}: attribute {local(a)}=\"{el.get(a)}\": not supported")
        allowed = {q(c) for c in children}
        for child in el:
            tag, name = local(child.tag), child.get("name")
            if qname(child.tag) in NO_EFFECT:
                self.note(f"{where}/{tag}", "ignored: presentation or meta data, no effect on "
                          "a run")
            elif tag == "Signature":
                raise SsdError(f"{where}/Signature: signatures are not verified, so not read")
            elif child.tag not in allowed:
                what = f"{tag}[{name}]" if name else tag
                raise SsdError(f"{where}/{what}: element {qname(child.tag)}: not supported "
                               "here")

    def annotations(self, el, where, known=()):
        """{type: Annotation} of ``known`` types; the others are listed and ignored."""
        out = {}
        for annotations in el.findall(q("ssd:Annotations")) + el.findall(q("ssv:Annotations")) \
                + el.findall(q("ssm:Annotations")):
            for a in annotations:
                kind, w = a.get("type"), f"{where}/Annotations/Annotation[{a.get('type')}]"
                if kind in known:
                    out[kind] = (a, w)
                else:
                    self.note(w, "ignored: annotation of a type the reader does not use")
        return out


def boolean(el, name, where):
    text = el.get(name, "false")
    if text not in ("true", "false", "1", "0"):
        raise SsdError(f"{where}: {name}=\"{text}\" is not a boolean")
    return text in ("true", "1")


def only(el, tag, where):
    """The one child ``tag`` of el, refusing anything else."""
    children = list(el)
    if len(children) != 1 or children[0].tag != q(tag):
        raise SsdError(f"{where}: must hold exactly one {tag}")
    return children[0]


def source_kind(el, where, mime):
    if el.get("type", mime) != mime:
        raise SsdError(f"{where}: type=\"{el.get('type')}\": only {mime} is read")
    if el.get("sourceBase", "SSD") != "SSD":
        raise SsdError(f"{where}: sourceBase=\"{el.get('sourceBase')}\": only sources "
                       "relative to the SSD are read")
