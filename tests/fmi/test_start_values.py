"""Every value the master sets reaches the FMU, or the run is refused naming it: FMUs of
ours that reset their parameters in fmi2SetupExperiment as 20-sim's do (FMI 3.0: in
enterInitializationMode), that drop a value set, that recompute a start value
(tests/support/start_values.py), as plain pythonfmu/pythonfmu3 FMUs and as our native plant, FMI
2.0 and 3.0; SSP bindings, --set, the API, a reused instance after Reset, a campaign's
run. And an SSP component's ``implementation`` runs the interface it asks for."""
import csv
import json
import math
import zipfile

import pytest

import heli_cosim
from heli_cosim.blocks.native import ensure_native
from heli_cosim.blocks.python_fmus import ensure_built
from heli_cosim.campaigns.worker import Case, Evaluator, Runs
from heli_cosim.cli.main import main
from heli_cosim.fmi.component import Component
from heli_cosim.fmi.failures import IgnoredValueError
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.ssp.archive import Experiment, export_ssp
from heli_cosim.system.system import System

from support.chost import libcosim_process
from support.start_values import CLAMP, crane_archive, keeper, native_plant

A1_E = 0.12                           # the native plant's a1_e set (default 0.09438)
STOP, STEP = 0.5, 0.01


@pytest.fixture(scope="module")
def keepers(tmp_path_factory):
    folder = tmp_path_factory.mktemp("keepers")
    return {(quirk, version): keeper(quirk, version, folder)
            for quirk in ("none", "reset", "ignore", "recompute") for version in (2, 3)}


@pytest.fixture(scope="module")
def plants(tmp_path_factory):
    """(quirk, FMI version) -> our native plant with that quirk; quirk None: as built."""
    folder = tmp_path_factory.mktemp("plants")
    out = {}
    for version in (2, 3):
        plain = ensure_native(["plant"], fmi_version=version)["plant"]
        out[None, version] = plain
        for quirk in ("reset", "ignore", "recompute"):
            out[quirk, version] = native_plant(quirk, plain, folder)
    return out


def crane(fmu, value=69.0):
    return System({"crane": fmu}, [], {"crane": {"mt0_init": value}})


def fly(system, stop=STOP, master=None):
    master = master or Master(system, STEP)
    memory = MemoryRecorder()
    result = master.run(stop, [memory])
    assert result.completed, result.error
    return memory, master


# -- the quirks are real: in the order the master used before, the value is lost ---------

@pytest.mark.parametrize("version", [2, 3])
def test_a_value_set_before_the_fmus_reset_is_lost(keepers, version):
    """Set right after instantiation, then setupExperiment (FMI 2.0) and
    enterInitializationMode: the reset quirk holds its start value, 0, not 69."""
    with Component("crane", keepers["reset", version]) as c:
        c.instantiate()
        c.set("mt0_init", 69.0)
        for what, call in c.standard.experiment(c.instance, 0.0, 1.0):
            call()
        c.standard.enter_initialization(c.instance, 0.0, 1.0)[1]()
        c.exit_initialization()
        assert c.get("mt0_init") == 0.0


# -- set where every FMU takes it --------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_a_parameter_the_fmu_resets_at_the_start_is_held(keepers, version):
    memory, master = fly(crane(keepers["reset", version]))
    assert {row[1] for row in memory.rows} == {69.0}                # crane.mt0
    again = master.values_set["set_again_in_initialization_mode"]
    # FMI 2.0: set after fmi2SetupExperiment, kept; FMI 3.0: lost on entering
    # initialisation mode, set again there
    assert again == ([] if version == 2 else ["crane.mt0_init"])
    assert master.values_set["ignored"] == []


@pytest.mark.parametrize("version", [2, 3])
def test_our_plant_that_resets_its_parameters_flies_as_our_plant(plants, version):
    """The native plant that resets its parameters at the start, with a1_e set, flies the
    plain native plant's run with the same value to the bit; and a1_e matters."""
    def run(plant, parameters):
        return heli_cosim.simulate("hover", stop_time=2.0, replace={"plant": plant},
                                   parameters=parameters)
    quirky = run(plants["reset", version], {"plant.a1_e": A1_E})
    plain = run(plants[None, version], {"plant.a1_e": A1_E})
    default = run(plants[None, version], None)
    assert quirky.completed and plain.completed
    assert (quirky["plant.elevation"] == plain["plant.elevation"]).all()
    assert (quirky["plant.elevation"] != default["plant.elevation"]).any()
    assert quirky.summary["values_set"]["ignored"] == []


