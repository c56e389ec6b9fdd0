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

The reader is in parts, one concern each: the archive's files (``ssd_archive``), the XML
checks every element goes through (``ssd_xml``), the elements and their flattening
(``ssd_elements``), the parameter bindings (``ssd_bindings``); units, transformations and
values (``ssd_units``) and solver annotations (``ssd_solvers``). This module joins them
into one reader and gives its result, the ``Structure``; ``read_values`` reads a
parameter set (.ssv) on its own, as a binding's is read.
"""
import posixpath
from dataclasses import dataclass, field
from pathlib import Path

from .ssd_archive import Archive
from .ssd_bindings import Bindings
from .ssd_elements import Elements, Experiment
from .ssd_units import SsdError, enumeration_items, read_units
from .ssd_xml import TOP, q

DEFAULT_SSD = "SystemStructure.ssd"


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


class _Reader(Elements, Bindings):
    """One SSD read: the elements first, then the links, then the bindings."""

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


def ssd_names(source):
    """The .ssd files at the root of an archive (or the bare .ssd)."""
    return sorted(n for n in Archive(source).names if "/" not in n and n.endswith(".ssd"))


def read_structure(source, ssd_name=None):
    """The flat Structure of an .ssp archive, an unpacked archive folder or a bare .ssd
    file. ``ssd_name`` selects another SSD of the archive than SystemStructure.ssd, with
    or without its ``.ssd`` (libcosim's ``--ssd`` takes the name without it)."""
    archive = Archive(source)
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


class _File:
    """One file on disk as the reader's archive: a parameter set read on its own."""
    zip = None

    def __init__(self, path):
        self.path = path

    def read(self, name, where):
        try:
            return self.path.read_bytes()
        except OSError as error:
            raise SsdError(f"{where}: {error.strerror or error}") from None


def read_values(path):
    """{name: (value, unit or None)} of the SSP 1.0 or 2.0 parameter set (.ssv) at
    ``path``, in the file's order, every element checked as a bound set's is
    (``ssd_bindings``): one SsdError naming the file and the parameter."""
    path = Path(path)
    reader = _Reader(_File(path), path.name)
    reader.units = {}
    root = reader.parse(str(path), str(path), "ssv:ParameterSet")
    values = reader.set_values(root, f"{path}: ParameterSet[{root.get('name')}]", "")
    return {name: (value, unit) for name, (value, unit, *_) in values.items()}
