"""The strict SSP 1.0 / 2.0 reader (heli_cosim.system.ssd) on archives the tests
write: hand-written SSD, SSV and SSM files zipped with dummy FMU files (reading the
structure opens no FMU), and our own exported archive."""
import math
import tempfile
import zipfile

import pytest

from heli_cosim.cli.main import main
from heli_cosim.errors import HeliCosimError
from heli_cosim.system.ssd import SsdError, read_structure
from heli_cosim.ssp.archive import read_ssp
from support.ssd_text import NS, component, connection, connections, connector, elements, ssd

UNITS = """<ssd:Units>
  <ssc:Unit name="rad"><ssc:BaseUnit rad="1"/></ssc:Unit>
  <ssc:Unit name="deg"><ssc:BaseUnit rad="1" factor="0.017453292519943295"/></ssc:Unit>
  <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
</ssd:Units>"""


def parameter_set(*parameters, version="2.0", extra=""):
    return (f'<ssv:ParameterSet {NS} version="{version}" name="p"><ssv:Parameters>'
            f'{"".join(parameters)}</ssv:Parameters>{extra}</ssv:ParameterSet>')


def parameter(name, type_, value, extra=""):
    return f'<ssv:Parameter name="{name}"><ssv:{type_} value="{value}"{extra}/></ssv:Parameter>'


def inline(*parameters, attrs=""):
    return (f'<ssd:ParameterBindings><ssd:ParameterBinding{attrs}><ssd:ParameterValues>'
            f'{parameter_set(*parameters)}</ssd:ParameterValues></ssd:ParameterBinding>'
            '</ssd:ParameterBindings>')


def archive(path, ssd_text, fmus=(), **files):
    """An .ssp zip: SystemStructure.ssd, dummy FMUs resources/NAME.fmu, other files."""
    with zipfile.ZipFile(path, "w") as z:
        if ssd_text is not None:
            z.writestr("SystemStructure.ssd", ssd_text)
        for name in fmus:
            z.writestr(f"resources/{name}.fmu", b"not an FMU: never opened here")
        for name, text in files.items():
            z.writestr(name, text)
    return path


def two_blocks(body_inner="", conn_inner="", conn_attrs="", out_unit=None, in_unit=None,
               out_type="Real", in_type="Real", after=""):
    return ssd(elements(component("a", connector("y", "output", out_type, out_unit)),
                        component("b", connector("u", "input", in_type, in_unit)))
               + connections(connection("a", "y", "b", "u", conn_inner, conn_attrs))
               + body_inner, after=after)


def read(tmp_path, text, fmus=("a", "b"), **files):
    return read_structure(archive(tmp_path / "t.ssp", text, fmus, **files))


# -- versions, flattening, connections --------------------------------------------------

def test_ssp_2_0_is_read_with_fmi3_types(tmp_path):
    text = ssd(elements(component("a", connector("y", "output", "Float32"),
                                  connector("n", "output", "UInt16")),
                        component("b", connector("u", "input", "Float64"),
                                  connector("k", "input", "Int8")))
               + connections(connection("a", "y", "b", "u"), connection("a", "n", "b", "k")))
    s = read(tmp_path, text)
    assert s.version == "2.0" and s.components == {"a": "resources/a.fmu",
                                                   "b": "resources/b.fmu"}
    assert [str(c) for c in s.connections] == ["a.y -> b.u", "a.n -> b.k"]
    assert all(c.transformation is None for c in s.connections)


def test_ssp_1_0_is_read_and_other_versions_are_refused(tmp_path):
    text = two_blocks().replace('version="2.0"', 'version="1.0"')
    assert read(tmp_path, text).version == "1.0"
    with pytest.raises(SsdError, match=r'version="1.1": only SSP 1.0 and 2.0'):
        read(tmp_path, text.replace('version="1.0"', 'version="1.1"'))
    with pytest.raises(SsdError, match=r"Connector\[y\]: ssc:Float64 is SSP 2.0; the file says "
                                       "version 1.0"):
        read(tmp_path, text.replace("ssc:Real", "ssc:Float64"))


