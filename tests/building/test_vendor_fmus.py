"""Vendor FMUs on the machine at hand: FMUs whose only binary is for x86_64 Windows run
under wine in a process of their own, and any FMU runs isolated (--isolate), a crash,
exit or hang of it ending the run as an FMU error does (build/out_of_process.py). Our
native FMUs and the Reference FMUs, made Windows-only, against their Linux runs."""
import csv
import json
import zipfile

import numpy as np
import pytest
from pythonfmu import FmuBuilder

from heli_cosim.building import out_of_process
from heli_cosim.building.runnable import NotRunnable, prepare
from heli_cosim.blocks.native import build_native, ensure_native
from heli_cosim.blocks.python_fmus import BLOCKS
from heli_cosim.campaigns.flight import Cluster
from heli_cosim.helicopter.spec import FlightSpec
from heli_cosim.campaigns.montecarlo import montecarlo
from heli_cosim.cli.main import main
from heli_cosim.fmi.component import Component
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import System

from support.system import need_program
from support import TESTS as HERE

WINDOWS = {2: "win64", 3: "x86_64-windows"}


def windows_only(fmu, out):
    """A copy of the FMU with its x86_64 Windows binary alone: no other binary, no sources
    (what a Windows vendor ships)."""
    with zipfile.ZipFile(fmu) as z:
        version = 3 if b'fmiVersion="3' in z.read("modelDescription.xml") else 2
        keep = [n for n in z.namelist() if not n.startswith("sources/") and (
            not n.startswith("binaries/") or n.startswith(f"binaries/{WINDOWS[version]}/"))]
        out.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as o:
            for name in keep:
                o.writestr(name, z.read(name))
    return out


@pytest.fixture(scope="module")
def wine():
    need_program("wine", "wine64")
    if out_of_process.wine() is None:
        pytest.fail("wine is on the PATH but no wine64 program was found")


@pytest.fixture(scope="module")
def ours(tmp_path_factory):
    """version -> block -> (our native FMU with Linux and Windows binaries, its
    Windows-only copy)."""
    folder = tmp_path_factory.mktemp("ours")
    out = {}
    for version in (2, 3):
        out[version] = {}
        for block in BLOCKS:
            full = build_native(block, folder / str(version), fmi_version=version,
                                platforms=["x86_64-linux", "x86_64-windows"])
            out[version][block] = (full, windows_only(full, folder / f"win{version}" /
                                                      full.name))
    return out


def fly(system, stop, step=0.01):
    memory = MemoryRecorder()
    master = Master(system, step)
    result = master.run(stop, [memory])
    assert result.completed, result.error
    return memory, master


# -- Windows-only FMUs under wine ------------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_our_windows_only_fmus_fly_the_square_mission_under_wine(wine, ours, tmp_path,
                                                                 capsys, version):
    """All four blocks with their Windows DLL alone, each under wine in its own process,
    against the in-process run of the same FMUs' Linux binaries: the same numbers."""
    def run(which, out):
        replaces = [a for block, fmus in ours[version].items()
                    for a in ("--replace", f"{block}={fmus[which]}")]
        assert main(["run", "--mission", "square", *replaces, "--out", str(out)]) == 0
        with open(out / "results.csv", newline="") as f:
            rows = list(csv.reader(f))
        return rows[0], np.array(rows[1:], dtype=float)
    columns, linux = run(0, tmp_path / "linux")
    capsys.readouterr()
    same, windows = run(1, tmp_path / "windows")
    said = capsys.readouterr().out
    assert same == columns and windows.shape == linux.shape == (20001, len(columns))
    deviation = np.max(np.abs(windows - linux))
    print(f"FMI {version}.0, square mission under wine: largest deviation {deviation:.1e}")
    assert deviation <= 1e-12
    for block in BLOCKS:
        assert f"{block}: Windows binary, under wine, in its own process" in said


def reference_system(fmu, name):
    """A Reference FMU alone, as ``m``; BouncingBall through its model exchange."""
    implementation = "ModelExchange" if name == "BouncingBall" else "any"
    return System({"m": fmu}, [], implementations={"m": implementation})


