"""The native FMUs on every platform they carry, each binary run here before we call it
working: the Windows DLLs under wine and the aarch64 Linux ones under qemu-user fly the
200 s square mission in tests/harness/host.c built for that platform, FMI 2.0 and 3.0,
against the x86_64 Linux run of the same FMUs; the bad-input checks give the same status
and message; the binaries need nothing a bare target lacks and export only the FMI
functions. macOS binaries are built and inspected only (docs/platforms.md)."""
import re
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from support.chost import HOST_SOURCE, ERRORS_SOURCE, build_errors_host, build_host, \
    clean_environment, run_host, write_plan
from support.cross import (binary_exports, binary_format, binary_imports, cross_plan,
                           file_uri, glibc_versions, macos_minimum, run_prefix, target_path)
from heli_cosim.blocks.native import BLOCKS, build_all_native, native_identifier
from heli_cosim.building.platforms import BY_NAME, DEFAULT_PLATFORMS, PLATFORMS, compile_program
from heli_cosim.building.toolchain import fmi_headers
from heli_cosim.helicopter.runner import make_system
from support.host_cases import ALL_OUTPUTS, BAD_INPUT

RUN_HERE = [name for name in DEFAULT_PLATFORMS if name != "x86_64-linux"]
FMI2_FOLDERS = {"x86_64-linux": "linux64", "aarch64-linux": "aarch64-linux",
                "x86_64-windows": "win64"}


@pytest.fixture(scope="module")
def multi(tmp_path_factory, fmus):
    """The four native blocks, FMI 2.0 and 3.0, with binaries for every platform."""
    return {version: build_all_native(tmp_path_factory.mktemp(f"multi{version}"), fmus,
                                      fmi_version=version, platforms="all")
            for version in (2, 3)}


def cross_host(platform, source, out_dir, libraries=()):
    """A test host of tests/harness built for ``platform``."""
    out = out_dir / f"{source.stem}{BY_NAME[platform].program_suffix}"
    return compile_program(platform, [source], out, [fmi_headers(), source.parent],
                           libraries)


def test_every_fmu_carries_each_platforms_binary_in_its_standards_folder(multi):
    fmi2 = {"linux64", "aarch64-linux", "win64", "darwin64"}
    fmi3 = {p.fmi3_folder for p in PLATFORMS}
    for version, folders in ((2, fmi2), (3, fmi3)):
        for block, path in multi[version].items():
            names = [n for n in zipfile.ZipFile(path).namelist() if n.startswith("binaries/")]
            assert {n.split("/")[1] for n in names} == folders, (block, names)
            assert len(names) == len(folders)


def test_the_default_build_carries_the_three_platforms_run_here(native_fmus):
    for block, path in native_fmus.items():
        folders = {n.split("/")[1] for n in zipfile.ZipFile(path).namelist()
                   if n.startswith("binaries/")}
        assert folders == {"linux64", "aarch64-linux", "win64"}, block


def binaries_of(path, folder, into):
    with zipfile.ZipFile(path) as z:
        names = [n for n in z.namelist() if n.startswith(f"binaries/{folder}/")]
        z.extractall(into, names)
    return [into / n for n in names]


@pytest.mark.parametrize("version", [2, 3])
def test_the_binaries_need_nothing_a_bare_target_lacks_and_export_only_fmi(
        multi, tmp_path, version):
    """Windows: KERNEL32 and the C runtime (UCRT's api-ms-win-crt-*), no libgcc or
    winpthread DLL; Linux: libm (and libc) alone, glibc 2.17 at most, so an old board
    loads them; macOS: libSystem, macOS 11 at the oldest. Exports: the FMI functions."""
    prefix = "fmi2" if version == 2 else "fmi3"
    for block, path in multi[version].items():
        for platform in PLATFORMS:
            folder = platform.fmi2_folder if version == 2 else platform.fmi3_folder
            (binary,) = binaries_of(path, folder, tmp_path / block / folder)
            kind, machine = binary_format(binary)
            imports = binary_imports(platform, binary)
            exports = binary_exports(platform, binary)
            where = f"{block} {folder}"
            if platform.windows:
                assert (kind, machine) == ("PE", "x86_64"), where
                assert all(d == "KERNEL32.dll" or d.startswith("api-ms-win-crt-")
                           for d in imports), (where, imports)
            elif platform.darwin:
                assert kind.startswith("Mach-O"), where
                assert imports == ["/usr/lib/libSystem.B.dylib"], (where, imports)
                assert macos_minimum(binary) == "11.0", where
                exports = [e for e in exports if e not in ("_mh_dylib_header", "__dso_handle")]
            else:
                assert (kind, machine) == ("ELF", platform.name.split("-")[0]), where
                assert set(imports) <= {"libm.so.6", "libc.so.6"}, (where, imports)
                newest = glibc_versions(binary)[-1]
                assert tuple(map(int, newest.split("."))) <= (2, 17), (where, newest)
            assert exports and all(e.startswith(prefix) for e in exports), (where, exports)
    assert version == 2 or len(exports) > 60          # (FMI 3.0: every function)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("platform", RUN_HERE)
