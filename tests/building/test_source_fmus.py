"""Source-only FMUs (heli_cosim.building.sources): an FMU with sources/ and no binary is
compiled with our toolchain, for this machine into the FMU cache (ensure_compiled) or for
the platforms named (add_platforms, heli-cosim add-platforms). Both standards: our native
plant (FMI 2.0 SourceFiles, FMI 3.0 buildDescription.xml) and the Reference FMUs, every
binary removed; each compiled copy runs in the master as the original binary does."""
import subprocess
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from support import foreign
from support.chost import build_host, clean_environment, run_host, write_plan
from support.cross import binary_format, cross_plan, run_prefix, target_path
from heli_cosim.building import sources
from heli_cosim.blocks.native import build_native, native_identifier
from heli_cosim.building.platforms import BY_NAME, compile_program
from heli_cosim.building.runnable import missing_binary
from heli_cosim.building.toolchain import BuildError, fmi_headers
from heli_cosim.cli.main import main
from heli_cosim.fmi.model_description import load_model_description
from heli_cosim.master.master import Master
from heli_cosim.output.recorders import MemoryRecorder
from heli_cosim.system.system import System

HOST_SOURCE = Path(__file__).parents[1] / "harness" / "host.c"
PLANT_INPUTS = {"Vf": 6.0, "Vb": 5.5}        # off balance: the plant climbs and turns
# The Reference FMUs' binaries were built by their own CI (gcc), ours by zig's clang at
# -O2: the same C, measured equal to the bit; this bound is what the test allows.
REFERENCE_TOLERANCE = 1e-12


def strip_binaries(fmu, target, change=None):
    """A copy of ``fmu`` without binaries/; ``change(name, data)`` may rewrite a member
    (returning None drops it)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as z, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as out:
        for item in z.infolist():
            if item.filename.startswith("binaries/"):
                continue
            data = z.read(item.filename)
            if change is not None:
                data = change(item.filename, data)
            if data is not None:
                out.writestr(item.filename, data)
    return target


def deviation(ours, theirs):
    """The largest difference of two runs' columns (a String column: 0 or inf)."""
    assert sorted(ours) == sorted(theirs)
    worst = 0.0
    for column in theirs:
        if theirs[column].dtype.kind in "fiu":
            worst = max(worst, float(np.max(np.abs(ours[column] - theirs[column]))))
        elif not np.array_equal(ours[column], theirs[column]):
            worst = float("inf")
    return worst


def run_alone(path, parameters=None, stop=2.0, step=0.01):
    """The FMU alone in a System run by the Master: {column: array}."""
    memory = MemoryRecorder()
    system = System({"m": Path(path)}, [], {"m": dict(parameters or {})})
    system.check()
    result = Master(system, step).run(stop, [memory])
    assert result.completed, result.error
    return memory.arrays()