NESTED = ssd(
    elements(
        component("c", connector("y", "output"), connector("u", "input")),
        '<ssd:System name="sub"><ssd:Connectors>' + connector("U", "input")
        + connector("Y", "output") + '</ssd:Connectors>' + elements(
            component("a", connector("y", "output"), connector("v", "input")),
            '<ssd:System name="inner"><ssd:Connectors>' + connector("U", "input")
            + '</ssd:Connectors>' + elements(component("b", connector("u", "input")))
            + connections(connection(None, "U", "b", "u")) + '</ssd:System>')
        + connections(connection("a", "y", None, "Y"),
                      connection(None, "U", "inner", "U"),
                      connection("a", "y", "a", "v")) + '</ssd:System>')
    + connections(connection("sub", "Y", "c", "u"), connection("c", "y", "sub", "U")))


def test_nested_systems_are_flattened_with_links_across_levels(tmp_path):
    s = read(tmp_path, NESTED, fmus=("a", "b", "c"))
    assert s.components == {"c": "resources/c.fmu", "sub.a": "resources/a.fmu",
                            "sub.inner.b": "resources/b.fmu"}
    assert sorted(map(str, s.connections)) == ["c.y -> sub.inner.b.u", "sub.a.y -> c.u",
                                               "sub.a.y -> sub.a.v"]
    assert s.unconnected == []


def test_the_data_flow_follows_the_kinds_not_start_and_end(tmp_path):
    text = two_blocks().replace('startElement="a" startConnector="y" endElement="b" '
                                'endConnector="u"',
                                'startElement="b" startConnector="u" endElement="a" '
                                'endConnector="y"')
    assert [str(c) for c in read(tmp_path, text).connections] == ["a.y -> b.u"]
    with pytest.raises(SsdError, match=r"Connection\[a.y -> b.u\]: a output connector cannot "
                                       "be connected to a output connector"):
        read(tmp_path, two_blocks().replace('kind="input"', 'kind="output"'))


def test_system_connectors_leading_nowhere_are_listed_as_unconnected(tmp_path):
    text = ssd('<ssd:Connectors>' + connector("Out", "output") + connector("In", "input")
               + '</ssd:Connectors>'
               + elements(component("a", connector("y", "output")),
                          component("b", connector("u", "input")))
               + connections(connection("a", "y", None, "Out"), connection(None, "In", "b", "u")))
    s = read(tmp_path, text)
    assert s.connections == []
    assert s.unconnected == ["a.y ends at connector 'Out' of system 'top', which feeds nothing",
                             "connector 'In' of system 'top' is fed by nothing"]


def test_a_flat_name_clash_is_refused(tmp_path):
    text = ssd(elements(component("sub.a"), '<ssd:System name="sub">'
                        + elements(component("a")) + '</ssd:System>'))
    with pytest.raises(SsdError, match=r"Component\[a\]: its flat name 'sub.a' is another "
                                       "component's"):
        read(tmp_path, text, fmus=("a", "sub.a"))


# -- transformations and units -----------------------------------------------------------

def test_linear_transformation(tmp_path):
    link, = read(tmp_path, two_blocks(conn_inner='<ssc:LinearTransformation factor="2" '
                                                 'offset="1"/>')).connections
    t = link.transformation
    assert (t.kind, t.factor, t.offset, t.apply(3.0)) == ("linear", 2.0, 1.0, 7.0)


def test_boolean_and_integer_mappings(tmp_path):
    boolean = ('<ssc:BooleanMappingTransformation><ssc:MapEntry source="true" target="false"/>'
               '<ssc:MapEntry source="false" target="true"/></ssc:BooleanMappingTransformation>')
    link, = read(tmp_path, two_blocks(conn_inner=boolean, out_type="Boolean",
                                      in_type="Boolean")).connections
    assert link.transformation.mapping == {True: False, False: True}
    assert link.transformation.apply(True) is False
    integer = ('<ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="10"/>'
               '<ssc:MapEntry source="-2" target="20"/></ssc:IntegerMappingTransformation>')
    link, = read(tmp_path, two_blocks(conn_inner=integer, out_type="Int32",
                                      in_type="Integer")).connections
    t = link.transformation
    assert (t.kind, t.mapping, t.apply(-2), t.apply(5)) == ("integer", {1: 10, -2: 20}, 20, 5)


