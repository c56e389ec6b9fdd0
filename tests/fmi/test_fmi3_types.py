"""Every FMI 3.0 scalar type and arrays, on the FMI 3.0 Reference FMUs (tests/support/foreign.py):
two Feedthrough instances, every output feeding the other's input of its type, its
inputs set through the API, ``--set`` and an SSP 2.0 archive's parameter bindings, every
recorded value checked exactly (UInt64 2^64 - 1 and Int64 -2^63 in results.csv, Float32
rounded to single precision, Binary as hex, a String with a comma); StateSpace's array
output recorded element-wise as fmpy's simulate_fmu gives it; clocks and type or shape
mismatches refused in one line naming the variable, the FMU or both ends; Ecos on the
same archive, for what it carries."""
import csv
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import Connection, System, SystemDescriptionError

from support.chost import clean_environment, ecos_binary
from support.foreign import fmus
from support.system import missing

STEP, STOP = 0.1, 0.5
# Feedthrough's input -> the value set; its output of the same type gives it back
VALUES = {"Float32_continuous_input": 0.1, "Float32_discrete_input": -3.3,
          "Float64_continuous_input": 1 / 3, "Float64_discrete_input": 2.5e300,
          "Int8_input": -128, "UInt8_input": 255, "Int16_input": -32768,
          "UInt16_input": 65535, "Int32_input": -2**31, "UInt32_input": 2**32 - 1,
          "Int64_input": -2**63, "UInt64_input": 2**64 - 1, "Boolean_input": True,
          "String_input": "héllo, \"world\"", "Binary_input": b"\x00\xff\x10fo",
          "Enumeration_input": 2}
# what each output records: the input's value in its type (Float32: single precision)
RECORDED = {name.replace("_input", "_output"): (float(np.float32(value))
                                                 if name.startswith("Float32") else
                                                 int(value) if type(value) is bool else value)
            for name, value in VALUES.items()}
# --set's text of each value, and results.csv's text of each recorded value
TEXT = {name: ("true" if value is True else value.hex() if type(value) is bytes
               else value if type(value) is str else repr(value))
        for name, value in VALUES.items()}
CSV_TEXT = {name: (value.hex() if type(value) is bytes else value if type(value) is str
                   else repr(value)) for name, value in RECORDED.items()}


@pytest.fixture(scope="module")
def reference3():
    return fmus("reference3")


def feedthrough_pair(reference3, parameters=None):
    """a's outputs feed b's inputs of the same type, one connection per type."""
    connections = [Connection("a", name.replace("_input", "_output"), "b", name)
                   for name in VALUES]
    return System({"a": reference3["Feedthrough"], "b": reference3["Feedthrough"]},
                  connections, {"a": dict(VALUES)} if parameters is None else parameters)


def test_every_scalar_type_flows_and_is_recorded_exactly(reference3):
    memory = MemoryRecorder()
    master = Master(feedthrough_pair(reference3), STEP)
    result = master.run(STOP, [memory])
    assert result.completed, result.error
    assert master.loop_used == "python"           # (the compiled loop is for doubles only)
    assert len(memory.rows) == round(STOP / STEP) + 1
    columns = memory.columns
    for row in memory.rows:
        for component in ("a", "b"):
            for name, want in RECORDED.items():
                got = row[columns.index(f"{component}.{name}")]
                assert got == want and type(got) is type(want), (component, name, got)
    data = memory.arrays()
    assert data["b.UInt64_output"].dtype == np.uint64
    assert int(data["b.UInt64_output"][-1]) == 2**64 - 1
    assert data["b.Binary_output"][0] == "00ff10666f"


# SSP 1.0's names of the types it has (FMI 3.0's others it does not type)
SSP1 = {"Float64": "Real", "Float32": "Real", "Boolean": "Boolean", "String": "String",
        "Enumeration": "Integer", "Binary": "Binary",
        **dict.fromkeys(("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
                         "UInt64"), "Integer")}


