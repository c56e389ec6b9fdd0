"""The SSP reader's elements (``ssd.py``): systems, components and their connectors,
connections, the solver and step annotations, the default experiment, and the
flattening of nested systems into links between component connectors (a connection
may run through system connectors over any number of levels, its direction given by the
connectors' kinds, SSP 2.0 5.3.2.1). Apart from the parameter bindings
(``ssd_bindings``), which follow these links but read other files (.ssv, .ssm).
"""
from dataclasses import dataclass

from .ssd_solvers import solution, solver_of
from .ssd_units import (FLOATS, SSP2_TYPES, TRANSFORMATIONS, TYPES, SsdError, chain,
                        conversion, local, transformation)
from .ssd_xml import BASE, NS, XmlReader, boolean, q

OSP_ANNOTATION, OMS_ANNOTATION = "com.opensimulationplatform", "org.openmodelica"
CLOCK_ATTRIBUTES = {"intervalVariability", "intervalDecimal", "shiftDecimal",
                    "supportsFraction", "resolution", "intervalCounter", "shiftCounter",
                    "priority"}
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


@dataclass(frozen=True)
class Connector:
    kind: str
    type: str = None
    unit: str = None
    enumeration: str = None


class Elements(XmlReader):
    """Reads the system tree into the reader's tables (``ssd._Reader`` holds them):
    components, connectors, edges between connector nodes, then the links."""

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
                           boolean(c, "suppressUnitConversion", w), w))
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