def test_enumeration_mapping_by_item_names(tmp_path):
    enums = ('<ssd:Enumerations><ssc:Enumeration name="Gear"><ssc:Item name="low" value="1"/>'
             '<ssc:Item name="high" value="2"/></ssc:Enumeration>'
             '<ssc:Enumeration name="Mode"><ssc:Item name="slow" value="7"/>'
             '<ssc:Item name="fast" value="8"/></ssc:Enumeration></ssd:Enumerations>')
    mapping = ('<ssc:EnumerationMappingTransformation><ssc:MapEntry source="low" target="fast"/>'
               '</ssc:EnumerationMappingTransformation>')
    text = ssd(elements(
        component("a", '<ssd:Connector name="y" kind="output"><ssc:Enumeration name="Gear"/>'
                       '</ssd:Connector>'),
        component("b", '<ssd:Connector name="u" kind="input"><ssc:Enumeration name="Mode"/>'
                       '</ssd:Connector>'))
        + connections(connection("a", "y", "b", "u", mapping)), after=enums)
    link, = read(tmp_path, text).connections
    assert link.transformation.kind == "enumeration"
    assert link.transformation.mapping == {1: 8} and link.transformation.apply(1) == 8
    with pytest.raises(SsdError, match="EnumerationMappingTransformation: the item names need"):
        read(tmp_path, text.replace(enums, ""))


def test_a_transformation_must_fit_the_connectors(tmp_path):
    with pytest.raises(SsdError, match=r"Connection\[a.y -> b.u\]/LinearTransformation: is not "
                                       "valid for a Boolean connector"):
        read(tmp_path, two_blocks(conn_inner='<ssc:LinearTransformation factor="2"/>',
                                  out_type="Boolean", in_type="Boolean"))


def test_unit_conversion_deg_to_rad_then_the_linear_transformation(tmp_path):
    link, = read(tmp_path, two_blocks(out_unit="deg", in_unit="rad", after=UNITS)).connections
    assert link.transformation.apply(180.0) == pytest.approx(math.pi) and link.unit == "rad"
    link, = read(tmp_path, two_blocks(out_unit="deg", in_unit="rad", after=UNITS,
                                      conn_inner='<ssc:LinearTransformation factor="2" '
                                                 'offset="1"/>')).connections
    assert link.transformation.apply(180.0) == pytest.approx(2 * math.pi + 1)  # SSC 4.3.1
    assert link.transformation.text == "converted deg -> rad, then y = 2*x + 1"


def test_suppress_unit_conversion(tmp_path):
    link, = read(tmp_path, two_blocks(out_unit="deg", in_unit="rad", after=UNITS,
                                      conn_attrs=' suppressUnitConversion="true"')).connections
    assert link.transformation is None


def test_incompatible_or_undefined_units_are_refused(tmp_path):
    with pytest.raises(SsdError, match=r"Connection\[a.y -> b.u\]: units 'deg' \(rad\^1\) and "
                                       r"'m' \(m\^1\) have different base units"):
        read(tmp_path, two_blocks(out_unit="deg", in_unit="m", after=UNITS))
    with pytest.raises(SsdError, match="unit 'deg' is not defined in the file's Units"):
        read(tmp_path, two_blocks(out_unit="deg", in_unit="rad"))


def test_units_convert_across_a_system_connector_without_a_unit(tmp_path):
    text = ssd(elements(component("a", connector("y", "output", unit="deg")),
                        '<ssd:System name="sub"><ssd:Connectors>' + connector("U", "input")
                        + '</ssd:Connectors>' + elements(component("b", connector(
                            "u", "input", unit="rad")))
                        + connections(connection(None, "U", "b", "u")) + '</ssd:System>')
               + connections(connection("a", "y", "sub", "U")), after=UNITS)
    link, = read(tmp_path, text).connections
    assert str(link) == "a.y -> sub.b.u"
    assert link.transformation.apply(90.0) == pytest.approx(math.pi / 2)


# -- parameters -----------------------------------------------------------------------------

def test_inline_parameter_bindings_on_a_component_are_typed(tmp_path):
    values = inline(parameter("k", "Real", "2.5"), parameter("n", "Integer", "3"),
                    parameter("on", "Boolean", "true"), parameter("label", "String", "x y"),
                    parameter("f", "Float32", "0.5"), parameter("w", "UInt64", "18446744073709551615"),
                    parameter("blob", "Binary", "0aff"))
    s = read(tmp_path, ssd(elements(component("a", inner=values))), fmus=("a",))
    assert s.parameters == {"a": {"k": 2.5, "n": 3, "on": True, "label": "x y", "f": 0.5,
                                  "w": 2**64 - 1, "blob": b"\n\xff"}}


