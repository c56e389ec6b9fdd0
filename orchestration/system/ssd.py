"""A strict reader of SSP 1.0 and 2.0 System Structure Descriptions (.ssd, .ssv, .ssm).

``read_structure(source)`` reads an .ssp archive, an unpacked archive folder or a bare
.ssd file into a flat ``Structure``: FMU components, links between their connectors,
parameter values per component, the experiment. It reads the XML itself, so that every
element and attribute is either carried out or refused, with one line naming the file,
the element and why: a reader that skips what it does not understand gives a silently
wrong run. Presentation and meta data (geometry, notes, MetaData) and annotations of
types it does not know are without effect on a run; they are listed in ``elements``.
Both versions share the namespaces ``http://ssp-standard.org/SSP1/...``; 2.0 adds the
FMI 3.0 types, arrays, clocks, optional component sources and signatures.

Nested systems are flattened: component ``c`` of system ``sub`` is ``sub.c``, names
joined with a dot as SSP's hierarchical names are (SSP 1.0, 5.2.3); two components
with one flat name are refused. A connection may run through system connectors over
any number of levels; the data flow follows the connectors' kinds (SSP 2.0, 5.3.2.1;
start and end say nothing of it). A flow that ends at a system connector feeding
nothing, or starts at one fed by nothing (and no parameter), is legal SSP and changes
no value (an unconnected input keeps its start value), so it is listed in
``Structure.unconnected`` instead of being refused.

Parameters: ParameterBindings of every system and component, inline or .ssv, with
``prefix`` and .ssm mappings. Precedence, SSP 1.0 section 5.2.3 (ParameterBindings):
of two bindings at one level the later in document order wins; "bindings at a higher
hierarchy level take precedence over lower levels, i.e. bindings at a system level take
precedence over bindings at a sub-system or component level". So the value closest to
the top wins: an archive's integrator overrides a packaged component's defaults. A
value bound to a system connector reaches the component connectors it is connected
to, and wins over a value bound to the component's variable itself, at any level (a
parameter connection): a binding gives a start value, applied before initialisation
(5.2.3), a connection gives its target the value of its source (5.3.2), and only one
connection may feed a parameter (5.3.2.1); OMSimulator runs it so. ``validate --system``
lists each value so overridden. The standard ignores values that match nothing; this
reader refuses them (a typo would otherwise vanish), as ``System.check`` refuses
unknown variables.
"""
import posixpath
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlsplit

from ..fmi import bounded
from .ssd_solvers import solution, solver_of
from .ssd_units import (FLOATS, SSP2_TYPES, TRANSFORMATIONS, TYPES, SsdError, chain,
                        conversion, enumeration_items, local, read_units, transformation,
                        typed)

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
DEFAULT_SSD = "SystemStructure.ssd"
VERSIONS = ("1.0", "2.0")
OSP_ANNOTATION, OMS_ANNOTATION = "com.opensimulationplatform", "org.openmodelica"
BASE = {"id", "description"}
TOP = BASE | {"version", "name", "author", "fileversion", "copyright", "license",
              "generationTool", "generationDateAndTime"}
NO_EFFECT = {"ssd:ElementGeometry", "ssd:ConnectorGeometry", "ssd:ConnectionGeometry",
             "ssd:SystemGeometry", "ssd:GraphicalElements", "ssc:MetaData"}
VALUE_ATTRIBUTES = {"Real": {"unit"}, "Float64": {"unit"}, "Float32": {"unit"},
                    "Enumeration": {"name"}, "Binary": {"mime-type"}}
CLOCK_ATTRIBUTES = {"intervalVariability", "intervalDecimal", "shiftDecimal",
                    "supportsFraction", "resolution", "intervalCounter", "shiftCounter",
                    "priority"}
LISTED = {"String", "Enumeration", "Binary"}     # may give their value as ssv:Value children
KINDS = {"input", "output", "parameter", "calculatedParameter", "structuralParameter",
         "constant", "local", "inout", "unspecified"}
_P = {"structuralParameter", "parameter"}           # allowed connections, SSP 2.0 5.3.2.1
ALLOWED = {("S", "S"): {"structuralParameter": {"calculatedParameter", "output", "local"},
                        "parameter": {"calculatedParameter", "output", "local"},
                        "input": {"output", "local"}},
           ("S", "E"): {"structuralParameter": _P | {"input", "inout"},
                        "parameter": {"parameter", "input", "inout"}, "input": {"input", "inout"}},
           ("E", "E"): {"constant": _P | {"input", "inout"},
                        **{k: {"parameter", "input", "inout"} for k in ("calculatedParameter",)},
                        **{k: {"input", "inout"} for k in ("output", "local")},
                        "inout": {"input"}},
           ("E", "S"): {"constant": {"constant", "calculatedParameter", "output", "local"},
                        "calculatedParameter": {"calculatedParameter", "output", "local"},
                        **{k: {"output", "local"} for k in ("output", "local", "inout")}}}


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