def archive_ssd(parameters, version="2.0", types=None):
    """A SystemStructure.ssd: two Feedthrough components, every connected connector
    typed as SSP 2.0 types it (SSP 1.0: as its Real or Integer, as Ecos reads it), the values
    bound inline at the system level; ``types``: connect only these FMI types."""
    def ssp_type(name):
        fmi_type = name.split("_")[0]
        return fmi_type if version == "2.0" else SSP1.get(fmi_type)

    def connector(name):
        kind = "output" if name.endswith("_output") else "input"
        typed = f"<ssc:{ssp_type(name)}/>" if ssp_type(name) else ""
        return f'<ssd:Connector name="{name}" kind="{kind}">{typed}</ssd:Connector>'
    inputs = [n for n in VALUES if types is None or n.split("_")[0] in types]
    outputs = [n.replace("_input", "_output") for n in inputs]
    connectors = "".join(connector(n) for n in inputs + outputs)
    components = "".join(
        f'<ssd:Component name="{c}" source="resources/Feedthrough.fmu" '
        f'type="application/x-fmu-sharedlibrary"><ssd:Connectors>{connectors}'
        f'</ssd:Connectors></ssd:Component>' for c in ("a", "b"))
    connections = "".join(
        f'<ssd:Connection startElement="a" startConnector="{o}" endElement="b" '
        f'endConnector="{i}"/>' for i, o in zip(inputs, outputs))
    values = "".join(f'<ssv:Parameter name="a.{name}"><ssv:{ssp_type(name)} '
                     f'value="{_xml(text)}"/></ssv:Parameter>'
                     for name, text in parameters.items())
    parameter_set = (f'<ssv:ParameterSet version="{version}" name="values" '
                     'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">'
                     f'<ssv:Parameters>{values}</ssv:Parameters></ssv:ParameterSet>')
    if version == "1.0":              # (Ecos reads a binding's values from a file only)
        binding = ('<ssd:ParameterBinding source="resources/values.ssv" '
                   'type="application/x-ssp-parameter-set"/>')
    else:
        binding = (f'<ssd:ParameterBinding><ssd:ParameterValues>{parameter_set}'
                   '</ssd:ParameterValues></ssd:ParameterBinding>')
    ssd = f'''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="{version}" name="types"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">
  <ssd:System name="pair">
    <ssd:ParameterBindings>{binding}</ssd:ParameterBindings>
    <ssd:Elements>{components}</ssd:Elements>
    <ssd:Connections>{connections}</ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{STOP}"/>
</ssd:SystemStructureDescription>
'''
    return ssd, parameter_set


def _xml(text):
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")


def write_archive(path, reference3, parameters, version="2.0", types=None):
    ssd, parameter_set = archive_ssd(parameters, version, types)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ssd)
        if version == "1.0":
            z.writestr("resources/values.ssv", parameter_set)
        z.write(reference3["Feedthrough"], "resources/Feedthrough.fmu")
    return path


def modified_fmu(path, folder, text):
    """A copy of the FMU at path (binaries and all) in folder with another
    modelDescription.xml."""
    copy = folder / path.name
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(copy, "w") as z:
        for item in source.infolist():
            data = source.read(item) if item.filename != "modelDescription.xml" else text
            z.writestr(item, data)
    return copy


def heli_cosim(*args):
    return subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def results(folder):
    with open(folder / "results.csv", newline="") as f:
        return list(csv.reader(f))


def check_csv(rows):
    head, body = rows[0], rows[1:]
    assert len(body) == round(STOP / STEP) + 1
    for row in body:
        for component in ("a", "b"):
            for name, want in CSV_TEXT.items():
                assert row[head.index(f"{component}.{name}")] == want, (component, name)