@pytest.fixture(scope="module")
def plant(fmus, tmp_path_factory):
    """Our native plant, FMI 2.0 and 3.0, built for this machine: version -> (original,
    its source-only copy)."""
    out = {}
    for version in (2, 3):
        folder = tmp_path_factory.mktemp(f"plant{version}")
        original = build_native("plant", folder, fmus["plant"], fmi_version=version,
                                platforms=["x86_64-linux"])
        out[version] = original, strip_binaries(original, folder / "source" / original.name)
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The Reference FMUs of both standards: (set, name) -> (original, source-only copy)."""
    folder = tmp_path_factory.mktemp("reference")
    return {(kind, name): (path, strip_binaries(path, folder / kind / path.name))
            for kind in ("reference2", "reference3")
            for name, path in foreign.fmus(kind).items()}


def compiled(path):
    md = load_model_description(path)
    assert missing_binary(path, md) is not None          # the master would refuse it
    assert sources.compilable(path, md)
    begun = time.perf_counter()
    out = sources.ensure_compiled(path, md)
    print(f"{path.name}: compiled in {time.perf_counter() - begun:.2f} s")
    assert out != path and missing_binary(out, load_model_description(out)) is None
    return out


# -- this machine -----------------------------------------------------------------------

@pytest.mark.parametrize("version", [2, 3])
def test_our_source_only_plant_compiles_and_runs_bit_for_bit(plant, version):
    original, source_only = plant[version]
    names = zipfile.ZipFile(source_only).namelist()
    assert not any(n.startswith("binaries/") for n in names)
    assert ("sources/buildDescription.xml" in names) == (version == 3)
    ours = run_alone(compiled(source_only), PLANT_INPUTS)
    theirs = run_alone(original, PLANT_INPUTS)
    assert sorted(ours) == sorted(theirs)
    for column in theirs:
        assert np.array_equal(ours[column], theirs[column]), column
    assert np.ptp(theirs["m.elevation"]) > 0 and np.ptp(theirs["m.travel"]) > 0


REFERENCE = [(kind, name) for kind, names in
             (("reference2", ["BouncingBall", "Dahlquist", "Feedthrough", "Stair", "VanDerPol"]),
              ("reference3", ["BouncingBall", "Dahlquist", "Feedthrough", "Stair", "VanDerPol"]))
             for name in names]


@pytest.mark.parametrize("kind, name", REFERENCE)
def test_a_source_only_reference_fmu_compiles_and_runs_as_its_binary(reference, kind, name):
    """The Reference FMUs carry sources/ (FMI 2.0: all.c in SourceFiles; FMI 3.0: a
    buildDescription.xml of three files and FMI_VERSION=3): compiled, they give the
    shipped binary's run within REFERENCE_TOLERANCE (measured: equal)."""
    original, source_only = reference[kind, name]
    ours = run_alone(compiled(source_only))
    theirs = run_alone(original)
    assert len(theirs["time"]) == 201
    worst = deviation(ours, theirs)
    print(f"{kind} {name}: largest deviation from the shipped binary {worst:g}")
    assert worst <= REFERENCE_TOLERANCE


def test_the_second_call_takes_the_cache_and_compiles_nothing(plant, monkeypatch):
    _, source_only = plant[3]
    md = load_model_description(source_only)
    first = sources.ensure_compiled(source_only, md)
    assert first.parent.parent == sources.cache_dir()

    def no_compile(*args):
        raise AssertionError("compiled again")
    monkeypatch.setattr(sources, "compile_binary", no_compile)
    begun = time.perf_counter()
    again = sources.ensure_compiled(source_only, md)
    took = time.perf_counter() - begun
    print(f"cache hit in {took * 1e3:.1f} ms")
    assert again == first and took < 0.5


def test_the_cache_is_keyed_by_the_fmus_content(plant, tmp_path):
    """The same name with other bytes is another entry; the same bytes elsewhere, the same."""
    _, source_only = plant[2]
    md = load_model_description(source_only)
    moved = tmp_path / "elsewhere" / source_only.name
    moved.parent.mkdir()
    moved.write_bytes(source_only.read_bytes())
    assert sources.compiled_path(moved, md) == sources.compiled_path(source_only, md)
    changed = strip_binaries(source_only, tmp_path / "changed" / source_only.name,
                             lambda n, d: d + b"\n" if n == "documentation/README.md" else d)
    assert sources.compiled_path(changed, md) != sources.compiled_path(source_only, md)


def test_an_fmu_with_its_binary_is_given_back_as_it_is(plant):
    original, _ = plant[2]
    assert sources.ensure_compiled(original, load_model_description(original)) == original


def broken(path, target, file="model.c"):
    """``path`` with a syntax error in sources/<file>'s last line."""
    return strip_binaries(path, target, lambda n, d: d + b"\nint broken = ;\n"
                          if n == f"sources/{file}" else d)


