"""The SSP reader's parameter bindings (``ssd.py``): ParameterBindings of every system and
component, inline or in an .ssv file, with their ``prefix`` and .ssm mappings, applied in
SSP's order of precedence (the module docstring of ``ssd`` says which value wins) and
carried along parameter connections to the component variables they reach. Apart from
the elements (``ssd_elements``), whose connectors and edges it follows.
"""
from .ssd_units import (SSP2_TYPES, TRANSFORMATIONS, TYPES, SsdError, chain, conversion,
                        enumeration_items, local, read_units, transformation, typed)
from .ssd_xml import BASE, TOP, XmlReader, boolean, only, q, source_kind

VALUE_ATTRIBUTES = {"Real": {"unit"}, "Float64": {"unit"}, "Float32": {"unit"},
                    "Enumeration": {"name"}, "Binary": {"mime-type"}}
LISTED = {"String", "Enumeration", "Binary"}     # may give their value as ssv:Value children


class Bindings(XmlReader):
    """Applies the ParameterBindings the element reader gathered (``bindings``) to the
    reader's ``parameters``, after the links are known."""

    def add_bindings(self, el, level, where):
        holder = el.find(q("ssd:ParameterBindings"))
        for i, b in enumerate([] if holder is None else holder, 1):
            self.bindings.append((level, b, f"{where}/ParameterBindings/ParameterBinding[{i}]"))

    def bind(self, level, b, where):
        """Apply one ParameterBinding; called lowest level first (see the docstring)."""
        self.check(b, where, BASE | {"type", "source", "sourceBase", "prefix"},
                   ["ssd:ParameterValues", "ssd:ParameterMapping", "ssd:Annotations"])
        source_kind(b, where, "application/x-ssp-parameter-set")
        inline = b.find(q("ssd:ParameterValues"))
        if (b.get("source") is None) == (inline is None):
            raise SsdError(f"{where}: needs either a source or ParameterValues, not both")
        if inline is None:
            name = self.resolve(b.get("source"), where)
            pset, pw = self.parse(name, where, "ssv:ParameterSet"), name
        else:
            pset = only(inline, "ssv:ParameterSet", f"{where}/ParameterValues")
            pw = f"{where}/ParameterValues"
        values = self.set_values(pset, f"{pw}: ParameterSet[{pset.get('name')}]",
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

    def set_values(self, pset, where, prefix):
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
        source_kind(el, where, "application/x-ssp-parameter-mapping")
        if el.get("source") is not None:
            if len(el):
                raise SsdError(f"{where}: has a source and content")
            name = self.resolve(el.get("source"), where)
            mapping = self.parse(name, where, "ssm:ParameterMapping")
            where = f"{name}: ParameterMapping"
        else:
            mapping = only(el, "ssm:ParameterMapping", where)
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
            suppress = boolean(entry, "suppressUnitConversion", w)
            out[target] = (value, None if suppress else unit, units, trans, w)
            self.note(w, "mapped" + (f", {trans.text}" if trans else ""))
        for name in set(values) - {e.get("source") for e in mapping}:
            self.note(values[name][4], "not applied: the binding's mapping leaves it out")
        return out
