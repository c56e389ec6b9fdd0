"""The built FMUs conform to FMI 2.0 and to the connector contract of docs/model.md §5, and load
side by side: with each other, with another version of themselves, and repeatedly."""
import gc
import math
import shutil
import sys
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from heli_cosim.blocks import python_fmus as build
from heli_cosim.fmi.failures import ComponentError
from heli_cosim.validation.references import read_reference, run_scenario
from support.helpers import STEP, default_experiment, open_block, run

CONTRACT = {   # docs/model.md §5: block -> (model identifier, inputs, outputs at least, parameters)
    "plant": ("HelicopterPlant", {"Vf", "Vb"},
              {"elevation", "pitch", "travel", "elevation_true", "pitch_true", "travel_true",
               "elevation_rate", "pitch_rate", "travel_rate"},
              {"a1_e", "a2_e", "a3_e", "a1_p", "a2_p", "a3_p", "b_t", "a2_t", "Vop",
               *{f"d_{a}_{k}" for a in "ept" for k in ("bias", "amp", "freq", "phase")},
               "counts_e", "counts_p", "counts_t", "v_abs_max", "elevation_min",
               "elevation_max", "pitch_min", "pitch_max", "elevation_0", "pitch_0", "travel_0",
               "substeps"}),
    "position_ctrl": ("PositionController", {"travel", "travel_ref", "travel_ref_dot"},
                      {"pitch_ref", "pitch_ref_dot"},
                      {"b_t_nom", "k_t1", "k_t2", "f_t", "g_t", "rcita", "tau_prefilter",
                       "tau_rate"}),
    "attitude_ctrl": ("AttitudeController",
                      {"elevation", "pitch", "elevation_ref", "elevation_ref_dot", "pitch_ref",
                       "pitch_ref_dot"}, {"Vf", "Vb"},
                      {"b_e_nom", "b_p_nom", "k_e1", "k_e2", "k_p1", "k_p2", "f_e", "g_e",
                       "f_p", "g_p", "tau_rate_e", "tau_rate_p", "v_min", "v_max"}),
    "reference": ("MissionReference", set(),
                  {"elevation_ref", "elevation_ref_dot", "travel_ref", "travel_ref_dot"},
                  {"mission", "amplitude_e", "amplitude_t", "period", "tau"}),
}
INTEGER_PARAMETERS = {"counts_e", "counts_p", "counts_t", "substeps", "mission"}


@pytest.mark.parametrize("block", list(CONTRACT))
def test_fmpy_validation_reports_no_problem(fmus, block):
    assert validate_fmu(str(fmus[block])) == []


@pytest.mark.parametrize("block", list(CONTRACT))
def test_connector_contract(fmus, block):
    identifier, inputs, outputs, parameters = CONTRACT[block]
    md = read_model_description(str(fmus[block]))
    assert fmus[block].name == f"{identifier}.fmu"
    assert md.coSimulation.modelIdentifier == identifier
    by = lambda c: {v.name for v in md.modelVariables if v.causality == c}  # noqa: E731
    assert by("input") == inputs
    assert outputs <= by("output")
    assert parameters == by("parameter")
    types = {v.name: v.type for v in md.modelVariables}
    assert all(types[n] == "Real" for n in inputs | outputs)
    assert {n for n in parameters if types[n] == "Integer"} == INTEGER_PARAMETERS & parameters
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


@pytest.mark.parametrize("block", list(CONTRACT))
def test_units_descriptions_and_default_experiment(fmus, block):
    """Every Real has a defined unit, every variable a description; the DefaultExperiment
    is the square mission at the 10 ms step (its place in the schema: validation above)."""
    assert default_experiment(fmus[block]) == (0.0, 0.01, 200.0)
    md = read_model_description(str(fmus[block]))
    defined = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in defined, f"{v.name} has no defined unit"
    units = {v.name: v.unit for v in md.modelVariables}
    for name in CONTRACT[block][1] | CONTRACT[block][2]:
        assert units[name] in {"rad", "rad/s", "V"}, name


@pytest.mark.parametrize("block", list(CONTRACT))
def test_model_structure(fmus, block):
    """Outputs list their direct dependencies: no input but for the attitude controller's
    voltages, which depend on all six inputs (the plant, which offers model exchange too:
    each output on the state it is read from); every output is an InitialUnknown, and
    so is every state derivative."""
    md = read_model_description(str(fmus[block]))
    for unknown in md.outputs:
        deps = {d.name for d in unknown.dependencies}
        if block == "attitude_ctrl" and unknown.variable.name in ("Vf", "Vb"):
            assert deps == CONTRACT[block][1]
        elif block == "plant":
            name = unknown.variable.name
            assert deps == {name if name.endswith(("_true", "_rate")) else f"{name}_true"}
        elif block != "attitude_ctrl":
            assert unknown.dependencies == [], unknown.variable.name
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    derivatives = {d.variable.name for d in md.derivatives}
    assert (len(derivatives) == 6) == (block == "plant")
    assert {u.variable.name for u in md.initialUnknowns} == outputs | derivatives