@pytest.mark.parametrize("which", ["plant2", "plant3", "reference2", "reference3"])
def test_a_syntax_error_names_the_fmu_and_the_file_in_one_line(plant, reference, tmp_path,
                                                               which):
    path = (plant[int(which[-1])][1] if which.startswith("plant")
            else reference[which, "VanDerPol"][1])
    bad = broken(path, tmp_path / f"Broken{which}.fmu")
    md = load_model_description(bad)
    with pytest.raises(BuildError) as caught:
        sources.ensure_compiled(bad, md)
    message = str(caught.value)
    print(message)
    assert "\n" not in message
    assert message.startswith(f"Broken{which}.fmu: compiling its sources for x86_64-linux")
    assert "sources/model.c:" in message and "error:" in message
    assert not sources.compiled_path(bad, md).exists()         # nothing half made


def test_what_cannot_be_compiled_says_why(reference, plant, tmp_path):
    """FMI 2.0 C files without a <SourceFiles> list; an FMI 3.0 buildDescription.xml of
    another model identifier (the Reference StateSpace's says LinearTransform, its old
    name); a binary-only FMU; a listed file that is not there; C++."""
    def refusal(path):
        md = load_model_description(path)
        assert not sources.compilable(path, md)
        with pytest.raises(sources.NotCompilable) as caught:
            sources.ensure_compiled(path, md)
        assert str(caught.value) == sources.why_not(path, md)
        return str(caught.value)

    def no_lists(name, data):
        if name != "modelDescription.xml":
            return data
        root = ET.fromstring(data)
        for part in root:
            for files in part.findall("SourceFiles"):
                part.remove(files)
        return ET.tostring(root)
    unlisted = strip_binaries(reference["reference2", "Dahlquist"][0],
                              tmp_path / "unlisted.fmu", no_lists)
    assert "lists none in <SourceFiles>" in refusal(unlisted)
    assert "no BuildConfiguration of StateSpace" in refusal(
        reference["reference3", "StateSpace"][1])
    assert "carries no sources" in refusal(strip_binaries(
        unlisted, tmp_path / "empty.fmu", lambda n, d: None if n.startswith("sources/") else d))
    # MapleSim's CoupledClutches lists CoupledClutches.c in <SourceFiles> and ships an
    # empty sources/ folder
    clutches = foreign.fmus("maplesim")["CoupledClutches_CS_linux64"]
    assert "CoupledClutches.c it lists is not in its sources/" in refusal(
        strip_binaries(clutches, tmp_path / "cc.fmu"))
    gone = strip_binaries(reference["reference3", "Stair"][1], tmp_path / "gone.fmu",
                          lambda n, d: None if n == "sources/model.c" else d)
    assert "model.c it lists is not in its sources/" in refusal(gone)
    cpp = strip_binaries(reference["reference3", "Stair"][1], tmp_path / "cpp.fmu",
                         lambda n, d: d.replace(b'"C99"', b'"C++11"')
                         if n.endswith("buildDescription.xml") else d)
    assert "is C++11; we compile C" in refusal(cpp)