def test_a_reused_instance_gets_its_values_again_after_reset(keepers):
    """A campaign's path: the instances kept and reset between runs, each run's values
    set again after the reset (before fmi2SetupExperiment's reset they were lost)."""
    for version in (2, 3):
        system = crane(keepers["reset", version])
        master = Master(system, STEP, keep_instances=True)
        try:
            first, _ = fly(system, master=master)
            instance = master.components["crane"]
            system.parameters = {"crane": {"mt0_init": 12.0}}
            second, _ = fly(system, master=master)
            assert master.components["crane"] is instance          # reset, not reloaded
        finally:
            master.close()
        assert {r[1] for r in first.rows} == {69.0} and {r[1] for r in second.rows} == {12.0}


# -- then check that the FMU kept them ----------------------------------------------------

IGNORED = [("ignore", 0.0), ("recompute", 50.0)]


@pytest.mark.parametrize("quirk, held", IGNORED)
@pytest.mark.parametrize("version", [2, 3])
def test_an_archive_binding_the_fmu_does_not_hold_is_refused_by_name(keepers, tmp_path,
                                                                    capsys, quirk, held,
                                                                    version):
    archive = crane_archive(keepers[quirk, version], tmp_path / "crane.ssp", 69.0, STOP)
    assert main(["run", "--system", str(archive), "--step-size", str(STEP), "--out",
                 str(tmp_path / "out")]) == 2
    (err,) = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert f"crane.mt0_init: set 69.0, the FMU holds {held} after initialisation" in err
    assert "no step was taken" in err
    results = tmp_path / "out" / "results.csv"
    assert not results.exists() or len(results.read_text().splitlines()) <= 1