@pytest.mark.parametrize("how", ["bindings", "--set"])
def test_an_ssp_2_0_archive_of_every_type_runs_from_the_command_line(reference3, tmp_path,
                                                                     how):
    """The values come from the archive's ssv bindings (SSP 2.0's own types), or the
    archive binds none and --set gives them as text."""
    bound = {n: TEXT[n] for n in VALUES} if how == "bindings" else {}
    archive = write_archive(tmp_path / "types.ssp", reference3, bound)
    sets = [] if bound else [a for n in VALUES for a in ("--set", f"a.{n}={TEXT[n]}")]
    done = heli_cosim("run", "--system", archive, "--step-size", STEP, *sets,
                      "--out", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    check_csv(results(tmp_path / "out"))


@pytest.mark.parametrize("setting, message", [
    ("a.Int8_input=128", "--set a.Int8_input=128: not a valid Int8 value (128 is outside "
                         "the Int8 range -128 .. 127)"),
    ("a.UInt64_input=-1", "--set a.UInt64_input=-1: not a valid UInt64 value"),
    ("a.Binary_input=xyz", "--set a.Binary_input=xyz: not a valid Binary value"),
    ("a.Float32_continuous_input=1.5.", "not a valid Float32 value"),
])
def test_a_value_its_type_cannot_hold_is_one_line_exit_2(reference3, tmp_path, setting,
                                                         message):
    archive = write_archive(tmp_path / "types.ssp", reference3, {})
    done = heli_cosim("run", "--system", archive, "--set", setting, "--out", tmp_path / "o")
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_a_bound_value_out_of_its_type_is_named(reference3):
    system = feedthrough_pair(reference3, {"a": {"UInt8_input": 256}})
    with pytest.raises(SystemDescriptionError, match=r"a.UInt8_input: the value set 256: "
                       r"256 is outside the UInt8 range 0 .. 255"):
        system.check()


@pytest.mark.parametrize("output, input_, message", [
    ("Float32_continuous_output", "Float64_continuous_input",
     "connection a.Float32_continuous_output -> b.Float64_continuous_input: types do not "
     "match: Float32 output, Float64 input"),
    ("Int8_output", "Int16_input", "connection a.Int8_output -> b.Int16_input: types do not "
     "match: Int8 output, Int16 input"),
    ("UInt64_output", "Int64_input", "types do not match: UInt64 output, Int64 input"),
    ("Binary_output", "String_input", "types do not match: Binary output, String input"),
    ("Enumeration_output", "Int64_input", "types do not match: Enumeration output, Int64 "
     "input"),
])
def test_a_connection_of_two_types_is_refused_naming_both_ends(reference3, output, input_,
                                                              message):
    system = System({"a": reference3["Feedthrough"], "b": reference3["Feedthrough"]},
                    [Connection("a", output, "b", input_)])
    with pytest.raises(SystemDescriptionError, match=message):
        system.check()


# -- arrays --------------------------------------------------------------------------------

def test_state_space_arrays_are_recorded_element_wise_as_fmpy_gives_them(reference3):
    """StateSpace's u (3, sized by the structural parameter m) set, y (3, by r) recorded
    as y[1] .. y[3]; fmpy's simulate_fmu, fixed step on the same points, gives each
    element's values to the last bit."""
    path = reference3["StateSpace"]
    u = [1.5, -2.0, 0.25]
    memory = MemoryRecorder()
    system = System({"ss": path}, [], {"ss": {"u": u}})
    result = Master(system, STEP).run(1.0, [memory])
    assert result.completed, result.error
    assert memory.columns == ["time", "ss.y[1]", "ss.y[2]", "ss.y[3]"]
    theirs = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0,
                          output_interval=STEP, start_values={"u": u}, output=["y"])
    ours = np.array(memory.rows)
    assert len(ours) == len(theirs)
    assert (ours[:, 0] == theirs["time"]).all()
    assert (ours[:, 1:] == theirs["y"]).all()
    assert (ours[-1, 1:] != 0).all()