@pytest.mark.parametrize("standard, name", [
    ("reference2", "Feedthrough"), ("reference2", "BouncingBall"), ("reference2", "VanDerPol"),
    ("reference3", "Feedthrough"), ("reference3", "BouncingBall"),
    ("reference3", "StateSpace")])
def test_another_exporters_fmus_windows_only_give_their_linux_results(wine, tmp_path,
                                                                      standard, name):
    """The Reference FMUs' own Windows binaries under wine, every type (Feedthrough:
    FMI 3.0's Float32 ... Binary, Strings), arrays (StateSpace) and model exchange
    (BouncingBall, integrated by the master, every call forwarded) against the same FMUs'
    Linux binaries in process."""
    from support.foreign import fmus
    fmu = fmus(standard)[name]
    win = windows_only(fmu, tmp_path / f"{name}.fmu")
    linux, _ = fly(reference_system(fmu, name), 1.0)
    windows, master = fly(reference_system(win, name), 1.0)
    assert master.system.route("m")[1] == "Windows binary, under wine, in its own process"
    assert windows.columns == linux.columns and len(windows.rows) == len(linux.rows) == 101
    assert windows.rows == linux.rows
    if name == "BouncingBall":
        assert master.integration["m"]["events"]["state"] > 0


def test_without_wine_one_line_names_the_fmu_its_platforms_and_the_package(ours, monkeypatch):
    monkeypatch.setattr(out_of_process, "wine", lambda: None)
    system = System({"plant": ours[2]["plant"][1]}, [])
    with pytest.raises(NotRunnable, match=r"plant: the FMU HelicopterPlantNative"
                       r"\.fmu carries binaries for win64 only; this machine runs its x86_64 "
                       r"Windows binary under wine, which is not installed \(Debian: "
                       r"apt-get install wine64\)"):
        prepare(system)


def test_a_campaign_on_two_workers_flies_a_windows_only_plant(wine, ours, tmp_path):
    """Every Dask worker makes the plant's wine copy itself: the table equals the one the
    Linux plant gives."""
    def table(plant, out):
        flight = FlightSpec.of(mission="hover", stop_time=2.0, native=True, replace={"plant": str(plant)})
        montecarlo(out, runs=4, spread=0.2, seed=3, spec=flight, cluster=Cluster(workers=2))
        with open(out / "runs.csv", newline="") as f:
            rows = sorted(csv.DictReader(f), key=lambda r: int(r["run"]))
        return [{k: v for k, v in r.items() if "time" not in k} for r in rows]
    linux = table(ours[2]["plant"][0], tmp_path / "linux")
    windows = table(ours[2]["plant"][1], tmp_path / "windows")
    assert [r["status"] for r in windows] == ["completed"] * 4, windows
    assert windows == linux


@pytest.mark.parametrize("version", [2, 3])
def test_a_source_only_plant_is_compiled_and_flies_as_built(ours, tmp_path, capsys, version):
    """Our native plant without any binary: the run compiles its sources (building.sources)
    and flies the plant's own run bit for bit; the terminal and the summary say so."""
    full = ours[version]["plant"][0]
    bare = tmp_path / full.name
    with zipfile.ZipFile(full) as z, zipfile.ZipFile(bare, "w") as o:
        for name in z.namelist():
            if not name.startswith("binaries/"):
                o.writestr(name, z.read(name))
    results = {}
    for label, plant in (("built", full), ("sources", bare)):
        out = tmp_path / label
        assert main(["run", "--mission", "hover", "--stop-time", "5", "--replace",
                     f"plant={plant}", "--out", str(out)]) == 0
        results[label] = (out / "results.csv").read_text()
    assert "plant: compiled from its sources" in capsys.readouterr().out
    assert results["sources"] == results["built"]
    summary = json.loads((tmp_path / "sources" / "summary.json").read_text())
    assert summary["how_run"] == {"plant": "compiled from its sources"}


# -- any FMU in a process of its own ---------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_an_isolated_plant_flies_as_in_process(version):
    plant = ensure_native(["plant"], fmi_version=version)["plant"]
    here, _ = fly(System({"plant": plant}, []), 2.0)
    system = System({"plant": plant}, [], isolated={"plant"})
    there, master = fly(system, 2.0)
    assert master.loop_used == "compiled"           # (the proxy is a binary like any)
    assert system.route("plant")[1] == "in its own process (--isolate)"
    assert there.rows == here.rows