@dataclass(frozen=True)
class Link:
    """Output ``source.output`` feeds input ``target.input`` (flat names), changed on the
    way by ``transformation`` (None: unchanged); ``unit``: the unit the value arrives
    in as far as the SSD says (None: not declared), for a check against the FMU."""
    source: str
    output: str
    target: str
    input: str
    transformation: object = None
    unit: str = None

    def __str__(self):
        return f"{self.source}.{self.output} -> {self.target}.{self.input}"


@dataclass
class Experiment:
    start_time: float = 0.0
    stop_time: float = None
    step_size: float = None


@dataclass
class Structure:
    name: str
    version: str
    components: dict                      # flat name -> source path inside the archive
    connections: list                     # Link
    parameters: dict                      # flat component -> {variable: value}
    experiment: Experiment
    elements: list                        # (where in which file, what the reader did)
    unconnected: list = field(default_factory=list)      # flows that lead nowhere
    parameter_units: dict = field(default_factory=dict)  # (component, variable) -> unit
                                          # of a value whose target declares no unit
    implementations: dict = field(default_factory=dict)  # flat component -> any,
                                          # CoSimulation or ModelExchange (SSP 1.0 5.3.1)
    step_sizes: dict = field(default_factory=dict)       # flat component -> its own
                                          # communication step (OSP's StepSizeHint)
    together: list = field(default_factory=list)         # fmi.together.Together: systems
                                          # OMSimulator solves as one ODE (ssd_solvers)
    replaced: list = field(default_factory=list)         # lines: solvers a run replaces


@dataclass(frozen=True)
class Connector:
    kind: str
    type: str = None
    unit: str = None
    enumeration: str = None


class _Archive:
    """Files of an .ssp zip, an unpacked folder, or the folder of a bare .ssd.

    In a zip a source names a member: nothing outside it exists. A folder or a bare .ssd
    is on the user's disk, and other engines (libcosim) resolve its sources relative to
    the SSD, '..' included (SSP 1.0 and 2.0, chapter 3: files are referenced by relative
    URIs; a folder's FMUs may lie beside it, ``../fmi2/X.fmu``); ``folder`` is where."""

    def __init__(self, source):
        self.path = Path(source)
        self.zip = self.bare = self.folder = None
        if self.path.is_dir():
            self.folder = self.path
            self.names = {p.relative_to(self.path).as_posix() for p in self.path.rglob("*")
                          if p.is_file()}
        elif self.path.is_file() and zipfile.is_zipfile(self.path):
            self.zip = zipfile.ZipFile(self.path)
            self.names = set(self.zip.namelist())
        elif self.path.is_file() and self.path.suffix.lower() == ".ssd":
            self.bare, self.names, self.folder = self.path.name, {self.path.name}, \
                self.path.parent
        elif self.path.is_file():
            raise SsdError(f"{self.path}: neither an SSP archive (zip) nor an .ssd file")
        else:
            raise SsdError(f"{self.path}: not found")

    def has(self, name):
        return name in self.names or (self.folder is not None
                                      and (self.folder / name).is_file())

    def read(self, name, where):
        if not self.has(name):
            raise SsdError(f"{where}: '{name}' is not in {self.path.name}")
        if self.zip:
            return bounded.read_member(self.zip, name, self.path.name)
        return (self.folder / name).read_bytes()


def _resolve(base, uri, where, inside=True):
    """A relative URI as a path relative to the archive's root; ``inside`` (a zip): it
    must stay in the archive. URI schemes, absolute paths, queries and fragments are
    refused everywhere: a system on disk that names other machines' files is not run."""
    parts = urlsplit(uri)
    path = posixpath.normpath(posixpath.join(base, unquote(parts.path)))
    if parts.scheme or parts.netloc or parts.query or parts.fragment or uri.startswith("/"):
        raise SsdError(f"{where}: source=\"{uri}\": only relative paths are read (no URI "
                       "scheme, absolute path or fragment)")
    if inside and (path.startswith("../") or path == ".."):
        raise SsdError(f"{where}: source=\"{uri}\": only relative paths inside the archive "
                       "are read (no '..' out of it)")
    return path