def test_an_array_is_set_from_the_command_line_and_recorded_in_results_csv(reference3,
                                                                            tmp_path):
    """--set ss.u="1.5 -2 0.25" (the elements as an FMI 3.0 start attribute lists
    them) on an archive of one StateSpace; results.csv has y[1] .. y[3], the values of
    the API's run; a value of another length is one line, exit 2."""
    ssd = ('<?xml version="1.0" encoding="UTF-8"?><ssd:SystemStructureDescription '
           'version="2.0" name="one" '
           'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">'
           '<ssd:System name="s"><ssd:Elements><ssd:Component name="ss" '
           'source="resources/StateSpace.fmu" type="application/x-fmu-sharedlibrary"/>'
           '</ssd:Elements></ssd:System></ssd:SystemStructureDescription>')
    archive = tmp_path / "one.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.write(reference3["StateSpace"], "resources/StateSpace.fmu")
    done = heli_cosim("run", "--system", archive, "--set", "ss.u=1.5 -2 0.25",
                      "--stop-time", "1", "--step-size", STEP, "--out", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    rows = results(tmp_path / "out")
    assert rows[0] == ["time", "ss.y[1]", "ss.y[2]", "ss.y[3]"]
    memory = MemoryRecorder()
    system = System({"ss": reference3["StateSpace"]}, [], {"ss": {"u": [1.5, -2.0, 0.25]}})
    assert Master(system, STEP).run(1.0, [memory]).completed
    assert [[float(v) for v in row] for row in rows[1:]] == memory.rows
    done = heli_cosim("run", "--system", archive, "--set", "ss.u=1 2", "--out",
                      tmp_path / "bad")
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1
    assert "--set ss.u=1 2: not a valid Float64 value (u has 3 elements (3), the value 2)" \
        in done.stderr, done.stderr


def test_arrays_connect_element_by_element(reference3):
    """One StateSpace's y feeds another's u (both 3): the second one's outputs are the
    first one's passed through its own dynamics; a shape mismatch is named."""
    path = reference3["StateSpace"]
    system = System({"s1": path, "s2": path}, [Connection("s1", "y", "s2", "u")],
                    {"s1": {"u": [1.0, 2.0, 3.0]}})
    memory = MemoryRecorder()
    assert Master(system, STEP).run(1.0, [memory]).completed
    columns = memory.columns
    last = memory.rows[-1]
    assert all(last[columns.index(f"s2.y[{i}]")] != 0 for i in (1, 2, 3))
    text = zipfile.ZipFile(path).read("modelDescription.xml").decode()
    assert '<Dimension valueReference="1"/>' in text


def test_an_array_fed_by_an_array_of_another_shape_is_refused(reference3, tmp_path):
    path = reference3["StateSpace"]
    text = zipfile.ZipFile(path).read("modelDescription.xml").decode()
    two = text.replace('description="Input vector" causality="input" start="1 2 3">\n'
                       '            <Dimension valueReference="1"/>',
                       'description="Input vector" causality="input" start="1 2">\n'
                       '            <Dimension start="2"/>')
    assert two != text
    narrow = modified_fmu(path, tmp_path, two)
    system = System({"s1": path, "s2": narrow}, [Connection("s1", "y", "s2", "u")])
    with pytest.raises(SystemDescriptionError, match=r"connection s1.y -> s2.u: shapes do "
                       r"not match: 3 output, 2 input"):
        system.check()


# -- clocks --------------------------------------------------------------------------------

@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("</ModelVariables>", '<Clock name="tick" valueReference="99" '
                         'causality="local" intervalVariability="triggered"/>'
                         "</ModelVariables>").replace(
        '<Int8 name="Int8_input" valueReference="11"',
        '<Int8 name="Int8_input" valueReference="11" clocks="99"'),
     "a: the FMU Feedthrough.fmu: input 'Int8_input' is clocked by the local clock 'tick', "
     "whose ticks the master does not see"),
])
def test_a_connector_clocked_by_a_local_clock_is_refused_naming_it(reference3, tmp_path, edit,
                                                            message):
    path = reference3["Feedthrough"]
    text = zipfile.ZipFile(path).read("modelDescription.xml").decode()
    clocked = modified_fmu(path, tmp_path, edit(text))
    system = System({"a": clocked, "b": path}, [])
    with pytest.raises(SystemDescriptionError) as error:
        system.check()
    assert message in str(error.value)
    archive = tmp_path / "clocked.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("SystemStructure.ssd", archive_ssd({})[0])
        z.write(clocked, "resources/Feedthrough.fmu")
    done = heli_cosim("run", "--system", archive, "--out", tmp_path / "out")
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