def test_the_fmu_state_crosses_the_process(tmp_path):
    """Get, step, set back, step again: the same outputs (FMU state through the proxy)."""
    plant = out_of_process.out_of_process(ensure_native(["plant"])["plant"], "native")
    with Component("plant", plant) as c:
        c.instantiate()
        c.start(0.0, 10.0)
        c.exit_initialization()
        c.set("Vf", 6.0)
        for k in range(10):
            c.do_step(k * 0.01, 0.01)
        state = c.get_state()
        runs = []
        for _ in range(2):
            for k in range(10, 20):
                c.do_step(k * 0.01, 0.01)
            runs.append((c.get("elevation"), c.get("pitch"), c.get("travel")))
            c.set_state(state)
        c.free_state(state)
    assert runs[0] == runs[1] and runs[0][0] != 0.0


@pytest.fixture(scope="module")
def misbehaving(tmp_path_factory):
    return FmuBuilder.build_FMU(HERE / "fmus" / "misbehaving_plant.py",
                                dest=tmp_path_factory.mktemp("misbehaving"))


@pytest.mark.parametrize("mode, how", [
    (1, "its process was ended by signal 11 (SIGSEGV) in fmi2DoStep"),
    (4, "its process was ended by signal 6 (SIGABRT) in fmi2DoStep"),
    (3, "its process exited with status 3 in fmi2DoStep"),
    (2, "its process did not answer fmi2DoStep within 3 s (the call timeout) and was "
        "ended")], ids=["segfault", "abort", "exit", "hang"])
def test_an_isolated_plant_that_fails_at_1_s_ends_the_run_naming_the_call(
        misbehaving, tmp_path, capsys, mode, how):
    code = main(["run", "--mission", "hover", "--stop-time", "3", "--replace",
                 f"plant={misbehaving}", "--isolate", "plant", "--call-timeout", "3",
                 "--set", f"plant.mode={mode}", "--set", "plant.at=1", "--out",
                 str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 1, err
    assert f"plant: doStep failed at t = 1 s: {how}; results up to t = 1 s kept" in err
    with open(tmp_path / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert len(rows) == 1 + 101 and float(rows[-1][0]) == 1.0


def test_isolate_names_an_unknown_component(tmp_path, capsys):
    assert main(["run", "--mission", "hover", "--stop-time", "1", "--isolate", "plnt",
                 "--out", str(tmp_path)]) == 2
    assert "--isolate plnt: unknown component" in capsys.readouterr().err


def test_a_campaign_run_whose_isolated_plant_crashes_is_a_row_and_the_next_flies(misbehaving):
    """--isolate in a campaign: the crash ends that run's call, not the worker's process."""
    from heli_cosim.blocks.python_fmus import ensure_built
    from heli_cosim.campaigns.worker import Case, Evaluator, Runs
    fmus = dict(ensure_built())
    fmus["plant"] = misbehaving
    blobs = {block: (path.name, path.read_bytes()) for block, path in fmus.items()}
    settings = Runs.of("hover", 1.5, isolated=["plant"], call_timeout=30.0)
    evaluator = Evaluator(blobs, settings)
    try:
        crashed, _, _ = evaluator(Case(1, {"plant": {"mode": 1, "at": 1.0}}))
        flown, _, _ = evaluator(Case(2, {"plant": {"mode": 0}}))
    finally:
        evaluator.close()
    assert crashed["status"] == "failed"
    assert "plant: doStep failed at t = 1 s: its process was ended by signal 11 (SIGSEGV)" \
        in crashed["error"]
    assert flown["status"] == "completed", flown["error"]


@pytest.mark.parametrize("coupling", ["jacobi", "jacobi-ns"])
def test_an_isolated_plant_under_the_jacobi_couplings(coupling):
    plant = ensure_native(["plant"])["plant"]
    runs = []
    for isolated in (set(), {"plant"}):
        system = System({"plant": plant}, [], {"plant": {"Vf": 6.0}}, isolated=isolated)
        memory = MemoryRecorder()
        assert Master(system, 0.01, coupling=coupling).run(1.0, [memory]).completed
        runs.append(memory.rows)
    assert runs[0] == runs[1]