class _Reader:
    def __init__(self, archive, ssd_name):
        self.archive, self.file = archive, ssd_name
        self.base = posixpath.dirname(ssd_name)
        self.elements, self.unconnected = [], []
        self.components, self.comp_connectors, self.sys_connectors = {}, {}, {}
        self.implementations, self.step_sizes = {}, {}
        self.systems, self.edges, self.bindings = {}, [], []
        self.parameters, self.parameter_units, self.bound = {}, {}, set()
        self.applied = {}      # (component, variable) -> ((hops, via), value, where)
        self.oms = None
        self.together, self.replaced = [], []       # (ssd_solvers)

    def resolve(self, uri, where):
        return _resolve(self.base, uri, where, inside=self.archive.zip is not None)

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

    # -- the system tree ----------------------------------------------------------------

    def read(self):
        file = self.file
        root = self.parse(file, file, "ssd:SystemStructureDescription")
        self.version = root.get("version")
        self.check(root, file, TOP, ["ssd:System", "ssd:Enumerations", "ssd:Units",
                                     "ssd:DefaultExperiment", "ssd:Annotations"])
        self.units = read_units(root.find(q("ssd:Units")), file)
        self.enums = enumeration_items(root.find(q("ssd:Enumerations")))
        self.annotations(root, file)
        system = root.find(q("ssd:System"))
        if system is None:
            raise SsdError(f"{file}: no System")
        top_where = f"{file}: System[{system.get('name')}]"
        self.system(system, (), top_where)
        experiment = self.experiment(root, system, top_where)
        links = self.links()
        for level, binding, where in self.bindings:
            self.bind(level, binding, where)
        fed = {e[1] for e in self.edges} | self.bound
        for node in dict.fromkeys(e[0] for e in self.edges if e[0][0] == "s"):
            if node not in fed:
                self.unconnected.append(f"connector '{node[2]}' of system '"
                                        f"{'.'.join(node[1]) or 'top'}' is fed by nothing")
        return Structure(root.get("name"), self.version, self.components, links,
                         self.parameters, experiment, self.elements, self.unconnected,
                         self.parameter_units, self.implementations, self.step_sizes,
                         self.together, self.replaced)

    def system(self, el, path, where):
        if el.find(q("ssd:SignalDictionaries")) is not None:
            raise SsdError(f"{where}/SignalDictionaries: signal dictionaries are not "
                           "supported")
        self.check(el, where, BASE | {"name"}, ["ssd:Connectors", "ssd:ParameterBindings",
                                                "ssd:Elements", "ssd:Connections",
                                                "ssd:Annotations"])
        self.note(where, "system" if path else "top system")
        self.sys_connectors[path] = self.connectors(el, where)
        elements = self.systems[path] = {}
        holder = el.find(q("ssd:Elements"))
        for child in [] if holder is None else holder:
            name, tag = child.get("name"), local(child.tag)
            w = f"{where}/Elements/{tag}[{name}]"
            if name in elements:
                raise SsdError(f"{w}: a second element of that name")
            if child.tag == q("ssd:Component"):
                elements[name] = ("component", self.component(child, path, w))
            elif child.tag == q("ssd:System"):
                elements[name] = ("system", path + (name,))
                self.system(child, path + (name,), w)
            else:
                raise SsdError(f"{w}: ssd:Element of type {child.tag}: not supported "
                               "(only Component and System)")
        holder = el.find(q("ssd:Connections"))
        for c in [] if holder is None else holder:
            self.connection(c, path, where)
        oms = self.annotations(el, where, known=(OMS_ANNOTATION,)).get(OMS_ANNOTATION)
        self.oms = oms if not path else self.oms
        if oms:
            self.solved(oms, path, where)
        self.add_bindings(el, ("system", path), where)

    def flat_components(self, path):
        """The flat names of the components of system ``path`` and of its subsystems."""
        names = []
        for kind, value in self.systems[path].values():
            names += [value] if kind == "component" else self.flat_components(value)
        return names

    def solved(self, oms, path, where):
        """A system's OMSimulator solver carried out or replaced (ssd_solvers)."""
        names = self.flat_components(path)
        together, note, replaced, exchange = solution(oms[0], NS, names, where)
        if together:
            self.together.append(together)
        for name in names if exchange else ():
            if self.implementations[name] == "any":
                self.implementations[name] = "ModelExchange"
        if replaced:
            self.replaced.append(replaced)
        if note:
            self.note(oms[1], note)
        elif path and solver_of(oms[0], NS)[0]:
            self.note(oms[1], "ignored: a subsystem's fixed-step master (the run's step is "
                      "the top system's)")

    def component(self, el, path, where):
        self.check(el, where, BASE | {"name", "type", "source", "implementation"},
                   ["ssd:Connectors", "ssd:ParameterBindings", "ssd:Annotations"])
        kind = el.get("type", "application/x-fmu-sharedlibrary")
        if kind != "application/x-fmu-sharedlibrary":
            raise SsdError(f"{where}: type=\"{kind}\": only FMUs "
                           "(application/x-fmu-sharedlibrary) are run")
        implementation = el.get("implementation", "any")
        if implementation not in ("any", "CoSimulation", "ModelExchange",
                                  "ScheduledExecution"):
            raise SsdError(f"{where}: implementation=\"{implementation}\": SSP knows any, "
                           "CoSimulation, ModelExchange and ScheduledExecution")
        if el.get("source") is None:
            raise SsdError(f"{where}: no source (a component without implementation)")
        source = self.resolve(el.get("source"), where)
        if not self.archive.bare and not self.archive.has(source):
            raise SsdError(f"{where}: {source} is not in the archive" if self.archive.zip
                           else f"{where}: {source} is not found (beside the SSD, in "
                           f"{self.archive.folder})")
        flat = ".".join(path + (el.get("name"),))
        if flat in self.components:
            raise SsdError(f"{where}: its flat name '{flat}' is another component's")
        self.components[flat] = source
        self.implementations[flat] = implementation
        self.note(where, f"component {flat} = {source}" + (
            "" if implementation == "any" else f", implementation {implementation}"))
        self.comp_connectors[flat] = self.connectors(el, where)
        osp = self.annotations(el, where, (OSP_ANNOTATION,)).get(OSP_ANNOTATION)
        hint = osp and osp[0].find("osp:StepSizeHint", NS)
        if hint is not None and osp:
            try:
                self.step_sizes[flat] = float(hint.get("value"))
            except (TypeError, ValueError):
                raise SsdError(f"{osp[1]}/StepSizeHint: value=\"{hint.get('value')}\" is "
                               "not a number of seconds") from None
            self.note(osp[1], f"communication step of {flat}: StepSizeHint "
                      f"{self.step_sizes[flat]:g} s (multi-rate)")
        elif osp:
            self.note(osp[1], "ignored: no osp:StepSizeHint")
        self.add_bindings(el, ("component", flat), where)
        return flat

    def connectors(self, el, where):
        out = {}
        holder = el.find(q("ssd:Connectors"))
        for c in [] if holder is None else holder:
            name = c.get("name")
            w = f"{where}/Connectors/Connector[{name}]"
            if c.tag != q("ssd:Connector") or name in out:
                raise SsdError(f"{w}: not a Connector, or a second one of that name")
            if c.find(q("ssc:Dimension")) is not None:
                raise SsdError(f"{w}: array connectors are not supported")
            for clocked in c.findall(q("ssd:Clock")):      # (SSP 2.0: clocked by ...)
                if self.version == "1.0":
                    raise SsdError(f"{w}/Clock: clocked connectors are SSP 2.0; the file "
                                   "says version 1.0")
                self.check(clocked, f"{w}/Clock", {"name"}, [])
                self.note(f"{w}/Clock[{clocked.get('name')}]", "clocked by "
                          f"{clocked.get('name')}: the master follows the FMU's own clocks")
            types = [t for t in c if t.tag.startswith(f"{{{NS['ssc']}}}")]
            if len(types) > 1:
                raise SsdError(f"{w}: more than one type")
            self.check(c, w, BASE | {"name", "kind"}, ["ssd:Annotations", "ssd:Clock"]
                       + [f"ssc:{t}" for t in TYPES | {"Clock"}])
            if c.get("kind") not in KINDS:
                raise SsdError(f"{w}: kind=\"{c.get('kind')}\" is not an SSP kind")
            kind = local(types[0].tag) if types else None
            if kind in SSP2_TYPES | {"Clock"} and self.version == "1.0":
                raise SsdError(f"{w}: ssc:{kind} is SSP 2.0; the file says version 1.0")
            if kind == "Clock":                     # (its timing is the FMU's: clocking)
                self.check(types[0], f"{w}/Clock", CLOCK_ATTRIBUTES, [])
            elif types:
                self.check(types[0], f"{w}/{kind}", {"Real": {"unit"}, "Enumeration": {"name"},
                           "Binary": {"mime-type"}}.get(FLOATS.get(kind, kind), set()), [])
            t = types[0] if types else {}
            out[name] = Connector(c.get("kind"), kind, t.get("unit"), t.get("name"))
            self.annotations(c, w)
        return out

    def end(self, path, element, connector, where):
        """(node, owner 'S'ystem / 'E'lement, Connector) of one end of a connection."""
        if element is None:
            node, owner, table = ("s", path, connector), "S", self.sys_connectors[path]
        elif element not in self.systems[path]:
            raise SsdError(f"{where}: no element '{element}' in this system")
        else:
            kind, ref = self.systems[path][element]
            node = ("c", ref, connector) if kind == "component" else ("s", ref, connector)
            table = self.comp_connectors[ref] if kind == "component" else self.sys_connectors[ref]
            owner = "E"
        if connector not in table:
            raise SsdError(f"{where}: '{element or 'this system'}' declares no connector "
                           f"'{connector}' (connected connectors MUST be declared, SSP 5.2.1)")
        return node, owner, table[connector]

    def connection(self, c, path, where):
        # an empty element name (OMSimulator writes them) can only mean the system: an
        # element's name has at least one character
        a, b = c.get("startElement") or None, c.get("endElement") or None
        label = f"{a + '.' if a else ''}{c.get('startConnector')} -> " \
                f"{b + '.' if b else ''}{c.get('endConnector')}"
        w = f"{where}/Connections/Connection[{label}]"
        if c.get("startIndices") is not None or c.get("endIndices") is not None:
            raise SsdError(f"{w}: startIndices/endIndices (array connections) are not "
                           "supported")
        self.check(c, w, BASE | {"startElement", "startConnector", "endElement",
                                 "endConnector", "suppressUnitConversion"},
                   ["ssd:Annotations"] + [f"ssc:{t}" for t in TRANSFORMATIONS])
        ends = [self.end(path, a, c.get("startConnector"), w),
                self.end(path, b, c.get("endConnector"), w)]

        def feeds(x, y):
            (_, ox, cx), (_, oy, cy) = x, y
            return "unspecified" in (cx.kind, cy.kind) or cy.kind in \
                ALLOWED[ox, oy].get(cx.kind, ())
        if not feeds(*ends):
            if not feeds(*ends[::-1]):
                raise SsdError(f"{w}: a {ends[0][2].kind} connector cannot be connected to a "
                               f"{ends[1][2].kind} connector (SSP 2.0 5.3.2.1)")
            ends.reverse()                        # start and end do not give the direction
        (src, _, sdecl), (dst, _, ddecl) = ends
        trans = [t for t in c if local(t.tag) in TRANSFORMATIONS]
        if len(trans) > 1:
            raise SsdError(f"{w}: more than one transformation")
        items = tuple(self.enums.get(d.enumeration) if d.type == "Enumeration" else None
                      for d in (sdecl, ddecl))
        trans = trans and transformation(trans[0], w, (sdecl.type, ddecl.type), items)
        self.edges.append((src, dst, ddecl, trans or None,
                           _boolean(c, "suppressUnitConversion", w), w))
        self.note(w, "connection" + (f", {trans.text}" if trans else ""))
        self.annotations(c, w)

    # -- flattening ---------------------------------------------------------------------

    def follow(self, node, unit, trans, where, seen=()):
        """(component node, transformation, unit, connections passed) of every component
        connector a value at ``node`` reaches; system connectors that lead nowhere go to
        unconnected."""
        out = [e for e in self.edges if e[0] == node]
        if node[0] == "s" and not out:
            self.unconnected.append(f"{where} ends at connector '{node[2]}' of system "
                                    f"'{'.'.join(node[1]) or 'top'}', which feeds nothing")
        for _, dst, decl, own, suppress, w in out:
            if dst in seen:
                raise SsdError(f"{w}: a loop of system connectors")
            hop = None if suppress or not (unit and decl.unit) else \
                conversion(unit, decl.unit, self.units, w)
            try:
                total = chain(trans, chain(hop, own))
            except TypeError as error:
                raise SsdError(f"{w}: {error}") from None
            new_unit = decl.unit or unit
            if dst[0] == "c":
                yield dst, total, new_unit, len(seen) + 1
            else:
                yield from self.follow(dst, new_unit, total, where, seen + (dst,))

    def links(self):
        links = []
        for node in dict.fromkeys(e[0] for e in self.edges):
            if node[0] == "c":
                unit = self.comp_connectors[node[1]][node[2]].unit
                for (_, target, inp), trans, arrives, _ in self.follow(
                        node, unit, None, f"{node[1]}.{node[2]}"):
                    links.append(Link(node[1], node[2], target, inp, trans, arrives))
                    if arrives and not self.comp_connectors[target][inp].unit:
                        self.note(f"{self.file}: link {links[-1]}", f"arrives in '{arrives}'; "
                                  "the input declares no unit, check it against the FMU")
        return links

    def experiment(self, root, system, where):
        experiment = Experiment()
        default = root.find(q("ssd:DefaultExperiment"))
        if default is not None:
            w = f"{self.file}: DefaultExperiment"
            self.check(default, w, {"startTime", "stopTime"}, ["ssd:Annotations"])
            experiment.start_time = float(default.get("startTime", 0.0))
            if default.get("stopTime") is not None:
                experiment.stop_time = float(default.get("stopTime"))
            osp = self.annotations(default, w, (OSP_ANNOTATION,)).get(OSP_ANNOTATION)
            step = osp and osp[0].find("osp:Algorithm/osp:FixedStepAlgorithm", NS)
            if step is not None and step.get("baseStepSize"):
                experiment.step_size = float(step.get("baseStepSize"))
                self.note(osp[1], "communication step: FixedStepAlgorithm baseStepSize")
            elif osp:
                self.note(osp[1], "ignored: no osp:FixedStepAlgorithm baseStepSize")
        oms = self.oms
        step = oms and oms[0].find("oms:Annotations/oms:SimulationInformation/"
                                   "oms:FixedStepMaster", NS)
        if step is not None and step.get("stepSize") and experiment.step_size is None:
            experiment.step_size = float(step.get("stepSize"))
            self.note(oms[1], "communication step: OMSimulator FixedStepMaster stepSize")
        elif oms and step is not None and experiment.step_size is not None:
            self.note(oms[1], "not used: the OSP step comes first")
        elif oms and solver_of(oms[0], NS)[0] is None:
            self.note(oms[1], "ignored: no FixedStepMaster")
        return experiment

    # -- parameters ---------------------------------------------------------------------

    def add_bindings(self, el, level, where):
        holder = el.find(q("ssd:ParameterBindings"))
        for i, b in enumerate([] if holder is None else holder, 1):
            self.bindings.append((level, b, f"{where}/ParameterBindings/ParameterBinding[{i}]"))

    def bind(self, level, b, where):
        """Apply one ParameterBinding; called lowest level first (see the docstring)."""
        self.check(b, where, BASE | {"type", "source", "sourceBase", "prefix"},
                   ["ssd:ParameterValues", "ssd:ParameterMapping", "ssd:Annotations"])
        _source_kind(b, where, "application/x-ssp-parameter-set")
        inline = b.find(q("ssd:ParameterValues"))
        if (b.get("source") is None) == (inline is None):
            raise SsdError(f"{where}: needs either a source or ParameterValues, not both")
        if inline is None:
            name = self.resolve(b.get("source"), where)
            pset, pw = self.parse(name, where, "ssv:ParameterSet"), name
        else:
            pset = _only(inline, "ssv:ParameterSet", f"{where}/ParameterValues")
            pw = f"{where}/ParameterValues"
        values = self.parameter_set(pset, f"{pw}: ParameterSet[{pset.get('name')}]",
                                    b.get("prefix", ""))
        mapping = b.find(q("ssd:ParameterMapping"))
        if mapping is not None:
            values = self.mapped(values, mapping, f"{where}/ParameterMapping")
        given = {}                       # (component, variable) -> (rank, value, where)
        for name, (value, unit, units, own, pw) in values.items():
            targets = list(self.targets(level, name, pw, unit, units, own))
            if targets and not any(node for node, *_ in targets):
                continue                   # a system connector feeding nothing: unconnected
            if not targets:
                raise SsdError(f"{pw}: '{name}' reaches no component variable (no element "
                               f"or connected connector of that name)")
            for (_, flat, var), trans, arrives, via in filter(lambda t: t[0], targets):
                decl = self.comp_connectors[flat].get(var)
                if arrives and not (decl and decl.unit):
                    if own:
                        raise SsdError(f"{pw}: a value in '{arrives}' transformed for a "
                                       "target that declares no unit: the unit conversion "
                                       "cannot be ordered before the transformation")
                    self.parameter_units[flat, var] = arrives
                if trans and trans.kind == "linear" and not isinstance(value, float):
                    raise SsdError(f"{pw}: a linear transformation of a non-Real value")
                new = trans.apply(value) if trans else value
                rank = via[0] if via else 0
                same = given.get((flat, var))
                if same and same[0] == rank and same[1] != new:    # two connections in
                    raise SsdError(f"{pw}: gives {flat}.{var} the value {new!r}; {same[2]} "
                                   f"gives it {same[1]!r}, at the same level and through "
                                   "as many connections: no precedence decides")
                given[flat, var] = rank, new, pw
                self.apply(flat, var, new, (rank, via and via[1]), pw)
        self.note(where, f"{len(values)} parameter value(s) bound")

    def apply(self, flat, var, value, rank, where):
        """Give ``flat.var`` the value unless one that wins over it is there. ``rank``:
        (connections the value passed, the system connector it was bound to), (0, None)
        for a binding of the variable itself. Bindings are met lowest level first, in
        document order, so among equal ranks the later one wins (SSP 5.2.3). A value
        that a connection brings wins over any binding of its target: a binding gives a
        start value before initialisation (5.2.3), a connection the value the target has
        (5.3.2), and only one connection may feed it (5.3.2.1); of two along one chain of
        connections the value bound upstream is the one the chain carries."""
        old = self.applied.get((flat, var))
        new = rank, value, where
        win, lose = (old, new) if old and old[0][0] > rank[0] else (new, old)
        if lose and lose[0][0] != win[0][0] and lose[1] != win[1]:
            self.note(lose[2], f"{flat}.{var}: the run uses {win[1]!r}, which the parameter "
                      f"connection from {win[0][1]} brings ({win[2]}), not the start value "
                      f"{lose[1]!r} bound here: a connection overrides a binding (SSP 5.2.3, "
                      "5.3.2)")
        self.applied[flat, var] = win
        self.parameters.setdefault(flat, {})[var] = win[1]

    def targets(self, level, name, where, unit, units, own):
        """((component node, transformation, unit it arrives in, via)) of the value
        ``name`` at ``level``: its unit (None: suppressed or none) converted to the
        target connector's, then its mapping's transformation ``own``, then along
        connections; ``via``: None for the variable itself, else (connections passed,
        the system connector it is bound to)."""
        def first(decl):
            conv = conversion(unit, decl.unit, units, where) if unit and decl and \
                decl.unit else None
            return chain(conv, own), (decl.unit if decl and decl.unit else unit)
        if level[0] == "component":
            trans, arrives = first(self.comp_connectors[level[1]].get(name))
            yield ("c", level[1], name), trans, arrives, None
            return
        path = level[1]
        if name in self.sys_connectors[path]:
            self.bound.add(("s", path, name))
            trans, arrives = first(self.sys_connectors[path][name])
            yield None, None, None, None          # it names a connector, even if a dead end
            via = f"connector '{name}' of system '{'.'.join(path) or 'top'}'"
            for node, total, unit_in, hops in self.follow(("s", path, name), arrives, trans,
                                                          where):
                yield node, total, unit_in, (hops, via)
        for element, (kind, ref) in self.systems[path].items():
            if name.startswith(element + "."):       # every match: SSP's "punning"
                rest = name[len(element) + 1:]
                if kind == "component":
                    trans, arrives = first(self.comp_connectors[ref].get(rest))
                    yield ("c", ref, rest), trans, arrives, None
                else:
                    yield from self.targets(("system", ref), rest, where, unit, units, own)

    def parameter_set(self, pset, where, prefix):
        """{prefixed name: (value, unit, units, None, where)} of an ssv:ParameterSet."""
        self.check(pset, where, TOP, ["ssv:Parameters", "ssv:Enumerations", "ssv:Units",
                                      "ssv:Annotations"])
        units = {**self.units, **read_units(pset.find(q("ssv:Units")), where)}
        enums = enumeration_items(pset.find(q("ssv:Enumerations")))
        self.annotations(pset, where)
        out = {}
        holder = pset.find(q("ssv:Parameters"))
        if holder is None:
            raise SsdError(f"{where}: no Parameters")
        for p in holder:
            w = f"{where}/Parameters/Parameter[{p.get('name')}]"
            if p.find(q("ssc:Dimension")) is not None:
                raise SsdError(f"{w}: array parameters are not supported")
            self.check(p, w, BASE | {"name"}, ["ssv:Annotations"] + [f"ssv:{t}" for t in TYPES])
            self.annotations(p, w)
            v = [t for t in p if local(t.tag) in TYPES]
            if prefix + p.get("name") in out:
                raise SsdError(f"{w}: a second Parameter of that name in the set")
            if len(v) != 1:
                raise SsdError(f"{w}: needs exactly one typed value")
            kind, v = local(v[0].tag), v[0]
            if kind in SSP2_TYPES and pset.get("version") == "1.0":
                raise SsdError(f"{w}: ssv:{kind} is SSP 2.0; the file says version 1.0")
            self.check(v, f"{w}/{kind}", {"value"} | VALUE_ATTRIBUTES.get(kind, set()),
                       ["ssv:Value"] if kind in LISTED else [])
            texts = [x.get("value") for x in v] if len(v) else [v.get("value")]
            if kind not in LISTED and texts[0] is not None:
                texts = texts[0].split()              # an xs:list in SSP 2.0
            if len(texts) != 1 or texts[0] is None:
                raise SsdError(f"{w}: needs one value (array values are not supported)")
            items = enums.get(v.get("name"), {})
            if kind == "Enumeration" and texts[0] in items:
                value = items[texts[0]]
            elif kind == "Enumeration":          # an item name, or tools' integer value
                value = typed("Int64", texts[0], f"{w}: not an item of a known enumeration "
                              f"{v.get('name') or '(no name= with Enumerations)'}, nor an")
            else:
                value = typed(kind, texts[0], w)
            out[prefix + p.get("name")] = (value, v.get("unit"), units, None, w)
        return out

    def mapped(self, values, el, where):
        """The values an ssd:ParameterMapping keeps (only the mapped ones, SSP 5.2.3),
        renamed, with their entries' transformations."""
        self.check(el, where, BASE | {"type", "source", "sourceBase"}, ["ssm:ParameterMapping"])
        _source_kind(el, where, "application/x-ssp-parameter-mapping")
        if el.get("source") is not None:
            if len(el):
                raise SsdError(f"{where}: has a source and content")
            name = self.resolve(el.get("source"), where)
            mapping = self.parse(name, where, "ssm:ParameterMapping")
            where = f"{name}: ParameterMapping"
        else:
            mapping = _only(el, "ssm:ParameterMapping", where)
        self.check(mapping, where, TOP, ["ssm:MappingEntry", "ssm:Annotations"])
        self.annotations(mapping, where)
        out = {}
        for entry in mapping.findall(q("ssm:MappingEntry")):
            source, target = entry.get("source"), entry.get("target")
            w = f"{where}/MappingEntry[{source} -> {target}]"
            self.check(entry, w, BASE | {"source", "target", "suppressUnitConversion"},
                       ["ssm:Annotations"] + [f"ssc:{t}" for t in TRANSFORMATIONS])
            self.annotations(entry, w)
            if source not in values:
                raise SsdError(f"{w}: its source '{source}' is not in the parameter set")
            if target in out:
                raise SsdError(f"{w}: a second entry for that target")
            value, unit, units, _, pw = values[source]
            trans = [t for t in entry if local(t.tag) in TRANSFORMATIONS]
            trans = transformation(trans[0], w) if trans else None
            suppress = _boolean(entry, "suppressUnitConversion", w)
            out[target] = (value, None if suppress else unit, units, trans, w)
            self.note(w, "mapped" + (f", {trans.text}" if trans else ""))
        for name in set(values) - {e.get("source") for e in mapping}:
            self.note(values[name][4], "not applied: the binding's mapping leaves it out")
        return out