def test_module_names_are_unique_and_versioned(fmus):
    modules = []
    for path in fmus.values():
        with zipfile.ZipFile(path) as z:
            modules.append(z.read("resources/slavemodule.txt").decode().strip())
            assert not any(n.endswith(".pyc") for n in z.namelist())
    assert len(set(modules)) == len(modules)
    assert all(m.startswith("heli_") for m in modules)


def test_all_four_together_in_one_process(fmus):
    """The four FMUs instantiated in one interpreter, in a closed loop for 1 s."""
    with open_block(fmus, "reference") as ref, open_block(fmus, "position_ctrl") as pos, \
            open_block(fmus, "attitude_ctrl") as att, open_block(fmus, "plant") as plant:
        for k in range(100):
            t = k * STEP
            pos.set("travel", plant.get("travel"))
            pos.set("travel_ref", ref.get("travel_ref"))
            att.set("elevation", plant.get("elevation"))
            att.set("elevation_ref", ref.get("elevation_ref"))
            att.set("pitch_ref", pos.get("pitch_ref"))
            plant.set("Vf", att.get("Vf"))
            plant.set("Vb", att.get("Vb"))
            for c in (ref, pos, att, plant):
                c.do_step(t, STEP)
        assert plant.get("elevation_true") > 0.001


def test_another_version_loads_beside_ours(fmus, tmp_path, monkeypatch):
    """A plant built from changed sources (another release) runs beside ours, each with
    its own code: the changed default shows only in the other one."""
    sources = tmp_path / "fmus"
    shutil.copytree(build.FMU_SOURCES, sources)
    model = sources / "plant" / "model.py"
    model.write_text(model.read_text().replace("elevation_0 = 0.0", "elevation_0 = -0.25"))
    monkeypatch.setattr(build, "FMU_SOURCES", sources)
    other = build.build_fmu("plant", tmp_path / "other")
    with open_block(fmus, "plant", name="ours") as ours, \
            open_block({"plant": other}, "plant", name="theirs") as theirs:
        assert ours.get("elevation_true") == 0.0
        assert theirs.get("elevation_true") == -0.25
        run(ours, 0.1)
        run(theirs, 0.1)


def test_repeated_instantiation_and_failures_do_not_corrupt_the_interpreter(fmus):
    """pythonfmu 0.7 mishandles references on re-instantiation and after errors; our build
    compensates. Many instances, half of them failing, then a full garbage collection."""
    for k in range(20):
        with open_block(fmus, "attitude_ctrl", name=f"a{k}") as c:
            if k % 2:
                with pytest.raises(ComponentError):
                    c.set("pitch", math.nan)
            else:
                run(c, 0.05)
    gc.collect()
    with open_block(fmus, "attitude_ctrl", name="after") as c:
        c.set("elevation", 0.01)
        assert c.get("Vf") < 0


@pytest.mark.parametrize("block", list(CONTRACT))
def test_reference_result(fmus, block):
    """The block's scenario on a fresh build reproduces its folder's reference.csv."""
    expected = read_reference(block)
    actual = run_scenario(block, fmus[block])
    assert actual[0] == expected[0]
    assert len(actual) == len(expected)
    deviation = max(abs(a - e) for ra, re in zip(actual[1:], expected[1:])
                    for a, e in zip(ra, re))
    print(f"{block}: largest deviation from reference.csv {deviation:.1e}")
    assert deviation < 1e-9


def test_instantiation_leaves_no_class_or_path_entry_behind(fmus):
    """pythonfmu's loader re-executes the entry script on every instantiation and keeps
    what it finds there alive; a new class per instance (a few kB) and a new sys.path entry
    per instance added up to megabytes in a process that reloads (RSS vs cycles:
    benchmarks/bench_cycles.py). The entry class is made once, sys.path kept as it was."""
    def census():
        gc.collect()
        classes = sum(1 for o in gc.get_objects()
                      if isinstance(o, type) and o.__name__ == "HelicopterPlant")
        return classes, len(sys.path)

    with open_block(fmus, "plant"):
        pass
    before = census()
    for k in range(30):
        with open_block(fmus, "plant", name=f"plant{k}") as c:
            c.do_step(0.0, 0.01)
    assert census() == before


def test_the_python_fmus_carry_only_the_binary_we_run_and_say_so(fmus):
    """pythonfmu's own Windows DLL (without our launcher's fixes, needing the build's
    CPython) is left out: no binary we have never run looks like a supported one; the
    description points to the native FMUs, the portable ones."""
    import zipfile
    from fmpy import read_model_description
    for block, path in fmus.items():
        binaries = {n.split("/")[1] for n in zipfile.ZipFile(path).namelist()
                    if n.startswith("binaries/")}
        assert binaries == {"linux64"}, (block, binaries)
        description = read_model_description(str(path)).description
        assert "runs on x86_64 Linux" in description and "build --native" in description