def test_an_ssv_file_bound_at_the_system_with_a_prefix(tmp_path):
    binding = ('<ssd:ParameterBindings><ssd:ParameterBinding source="resources/a.ssv" '
               'prefix="a."/></ssd:ParameterBindings>')
    ssv = parameter_set(parameter("k", "Real", "4"),
                        parameter("mode", "Enumeration", "fast", ' name="M"'),
                        extra='<ssv:Enumerations><ssc:Enumeration name="M">'
                              '<ssc:Item name="fast" value="3"/></ssc:Enumeration>'
                              '</ssv:Enumerations>')
    s = read(tmp_path, ssd(binding + elements(component("a"))), fmus=("a",),
             **{"resources/a.ssv": ssv})
    assert s.parameters == {"a": {"k": 4.0, "mode": 3}}


SSM = (f'<ssm:ParameterMapping {NS} version="1.0">'
       '<ssm:MappingEntry source="gain_deg" target="a.gain">'
       '<ssc:LinearTransformation factor="0.5" offset="1"/></ssm:MappingEntry>'
       '<ssm:MappingEntry source="n" target="a.count"/></ssm:ParameterMapping>')


def test_an_ssm_mapping_renames_transforms_and_keeps_only_mapped_values(tmp_path):
    binding = ('<ssd:ParameterBindings><ssd:ParameterBinding source="p.ssv">'
               '<ssd:ParameterMapping source="m.ssm"/></ssd:ParameterBinding>'
               '</ssd:ParameterBindings>')
    ssv = parameter_set(parameter("gain_deg", "Real", "4"), parameter("n", "Integer", "2"),
                        parameter("unused", "Real", "9"))
    s = read(tmp_path, ssd(binding + elements(component("a"))), fmus=("a",),
             **{"p.ssv": ssv, "m.ssm": SSM})
    assert s.parameters == {"a": {"gain": 3.0, "count": 2}}
    assert any(what.startswith("not applied") and "Parameter[unused]" in where
               for where, what in s.elements)
    with pytest.raises(SsdError, match=r"m.ssm: ParameterMapping/MappingEntry\[n -> a.count\]: "
                                       "its source 'n' is not in the parameter set"):
        read(tmp_path, ssd(binding + elements(component("a"))), fmus=("a",),
             **{"p.ssv": parameter_set(parameter("gain_deg", "Real", "4")), "m.ssm": SSM})


def test_a_parameter_in_deg_reaches_a_connector_in_rad(tmp_path):
    ssv = parameter_set(parameter("a.angle", "Real", "180", ' unit="deg"'))
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="p.ssv"/></ssd:ParameterBindings>'
    s = read(tmp_path, ssd(binding + elements(component("a", connector(
        "angle", "parameter", unit="rad"))), after=UNITS), fmus=("a",), **{"p.ssv": ssv})
    assert s.parameters["a"]["angle"] == pytest.approx(math.pi)
    s = read(tmp_path, ssd(binding + elements(component("a")), after=UNITS), fmus=("a",),
             **{"p.ssv": ssv})          # no connector: the unit is left for the FMU check
    assert s.parameters["a"]["angle"] == 180.0 and s.parameter_units == {("a", "angle"): "deg"}


def test_precedence_higher_level_wins_then_the_later_binding(tmp_path):
    """SSP 1.0 5.2.3: the system's binding beats the sub-system's, which beats the
    component's; at one level the later binding wins."""
    component_level = ('<ssd:ParameterBindings>'
                       '<ssd:ParameterBinding><ssd:ParameterValues>'
                       + parameter_set(parameter("k", "Real", "1"), parameter("j", "Real", "1"),
                                       parameter("i", "Real", "1"))
                       + '</ssd:ParameterValues></ssd:ParameterBinding>'
                       '<ssd:ParameterBinding><ssd:ParameterValues>'
                       + parameter_set(parameter("i", "Real", "2"))
                       + '</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>')
    sub = ('<ssd:System name="sub">' + inline(parameter("c.k", "Real", "10"),
                                              parameter("c.j", "Real", "10"))
           + elements(component("c", inner=component_level)) + '</ssd:System>')
    s = read(tmp_path, ssd(inline(parameter("sub.c.k", "Real", "100")) + elements(sub)),
             fmus=("c",))
    assert s.parameters == {"sub.c": {"k": 100.0, "j": 10.0, "i": 2.0}}