def test_several_file_sets_with_their_options_and_include_directories(reference, tmp_path):
    """The Reference BouncingBall 3.0 rewritten into two SourceFileSets: model.c with its
    definition as compilerOptions and model.h and config.h moved to include/ (an
    IncludeDirectory), the rest with a PreprocessorDefinition. Without the include
    directory it does not compile; with it, it runs as the shipped binary."""
    original, _ = reference["reference3", "BouncingBall"]
    description = """<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="BouncingBall">
    <SourceFileSet language="C99">
      <SourceFile name="fmi3Functions.c"/><SourceFile name="cosimulation.c"/>
      <PreprocessorDefinition name="FMI_VERSION" value="3"/>
      <IncludeDirectory name="include"/>
    </SourceFileSet>
    <SourceFileSet language="C11" compilerOptions="-DFMI_VERSION=3 -O1">
      <SourceFile name="model.c"/>%s
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>"""

    def rewrite(include):
        def change(name, data):
            if name == "sources/buildDescription.xml":
                return (description % include).encode()
            if name in ("sources/model.h", "sources/config.h"):
                return None
            return data
        path = strip_binaries(original, tmp_path / f"two_sets{bool(include)}.fmu", change)
        with zipfile.ZipFile(original) as z, zipfile.ZipFile(path, "a") as out:
            for header in ("model.h", "config.h"):
                out.writestr(f"sources/include/{header}", z.read(f"sources/{header}"))
        return path
    found = sources.plan(rewrite(""), load_model_description(original))
    assert [s.flags for s in found.sets] == [
        ("-std=gnu99", *sources.FMI3_FLAGS, "-DFMI_VERSION=3"),
        ("-std=gnu11", *sources.FMI3_FLAGS, "-DFMI_VERSION=3", "-O1")]
    without = rewrite("")
    with pytest.raises(BuildError, match=r"sources/model.c:\d+:\d+: (fatal )?error: "
                                         r"'config.h' file not found"):
        sources.ensure_compiled(without, load_model_description(without))
    ours = run_alone(compiled(rewrite('<IncludeDirectory name="include"/>')))
    theirs = run_alone(original)
    assert deviation(ours, theirs) <= REFERENCE_TOLERANCE


# -- any platform: add-platforms --------------------------------------------------------

ALL = ("x86_64-linux", "aarch64-linux", "x86_64-windows", "x86_64-darwin", "aarch64-darwin")


def binaries(path):
    with zipfile.ZipFile(path) as z:
        return sorted(n for n in z.namelist() if n.startswith("binaries/") and n[-1] != "/")


@pytest.mark.parametrize("version", [2, 3])
def test_add_platforms_writes_a_binary_for_each_platform(plant, tmp_path, version):
    """FMI 2.0: linux64, aarch64-linux, win64 and darwin64 (a universal binary of the two
    macOS architectures); FMI 3.0: a folder per platform tuple. Each binary is of its
    platform's format and machine; the sources stay."""
    _, source_only = plant[version]
    begun = time.perf_counter()
    out = sources.add_platforms(source_only, "all", tmp_path / "all.fmu")
    print(f"FMI {version}.0 plant, {len(ALL)} platforms: {time.perf_counter() - begun:.1f} s")
    identifier = native_identifier("plant")
    if version == 2:
        expected = {"binaries/linux64/%s.so": ("ELF", "x86_64"),
                    "binaries/aarch64-linux/%s.so": ("ELF", "aarch64"),
                    "binaries/win64/%s.dll": ("PE", "x86_64"),
                    "binaries/darwin64/%s.dylib": ("Mach-O universal", None)}
    else:
        expected = {f"binaries/{p}/%s{BY_NAME[p].extension}": fmt for p, fmt in zip(ALL, [
            ("ELF", "x86_64"), ("ELF", "aarch64"), ("PE", "x86_64"), ("Mach-O", "x86_64"),
            ("Mach-O", "aarch64")])}
    expected = {name % identifier: fmt for name, fmt in expected.items()}
    assert binaries(out) == sorted(expected)
    with zipfile.ZipFile(out) as z:
        for name, fmt in expected.items():
            (tmp_path / "x").write_bytes(z.read(name))
            assert binary_format(tmp_path / "x") == fmt, name
        assert sorted(n for n in z.namelist() if n.startswith("sources/")) == \
            sorted(n for n in zipfile.ZipFile(source_only).namelist() if n.startswith("sources/"))
    ours = run_alone(out, PLANT_INPUTS)                 # this machine's binary runs
    theirs = run_alone(plant[version][0], PLANT_INPUTS)
    assert all(np.array_equal(ours[c], theirs[c]) for c in theirs)