@pytest.mark.parametrize("quirk, held", [("ignore", 0.09438), ("recompute", CLAMP)])
@pytest.mark.parametrize("version", [2, 3])
def test_a_set_value_our_plant_does_not_hold_is_refused_by_name(plants, tmp_path, capsys,
                                                               quirk, held, version):
    assert main(["run", "--mission", "hover", "--stop-time", "1", "--set",
                 f"plant.a1_e={A1_E}", "--replace", f"plant={plants[quirk, version]}",
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"plant.a1_e: set {A1_E}, the FMU holds {held} after initialisation" in err


def test_the_api_raises_naming_the_value(plants):
    with pytest.raises(heli_cosim.HeliCosimError, match=r"plant\.a1_e: set 0\.12, the FMU "
                       r"holds 0\.1 after"):
        heli_cosim.simulate("hover", stop_time=1.0, replace={"plant": plants["recompute", 3]},
                            parameters={"plant.a1_e": A1_E})


@pytest.mark.parametrize("version", [2, 3])
def test_allow_ignored_values_runs_on_and_the_summary_says_which(plants, tmp_path, capsys,
                                                                 version):
    out = tmp_path / "out"
    assert main(["run", "--mission", "hover", "--stop-time", "1", "--set",
                 f"plant.a1_e={A1_E}", "--replace", f"plant={plants['recompute', version]}",
                 "--allow-ignored-values", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"warning: plant.a1_e: set {A1_E}, the FMU holds {CLAMP}" in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["values_set"]["ignored"] == [
        {"component": "plant", "variable": "a1_e", "set": A1_E, "read": CLAMP}]
    assert summary["values_set"]["count"] == 3          # mission, rcita, a1_e
    assert summary["completed"]


def test_a_campaign_run_whose_value_is_not_held_is_a_failed_row_naming_it(plants):
    fmus = dict(ensure_built())
    fmus["plant"] = plants["ignore", 2]
    blobs = {block: (path.name, path.read_bytes()) for block, path in fmus.items()}
    evaluator = Evaluator(blobs, Runs.of("hover", 0.5))
    try:
        row, _, _ = evaluator(Case(1, {"plant": {"a1_e": A1_E}}))
        kept, _, _ = evaluator(Case(2, {"plant": {"a2_e": -0.06}}))
    finally:
        evaluator.close()
    assert row["status"] == "failed"
    assert f"plant.a1_e: set {A1_E}, the FMU holds 0.09438" in row["error"]
    assert kept["status"] == "completed", kept["error"]


# -- the same archive in another engine ----------------------------------------------------

def test_libcosim_holds_the_binding_the_fmu_resets_as_we_do(keepers, tmp_path):
    """The 20-sim case: a binding the FMU resets in fmi2SetupExperiment. libcosim sets
    after it too: both hold 69 at every point."""
    archive = crane_archive(keepers["reset", 2], tmp_path / "crane.ssp", 69.0, STOP)
    assert main(["run", "--system", str(archive), "--step-size", str(STEP), "--out",
                 str(tmp_path / "ours")]) == 0
    with open(tmp_path / "ours" / "results.csv", newline="") as f:
        ours = [float(row["crane.mt0"]) for row in csv.DictReader(f)]
    done = libcosim_process(archive, tmp_path / "libcosim.csv", STOP, STEP)
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "libcosim.csv", newline="") as f:
        theirs = [float(row["crane.mt0"]) for row in csv.DictReader(f)]
    assert set(ours) == {69.0} and len(ours) == round(STOP / STEP) + 1
    assert theirs == ours[:len(theirs)] and len(theirs) >= len(ours) - 1


# -- implementation honoured ----------------------------------------------------------------

@pytest.fixture(scope="module")
def dahlquist():
    """The Reference FMUs' Dahlquist 2.0 (x' = -k x, x(0) = 1), co-simulation and model
    exchange in one FMU (tests/support/foreign.py)."""
    from support.foreign import fmus
    return fmus("reference2")["Dahlquist"]


@pytest.mark.parametrize("implementation, interface", [
    ("ModelExchange", "model exchange"), ("CoSimulation", "co-simulation"),
    ("any", "co-simulation")])
def test_an_archive_component_runs_the_interface_it_asks_for(dahlquist, tmp_path, capsys,
                                                            implementation, interface):
    """Dahlquist with k = 2 bound (read back in either interface) against e^-2t."""
    system = System({"m": dahlquist}, [], {"m": {"k": 2.0}},
                    implementations={"m": implementation})
    archive = export_ssp(system, tmp_path / "d.ssp", Experiment(0.0, 1.0, 0.1))
    assert main(["validate", "--system", str(archive)]) == 0
    assert f"component m runs the FMU's {interface} interface " \
           f"(implementation {implementation})" in capsys.readouterr().out
    assert main(["run", "--system", str(archive), "--out", str(tmp_path / "out")]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["interfaces"] == {"m": interface}
    assert ("model_exchange" in summary) == (interface == "model exchange")
    with open(tmp_path / "out" / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    error = max(abs(float(r["m.x"]) - math.exp(-2 * float(r["time"]))) for r in rows)
    print(f"{implementation}: largest deviation from e^-2t {error:.2e}")
    assert summary["values_set"]["count"] == 1 and summary["values_set"]["ignored"] == []
    if interface == "model exchange":        # CVODE at the FMU's tolerance
        assert error < 1e-4
    else:                                    # the FMU's own forward Euler
        assert 1e-4 < error < 0.1


def test_an_interface_the_fmu_lacks_is_refused_naming_both(fmus, tmp_path, capsys):
    """(The reference has no continuous states: co-simulation only. The plant offers
    model exchange too.)"""
    exported = export_ssp(System({"reference": fmus["reference"]}, []), tmp_path / "any.ssp",
                          Experiment(0.0, 1.0, 0.01))
    archive = tmp_path / "p.ssp"            # (export-ssp itself refuses to write it)
    with zipfile.ZipFile(exported) as z, zipfile.ZipFile(archive, "w") as out:
        for member in z.namelist():
            data = z.read(member)
            if member == "SystemStructure.ssd":
                data = data.replace(b'type="application/x-fmu-sharedlibrary"',
                                    b'type="application/x-fmu-sharedlibrary" '
                                    b'implementation="ModelExchange"')
            out.writestr(member, data)
    assert main(["run", "--system", str(archive), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert 'reference: implementation="ModelExchange" asks for model exchange; the FMU ' \
           'MissionReference.fmu offers co-simulation' in err
    assert main(["validate", "--system", str(archive)]) == 1
    assert "asks for model exchange" in capsys.readouterr().out


def test_the_read_back_itself(keepers):
    """held.lost compares what the getter gives with what was set, one batch."""
    with Component("crane", keepers["recompute", 2]) as c:
        c.instantiate()
        c.start(0.0, 1.0, {"mt0_init": 69.0, "gain": 2.0})
        c.exit_initialization()
        (lost,) = c.ignored()
    assert (lost.variable, lost.set, lost.read) == ("mt0_init", [69.0], [50.0])
    assert str(lost) == "crane.mt0_init: set 69.0, the FMU holds 50.0"
    with pytest.raises(IgnoredValueError, match="crane.mt0_init: set 69.0"):
        raise IgnoredValueError([lost])