def _boolean(el, name, where):
    text = el.get(name, "false")
    if text not in ("true", "false", "1", "0"):
        raise SsdError(f"{where}: {name}=\"{text}\" is not a boolean")
    return text in ("true", "1")


def _only(el, tag, where):
    """The one child ``tag`` of el, refusing anything else."""
    children = list(el)
    if len(children) != 1 or children[0].tag != q(tag):
        raise SsdError(f"{where}: must hold exactly one {tag}")
    return children[0]


def _source_kind(el, where, mime):
    if el.get("type", mime) != mime:
        raise SsdError(f"{where}: type=\"{el.get('type')}\": only {mime} is read")
    if el.get("sourceBase", "SSD") != "SSD":
        raise SsdError(f"{where}: sourceBase=\"{el.get('sourceBase')}\": only sources "
                       "relative to the SSD are read")


def ssd_names(source):
    """The .ssd files at the root of an archive (or the bare .ssd)."""
    return sorted(n for n in _Archive(source).names if "/" not in n and n.endswith(".ssd"))


def read_structure(source, ssd_name=None):
    """The flat Structure of an .ssp archive, an unpacked archive folder or a bare .ssd
    file. ``ssd_name`` selects another SSD of the archive than SystemStructure.ssd, with
    or without its ``.ssd`` (libcosim's ``--ssd`` takes the name without it)."""
    archive = _Archive(source)
    names = sorted(n for n in archive.names if "/" not in n and n.endswith(".ssd"))
    if ssd_name is not None and ssd_name not in names and f"{ssd_name}.ssd" in names:
        ssd_name = f"{ssd_name}.ssd"
    if archive.bare:
        if ssd_name not in (None, archive.bare):
            raise SsdError(f"{source}: a bare SSD file; --ssd {ssd_name} selects nothing")
        ssd_name = archive.bare
    elif ssd_name is None:
        ssd_name = DEFAULT_SSD
    if ssd_name not in names:
        raise SsdError(f"{archive.path.name}: no {ssd_name}; its SSD files: "
                       f"{', '.join(names) or 'none'}")
    return _Reader(archive, ssd_name).read()