def test_a_value_bound_to_a_system_connector_reaches_what_it_feeds(tmp_path):
    sub = ('<ssd:System name="sub"><ssd:Connectors>' + connector("G", "parameter")
           + '</ssd:Connectors>' + elements(component("c", connector("g", "parameter")))
           + connections(connection(None, "G", "c", "g",
                                    '<ssc:LinearTransformation factor="10"/>')) + '</ssd:System>')
    s = read(tmp_path, ssd(inline(parameter("sub.G", "Real", "0.5")) + elements(sub)),
             fmus=("c",))
    assert s.parameters == {"sub.c": {"g": 5.0}} and s.unconnected == []


def test_a_parameter_connection_overrides_a_binding_of_its_target(tmp_path):
    """OMSimulator's case: one parameter set binds the system connector K = 30, connected
    to a.k, and a.k = 10 itself. The binding gives a start value, the connection the
    value (SSP 5.2.3, 5.3.2): 30, in either order, and one line says which won."""
    for order in ((("K", "30"), ("a.k", "10")), (("a.k", "10"), ("K", "30"))):
        text = ssd('<ssd:Connectors>' + connector("K", "parameter") + '</ssd:Connectors>'
                   + inline(*(parameter(n, "Real", v) for n, v in order))
                   + elements(component("a", connector("k", "parameter")))
                   + connections(connection("", "K", "a", "k")))  # "": OMSimulator's system
        s = read(tmp_path, text, fmus=("a",))
        assert s.parameters == {"a": {"k": 30.0}}
        said = [what for where, what in s.elements if what.startswith("a.k: ")]
        assert said == ["a.k: the run uses 30.0, which the parameter connection from "
                        "connector 'K' of system 'top' brings (SystemStructure.ssd: "
                        "System[top]/ParameterBindings/ParameterBinding[1]/ParameterValues: "
                        "ParameterSet[p]/Parameters/Parameter[K]), not the start value 10.0 "
                        "bound here: a connection overrides a binding (SSP 5.2.3, 5.3.2)"]
    s = read(tmp_path, text.replace('"10"', '"30"'), fmus=("a",))
    assert s.parameters == {"a": {"k": 30.0}}
    assert not [what for where, what in s.elements if what.startswith("a.k: ")]


def test_a_connection_overrides_a_higher_levels_binding_of_its_target(tmp_path):
    """The top system binds sub.c.g = 1 (the higher level); sub binds its connector G = 5,
    which feeds c.g: the connection still gives c.g its value. Top's sub.G = 7 is a
    binding of that connector at a higher level: it wins over sub's G = 5."""
    sub = ('<ssd:System name="sub"><ssd:Connectors>' + connector("G", "parameter")
           + '</ssd:Connectors>' + inline(parameter("G", "Real", "5"))
           + elements(component("c", connector("g", "parameter")))
           + connections(connection(None, "G", "c", "g")) + '</ssd:System>')
    s = read(tmp_path, ssd(inline(parameter("sub.c.g", "Real", "1")) + elements(sub)),
             fmus=("c",))
    assert s.parameters == {"sub.c": {"g": 5.0}}
    s = read(tmp_path, ssd(inline(parameter("sub.c.g", "Real", "1"),
                                  parameter("sub.G", "Real", "7")) + elements(sub)),
             fmus=("c",))
    assert s.parameters == {"sub.c": {"g": 7.0}}


def test_two_connections_bringing_one_variable_two_values_are_refused(tmp_path):
    """Two system connectors feeding a.k, bound in one set to two values: SSP allows one
    connection into a parameter (5.3.2.1), no rule decides, neither value is guessed."""
    text = ssd('<ssd:Connectors>' + connector("K", "parameter") + connector("L", "parameter")
               + '</ssd:Connectors>'
               + inline(parameter("K", "Real", "30"), parameter("L", "Real", "10"))
               + elements(component("a", connector("k", "parameter")))
               + connections(connection("", "K", "a", "k"), connection("", "L", "a", "k")))
    with pytest.raises(SsdError, match=r"Parameter\[L\]: gives a.k the value 10.0; .*"
                                       r"Parameter\[K\] gives it 30.0, at the same level and "
                                       "through as many connections: no precedence decides"):
        read(tmp_path, text, fmus=("a",))