def test_add_platforms_keeps_the_binaries_of_other_platforms(reference, tmp_path):
    original, _ = reference["reference2", "Stair"]
    added = "binaries/aarch64-linux/Stair.so"
    assert added not in binaries(original)
    out = sources.add_platforms(original, "aarch64-linux", tmp_path / "Stair.fmu")
    assert binaries(out) == sorted(binaries(original) + [added])
    with zipfile.ZipFile(out) as z, zipfile.ZipFile(original) as o:
        assert all(z.read(name) == o.read(name) for name in binaries(original))
        (tmp_path / "x").write_bytes(z.read(added))
    assert binary_format(tmp_path / "x") == ("ELF", "aarch64")




@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("platform", ["aarch64-linux", "x86_64-windows"])
def test_the_added_binaries_run_on_their_platform(plant, tmp_path, request, platform,
                                                  version):
    """The plant compiled by add-platforms, flown 2 s in tests/harness/host.c under
    qemu-user or wine: the x86_64 Linux run of the same FMU's binary, bit for bit on
    aarch64, within 1e-12 on Windows (its libm's sin and cos)."""
    prefix = run_prefix(platform)
    if BY_NAME[platform].windows:
        request.getfixturevalue("wine")
    out = sources.add_platforms(plant[version][1], ["x86_64-linux", platform],
                                tmp_path / f"plant{version}.fmu")
    system = System({"plant": out}, [], {"plant": dict(PLANT_INPUTS)})
    record = [f"plant.{name}" for name in ("elevation", "pitch", "travel")]
    plan = write_plan(system, tmp_path / "fmus", 2.0, record=record)
    done, _, linux = run_host(build_host(tmp_path), plan, tmp_path / "linux.csv",
                              env=clean_environment())
    assert done.returncode == 0, done.stderr
    p = BY_NAME[platform]
    cross = cross_plan(plan, platform, version)
    host = compile_program(p, [HOST_SOURCE], tmp_path / p.name / f"host{p.program_suffix}",
                           [fmi_headers(), HOST_SOURCE.parent])
    csv = tmp_path / f"{platform}.csv"
    done = subprocess.run(prefix + [target_path(p, host), target_path(p, cross),
                                    target_path(p, csv)],
                          capture_output=True, text=True, timeout=300, env=clean_environment())
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    theirs = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    assert len(theirs) == len(linux) == 201
    worst = max(float(np.max(np.abs(theirs[c] - linux[c]))) for c in record)
    print(f"{platform} FMI {version}.0: largest deviation {worst:g}")
    assert worst <= (1e-12 if p.windows else 0.0)
    assert np.ptp(linux["plant.travel"]) > 0


def test_the_add_platforms_command(plant, tmp_path, capsys):
    _, source_only = plant[2]
    out = tmp_path / "cli.fmu"
    code = main(["add-platforms", str(source_only), "--platforms",
                 "x86_64-linux,x86_64-windows", "--out", str(out)])
    printed = capsys.readouterr()
    assert code == 0, printed.err
    identifier = native_identifier("plant")
    assert binaries(out) == [f"binaries/linux64/{identifier}.so",
                             f"binaries/win64/{identifier}.dll"]
    assert str(out) in printed.out and "x86_64-windows" in printed.out


@pytest.mark.parametrize("case, message", [
    ("absent", "FMU file not found"),
    ("unknown platform", "unknown platform 'sparc-linux'"),
    ("no sources", "the source file blocks.c it lists is not in its sources/ folder"),
])
def test_the_add_platforms_command_refuses_bad_input_in_one_line(plant, reference, tmp_path,
                                                                 capsys, case, message):
    fmu, platforms = plant[2][1], "x86_64-linux"
    if case == "absent":
        fmu = tmp_path / "absent.fmu"
    elif case == "unknown platform":
        platforms = "sparc-linux"
    else:
        fmu = strip_binaries(plant[2][0], tmp_path / "none.fmu",
                             lambda n, d: None if n.startswith("sources/") else d)
    out = tmp_path / "out.fmu"
    code = main(["add-platforms", str(fmu), "--platforms", platforms, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert err.startswith("heli-cosim: error: ") and not out.exists()