# -- Ecos ----------------------------------------------------------------------------------

def test_ecos_on_the_archive_of_every_type(reference3, tmp_path):
    """Ecos 0.7 reads SSP 1.0 only ("Unsupported SSP version: '2.0'"), so it gets the
    archive as SSP 1.0, each FMI 3.0 number type as an ssc:Real or ssc:Integer (an
    untyped connector is a Real to it: "No such real property: a::Int8_output"). Its
    values are double, int, bool and string: it records and connects Float32 as a
    double and every integer type as an int; Enumeration and Binary it skips ("of
    unsupported type, skipping": no column, no connection). SSP 1.0 binds values of
    32 bits, so UInt32, Int64 and UInt64 are not bound. It runs to exit 0 and records
    our run's values where no binding is involved; the values bound to inputs it does
    not set (it leaves every input at its start value), so the outputs they feed are
    the only differences."""
    ecos, why_not = ecos_binary(tmp_path)
    if ecos is None:
        missing(why_not)
    carried = ("Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
               "Int64", "UInt64", "Boolean", "String")
    bound = {n: TEXT[n] for n in VALUES
             if n.split("_")[0] in carried and n.split("_")[0] not in ("UInt32", "Int64",
                                                                       "UInt64")}
    archive = write_archive(tmp_path / "types.ssp", reference3, bound, "1.0", carried)
    # (2 s of 0.01 s steps: Ecos dies of SIGFPE on a run of 5 steps, in its progress
    # report, before the first step)
    done = subprocess.run([str(ecos), "simulate", "--path", str(archive), "--stopTime",
                           "2", "--stepSize", "0.01"], cwd=tmp_path,
                          capture_output=True, text=True, env=clean_environment(),
                          timeout=300)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    ours = heli_cosim("run", "--system", archive, "--stop-time", "2", "--step-size", "0.01",
                      "--coupling", "jacobi", "--out", tmp_path / "ours")
    assert ours.returncode == 0, ours.stderr
    ours = results(tmp_path / "ours")
    (table,) = tmp_path.glob("*.csv")
    rows = list(csv.reader(table.open(newline=""), skipinitialspace=True))
    recorded = {h.strip().split("[")[0].replace("::", "."): i for i, h in enumerate(rows[0])}
    outputs = {name for name in recorded if name.endswith("_output")}
    assert {o.split(".")[1].split("_")[0] for o in outputs} == set(carried)
    differ = set()
    for name in outputs:
        theirs, mine = rows[-1][recorded[name]].strip(), ours[-1][ours[0].index(name)]
        if name.split(".")[1].startswith("Float"):       # (Ecos prints 6 decimals)
            same = float(theirs) == pytest.approx(float(mine), abs=5e-7)
        elif name.split(".")[1].startswith("Boolean"):
            same = theirs in ("1", "true") and mine == "1"
        else:
            same = theirs == mine
        if not same:
            differ.add(name)
            print(name, "Ecos", theirs, "ours", mine)
    # Ecos sets none of the values an SSP binding gives to an input (ours are inputs
    # with start values: it leaves them at their start), so only those outputs differ
    fed_by_bound = {f"{c}.{n.replace('_input', '_output')}" for n in bound for c in "ab"}
    assert differ == fed_by_bound, sorted(differ ^ fed_by_bound)