def test_a_value_for_a_system_connector_feeding_nothing_is_listed(tmp_path):
    text = ssd('<ssd:Connectors>' + connector("In", "input") + '</ssd:Connectors>'
               + inline(parameter("In", "Real", "1")) + elements(component("a")))
    s = read(tmp_path, text, fmus=("a",))
    assert s.parameters == {} and len(s.unconnected) == 1
    assert s.unconnected[0].endswith("Parameter[In] ends at connector 'In' of system 'top', "
                                     "which feeds nothing")


def test_a_value_that_reaches_nothing_is_refused(tmp_path):
    with pytest.raises(SsdError, match=r"Parameter\[b.k\]: 'b.k' reaches no component "
                                       "variable"):
        read(tmp_path, ssd(inline(parameter("b.k", "Real", "1")) + elements(component("a"))),
             fmus=("a",))


# -- selection of the SSD, folders, our own archive ---------------------------------------

def test_ssd_selection_among_several(tmp_path):
    path = archive(tmp_path / "v.ssp", two_blocks(), ("a", "b"),
                   **{"VarB.ssd": ssd(elements(component("a")), system="varB")})
    assert set(read_structure(path).components) == {"a", "b"}
    assert set(read_structure(path, "VarB.ssd").components) == {"a"}
    with pytest.raises(SsdError, match=r"v.ssp: no VarC.ssd; its SSD files: "
                                       r"SystemStructure.ssd, VarB.ssd"):
        read_structure(path, "VarC.ssd")
    path = archive(tmp_path / "w.ssp", None, ("a",),
                   **{"VarA.ssd": two_blocks(), "VarB.ssd": two_blocks()})
    with pytest.raises(SsdError, match=r"w.ssp: no SystemStructure.ssd; its SSD files: "
                                       r"VarA.ssd, VarB.ssd"):
        read_structure(path)


def test_an_unpacked_archive_folder_and_a_bare_ssd(tmp_path):
    folder = tmp_path / "unpacked"
    with zipfile.ZipFile(archive(tmp_path / "t.ssp", NESTED, ("a", "b", "c"))) as z:
        z.extractall(folder)
    assert read_structure(folder) == read_structure(tmp_path / "t.ssp")
    bare = tmp_path / "alone.ssd"
    bare.write_text(NESTED)
    assert read_structure(bare).components["sub.a"] == "resources/a.fmu"   # not checked


def test_ssd_selection_by_name_without_its_extension(tmp_path):
    """libcosim's convention: --ssd SystemStructure2 names SystemStructure2.ssd."""
    path = archive(tmp_path / "v.ssp", two_blocks(), ("a", "b"),
                   **{"VarB.ssd": ssd(elements(component("a")), system="varB")})
    assert set(read_structure(path, "VarB").components) == {"a"}
    assert read_structure(path, "VarB") == read_structure(path, "VarB.ssd")
    with pytest.raises(SsdError, match=r"v.ssp: no VarC; its SSD files: "):
        read_structure(path, "VarC")
    bare = tmp_path / "alone.ssd"
    bare.write_text(two_blocks())
    assert read_structure(bare, "alone") == read_structure(bare)