def test_the_square_mission_flies_on_each_platform_as_on_linux(
        multi, tmp_path, request, platform, version):
    """200 s, every output of the four blocks against the x86_64 Linux run of the same
    FMUs in the same host: bit-identical on aarch64 (glibc's libm there too), within
    1e-12 on Windows (its libm rounds sin, exp, ... otherwise; measured ~3e-15)."""
    prefix = run_prefix(platform)
    if BY_NAME[platform].windows:
        request.getfixturevalue("wine")
    system = make_system("square")
    for block, path in multi[version].items():
        system.replace(block, path)
    plan = write_plan(system, tmp_path / "fmus", 200.0, record=ALL_OUTPUTS)
    done, _, linux = run_host(build_host(tmp_path), plan, tmp_path / "linux.csv",
                              env=clean_environment())
    assert done.returncode == 0, done.stderr
    host = cross_host(platform, HOST_SOURCE, tmp_path / platform)
    out = tmp_path / f"{platform}.csv"
    done = subprocess.run(prefix + [target_path(platform, host),
                                    target_path(platform, cross_plan(plan, platform, version)),
                                    target_path(platform, out)],
                          capture_output=True, text=True, timeout=600, env=clean_environment())
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    theirs = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert len(theirs) == len(linux) == 20001
    deviation = {c: float(np.max(np.abs(theirs[c] - linux[c]))) for c in ALL_OUTPUTS}
    worst = max(deviation, key=deviation.get)
    print(f"{platform} FMI {version}.0: largest deviation {deviation[worst]:.3g} ({worst})")
    if BY_NAME[platform].windows:
        assert deviation[worst] <= 1e-12
    else:
        assert deviation[worst] == 0.0
    assert theirs["reference.travel_ref"].max() > np.radians(19)     # the mission was flown


def bad_input_lines(command, env=None):
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, (done.stdout + done.stderr)[-3000:]
    return [re.sub(r"\s+$", "", line) for line in done.stdout.splitlines()]


@pytest.mark.parametrize("platform", RUN_HERE)
@pytest.mark.parametrize("block", BAD_INPUT)
def test_bad_input_gives_the_same_status_and_message_on_each_platform(
        native_fmus, tmp_path, request, platform, block):
    """NaN input, parameter out of range, fixed parameter set, doStep before
    initialisation, zero step, wrong GUID, remote locations: tests/harness/native_errors.c
    prints each case's status and message; every line the same as on Linux."""
    prefix = run_prefix(platform)
    if BY_NAME[platform].windows:
        request.getfixturevalue("wine")
    path = native_fmus[block]
    folder = tmp_path / "fmu"
    with zipfile.ZipFile(path) as z:
        z.extractall(folder)
    md = read_model_description(str(path))
    variables = {v.name: v.valueReference for v in md.modelVariables}
    name, parameter, bad, _, output = BAD_INPUT[block]
    arguments = [md.guid, None, str(variables[name]) if name else "-",
                 str(variables[parameter]), bad, str(variables[output])]
    identifier = native_identifier(block)
    linux = [str(build_errors_host(tmp_path)),
             str(folder / "binaries" / "linux64" / f"{identifier}.so"), md.guid,
             (folder / "resources").as_uri(), *arguments[2:]]
    p = BY_NAME[platform]
    exe = cross_host(platform, ERRORS_SOURCE, tmp_path / platform, ["m"])
    theirs = prefix + [target_path(platform, exe),
                       target_path(platform, folder / "binaries" / FMI2_FOLDERS[platform]
                                   / f"{identifier}{p.extension}"),
                       md.guid, file_uri(platform, folder / "resources"), *arguments[2:]]
    ours = bad_input_lines(linux, clean_environment())
    assert len(ours) >= 10 and any("status 3" in line for line in ours)
    assert bad_input_lines(theirs, clean_environment()) == ours
    assert BLOCKS[block] in " ".join(ours)


def test_validate_reports_the_platforms_and_warns_when_this_machines_is_missing(
        native_fmus, fmus, tmp_path):
    import heli_cosim
    report = heli_cosim.validate(native_fmus["plant"], "plant")
    assert report.passed, report.text()
    assert "binaries for aarch64-linux, linux64, win64" in report.text()
    windows_only = build_all_native(tmp_path, fmus, platforms=["x86_64-windows"])["plant"]
    report = heli_cosim.validate(windows_only, "plant")
    text = report.text()
    assert "binaries for win64" in text      # (and its sources: compiled, vendor-fmus.md)
    assert ("ok", "no binary for this machine (binaries/linux64/HelicopterPlantNative.so):"
            " compiled from its sources") in report.checks
    assert report.passed and any(status == "ok" and "behaviour" in message
                                 for status, message in report.checks), text
    arm = build_all_native(tmp_path / "arm", fmus, platforms=["aarch64-linux"])["plant"]
    bare = tmp_path / "arm-only" / arm.name
    bare.parent.mkdir()
    with zipfile.ZipFile(arm) as z, zipfile.ZipFile(bare, "w") as out:
        for name in z.namelist():
            if not name.startswith("sources/"):
                out.writestr(name, z.read(name))
    report = heli_cosim.validate(bare, "plant")
    assert any(status == "warn" and message.startswith(
        "no binary for this machine (binaries/linux64/HelicopterPlantNative.so): its "
        "behaviour cannot be checked here") for status, message in report.checks), \
        report.text()
    assert ("skip", "behaviour: not run, no binary for this machine") in report.checks
    assert not any(status == "ok" and "behaviour" in message
                   for status, message in report.checks)


def test_export_ssp_native_packs_the_multi_platform_fmus(tmp_path):
    from heli_cosim.cli.main import main
    archive = tmp_path / "native.ssp"
    assert main(["export-ssp", str(archive), "--native", "--stop-time", "10"]) == 0
    with zipfile.ZipFile(archive) as z:
        for name in [n for n in z.namelist() if n.endswith(".fmu")]:
            z.extract(name, tmp_path)
            folders = {n.split("/")[1] for n in zipfile.ZipFile(tmp_path / name).namelist()
                       if n.startswith("binaries/")}
            assert folders == {"linux64", "aarch64-linux", "win64"}, name
    assert main(["export-ssp", str(tmp_path / "x.ssp"), "--platforms", "win64"]) == 2