def test_a_folder_on_disk_resolves_sources_relative_to_the_ssd(tmp_path):
    """An SSD folder whose FMUs lie beside it (libcosim's test systems: ../fmi2/X.fmu):
    read as other engines read it; the same SSD in a zip is refused, as are URIs and
    absolute paths in either."""
    text = two_blocks().replace('source="resources/', 'source="../fmi2/')
    folder = tmp_path / "system"
    folder.mkdir()
    (folder / "SystemStructure.ssd").write_text(text)
    with pytest.raises(SsdError, match=r"Component\[a\]: ../fmi2/a.fmu is not found \(beside "
                                       r"the SSD, in .*system\)"):
        read_structure(folder)
    (tmp_path / "fmi2").mkdir()
    for name in ("a", "b"):
        (tmp_path / "fmi2" / f"{name}.fmu").write_bytes(b"not opened here")
    s = read_structure(folder)
    assert s.components == {"a": "../fmi2/a.fmu", "b": "../fmi2/b.fmu"}
    assert read_structure(folder / "SystemStructure.ssd") == s         # the bare SSD too
    ssv = parameter_set(parameter("a.k", "Real", "2"))                 # an .ssv beside it
    (tmp_path / "p.ssv").write_text(ssv)
    bound = two_blocks(body_inner=_binding('source="../p.ssv"')).replace(
        'source="resources/', 'source="../fmi2/').replace(
        connector("y", "output"), connector("y", "output") + connector("k", "parameter"))
    (folder / "SystemStructure.ssd").write_text(bound)
    assert read_structure(folder).parameters == {"a": {"k": 2.0}}
    with pytest.raises(SsdError, match=r"source=\"../fmi2/a.fmu\": only relative paths "
                                       "inside the archive"):
        read(tmp_path, text)
    for uri in ("file:///tmp/a.fmu", "/tmp/a.fmu", "http://example.org/a.fmu"):
        (folder / "SystemStructure.ssd").write_text(text.replace("../fmi2/a.fmu", uri))
        with pytest.raises(SsdError, match=f'source="{uri}": only relative paths are read '
                                           r"\(no URI scheme, absolute path or fragment\)"):
            read_structure(folder)


def test_annotations_of_unknown_types_are_listed_and_the_oms_step_read(tmp_path):
    oms = ('<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations '
           'xmlns:oms="https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/'
           'schema/oms.xsd"><oms:SimulationInformation><oms:FixedStepMaster stepSize="0.5"/>'
           '</oms:SimulationInformation></oms:Annotations></ssc:Annotation>'
           '<ssc:Annotation type="com.example.tool"><x/></ssc:Annotation></ssd:Annotations>')
    s = read(tmp_path, two_blocks(body_inner=oms,
                                  after='<ssd:DefaultExperiment startTime="1" stopTime="3"/>'))
    assert (s.experiment.start_time, s.experiment.stop_time, s.experiment.step_size) == \
        (1.0, 3.0, 0.5)
    assert ("SystemStructure.ssd: System[top]/Annotations/Annotation[com.example.tool]",
            "ignored: annotation of a type the reader does not use") in s.elements


def test_our_exported_archive_reads_as_read_ssp_reads_it(tmp_path):
    path = tmp_path / "x.ssp"
    assert main(["export-ssp", str(path)]) == 0
    s = read_structure(path)
    with tempfile.TemporaryDirectory() as folder:
        system, experiment = read_ssp(path, folder)
        assert {k: f"resources/{v.name}" for k, v in system.components.items()} == s.components
    assert [(c.source, c.output, c.target, c.input) for c in system.connections] == \
        [(c.source, c.output, c.target, c.input) for c in s.connections]
    assert s.parameters == system.parameters and s.experiment.__dict__ == experiment.__dict__
    assert not s.unconnected and all(c.transformation is None for c in s.connections)


# -- refusals: one line, naming the file and the element ---------------------------------

def _binding(attrs):
    return (f'<ssd:ParameterBindings><ssd:ParameterBinding {attrs}/></ssd:ParameterBindings>')


REFUSED = {
    "unknown implementation": (ssd(elements(component(
        "a", attrs=' implementation="Scheduled"'))),
        r'SystemStructure.ssd: System\[top\]/Elements/Component\[a\]: '
        r'implementation="Scheduled": SSP knows any, CoSimulation, ModelExchange and '
        r'ScheduledExecution'),
    "nested ssp": (ssd(elements(component("a", attrs=' type="application/x-ssp-package"'))),
                   r'Component\[a\]: type="application/x-ssp-package": only FMUs'),
    "no source": (ssd(elements('<ssd:Component name="a"/>')),
                  r"Component\[a\]: no source"),
    "absolute uri": (ssd(elements('<ssd:Component name="a" source="file:///tmp/a.fmu"/>')),
                     r'Component\[a\]: source="file:///tmp/a.fmu": only relative paths'),
    "out of the archive": (ssd(elements('<ssd:Component name="a" source="../a.fmu"/>')),
                           r'Component\[a\]: source="../a.fmu": only relative paths '
                           r"inside the archive are read \(no '..' out of it\)"),
    "no namespace": (ssd("<Units/>"), r"System\[top\]/Units: element Units: not supported"),
    "missing fmu": (ssd(elements('<ssd:Component name="a" source="resources/z.fmu"/>')),
                    r"Component\[a\]: resources/z.fmu is not in the archive"),
    "signal dictionary": (ssd("<ssd:SignalDictionaries/>"),
                          r"System\[top\]/SignalDictionaries: signal dictionaries are not"),
    "signal dictionary reference": (
        ssd(elements('<ssd:SignalDictionaryReference name="d" dictionary="x"/>')),
        r"Elements/SignalDictionaryReference\[d\]: ssd:Element of type .*SignalDictionaryRef"),
    "array connection": (two_blocks(conn_attrs=' startIndices="1"'),
                         r"Connection\[a.y -> b.u\]: startIndices/endIndices"),
    "array connector": (ssd(elements(component("a", '<ssd:Connector name="y" kind="output">'
                                                    '<ssc:Real/><ssc:Dimension size="3"/>'
                                                    '</ssd:Connector>'))),
                        r"Component\[a\]/Connectors/Connector\[y\]: array connectors"),
    "clock type in SSP 1.0": (ssd(elements(component("a", connector("y", "output", "Clock"))),
                                  version="1.0"),
                              r"Connector\[y\]: ssc:Clock is SSP 2.0; the file says "
                              r"version 1.0"),
    "clock attribute": (ssd(elements(component(
        "a", '<ssd:Connector name="y" kind="output"><ssc:Clock colour="red"/>'
             '</ssd:Connector>'))),
        r'Connector\[y\]/Clock: attribute colour="red": not supported'),
    "unknown attribute": (ssd(elements(component("a", attrs=' color="red"'))),
                          r'Component\[a\]: attribute color="red": not supported'),
    "unknown element": (ssd(elements(component("a", inner="<ssd:Surprise/>"))),
                        r"Component\[a\]/Surprise: element ssd:Surprise: not supported"),
    "signature": (ssd(elements(component("a", inner='<ssc:Signature role="authenticity" '
                                                    'type="x"/>'))),
                  r"Component\[a\]/Signature: signatures are not verified"),
    "undeclared connector": (ssd(elements(component("a"), component("b"))
                                 + connections(connection("a", "y", "b", "u"))),
                             r"Connection\[a.y -> b.u\]: 'a' declares no connector 'y'"),
    "two transformations": (two_blocks(conn_inner='<ssc:LinearTransformation/>' * 2),
                            r"Connection\[a.y -> b.u\]: more than one transformation"),
    "parameter type": (ssd(elements(component("a", inner=_binding('type="text/csv" '
                                                                   'source="p.csv"')))),
                       r'ParameterBinding\[1\]: type="text/csv": only application/x-ssp'),
    "source base": (ssd(elements(component("a", inner=_binding('source="p.ssv" '
                                                                'sourceBase="component"')))),
                    r'ParameterBinding\[1\]: sourceBase="component": only sources'),
    "array parameter": (ssd(elements(component("a", inner=inline(
                            parameter("k", "Real", "1 2 3"))))),
                        r"Parameter\[k\]: needs one value \(array values are not supported\)"),
    "bad value": (ssd(elements(component("a", inner=inline(parameter("n", "Int8", "300"))))),
                  r"Parameter\[n\]: the Int8 value '300' cannot be used"),
    "not xml": ("<ssd:SystemStructureDescription", r"SystemStructure.ssd: not well-formed XML"),
}


@pytest.mark.parametrize("case", REFUSED)
def test_what_is_not_carried_out_is_refused_in_one_line(tmp_path, case):
    text, expected = REFUSED[case]
    with pytest.raises(SsdError, match=expected) as error:
        read(tmp_path, text, fmus=("a", "b"))
    message = str(error.value)
    assert "\n" not in message and message.startswith("SystemStructure.ssd: ")
    assert isinstance(error.value, HeliCosimError) and isinstance(error.value, ValueError)


def test_a_refusal_in_an_ssv_file_names_that_file(tmp_path):
    ssv = parameter_set('<ssv:Parameter name="k"><ssv:Real value="1"/>'
                        '<ssc:Dimension size="2"/></ssv:Parameter>')
    with pytest.raises(SsdError, match=r"^p.ssv: ParameterSet\[p\]/Parameters/Parameter\[k\]: "
                                       "array parameters are not supported$"):
        read(tmp_path, ssd(elements(component("a", inner=_binding('source="p.ssv"')))),
             fmus=("a",), **{"p.ssv": ssv})
