"""The FMU cache shared by processes started at once, on an empty cache and on one that
killed processes left half-written; and the pieces it is made of."""
import json
import os
import subprocess
import sys

import pytest

from heli_cosim.blocks import python_fmus as build
from heli_cosim.cache import ensure, is_elf_whole, is_fmu_whole
from heli_cosim.fmi.unpack import content_digest, unpacked
from support.helpers import open_block


def start_all(cache, tmp_path, fmus):
    """Four runs, a build of the four FMUs, a build of the four native ones, a validation,
    a small campaign and a run of the native FMUs, started together on one cache; their
    (exit code, stderr, out)."""
    commands = [["run", "--mission", "hover", "--stop-time", "1", "--out"]] * 4 + [
        ["build", "--out"],
        ["build", "--native", "--out"],
        ["validate", fmus["plant"], "--block", "plant"],
        ["montecarlo", "--mission", "hover", "--stop-time", "1", "--runs", "2",
         "--workers", "1", "--out"],
        ["run", "--native", "--mission", "hover", "--stop-time", "1", "--out"]]
    env = dict(os.environ, HELI_COSIM_CACHE=str(cache))
    started = []
    for k, command in enumerate(commands):
        out = tmp_path / f"{k}-{command[0]}"
        args = [*command, out] if command[-1] == "--out" else command
        started.append((out, subprocess.Popen(
            [sys.executable, "-m", "heli_cosim.cli.main", *map(str, args)], env=env, cwd=tmp_path,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)))
    return [(p.wait(), p.stderr.read(), out) for out, p in started]


def assert_all_succeeded(results, cache):
    for code, err, out in results:
        assert code == 0, f"{out.name}: exit {code}: {err}"
    for code, err, out in results[:4] + results[-1:]:
        assert json.loads((out / "summary.json").read_text())["completed"]
    for block, name in build.BLOCKS.items():             # the native run's and build's
        (native,) = cache.glob(f"{block}-native-*/{name}Native.fmu")
        assert is_fmu_whole(native)
    assert sorted(p.name for p in results[4][2].iterdir()) == sorted(
        f"{name}.fmu" for name in build.BLOCKS.values())
    for block, name in build.BLOCKS.items():
        assert is_fmu_whole(cache / f"{block}-{build.source_digest(block)}" / f"{name}.fmu")
    assert not list(cache.rglob("*.partial")), "a temporary file was left in the cache"


def test_processes_started_at_once_on_an_empty_cache(tmp_path, fmus):
    cache = tmp_path / "cache"
    assert_all_succeeded(start_all(cache, tmp_path, fmus), cache)


def test_processes_started_at_once_on_a_half_written_cache(tmp_path, fmus):
    """What killed processes leave: temporary files (the old fixed name and ours), an
    entry folder without its FMU, a truncated and an empty FMU, a truncated launcher, a
    half-unpacked FMU."""
    cache = tmp_path / "cache"
    entry = {block: cache / f"{block}-{build.source_digest(block)}" for block in build.BLOCKS}
    for folder in entry.values():
        folder.mkdir(parents=True)
    whole = fmus["plant"].read_bytes()
    (entry["plant"] / ".HelicopterPlant.fmu.partial").write_bytes(whole[:1000])
    (entry["plant"] / ".HelicopterPlant.fmu.4242.0badcafe.partial").write_bytes(whole[:5000])
    (entry["attitude_ctrl"] / "AttitudeController.fmu").write_bytes(whole[: len(whole) // 2])
    (entry["reference"] / "MissionReference.fmu").write_bytes(b"")
    if build.launcher_wanted():
        launcher = build.launcher_binary()          # in the tests' own cache
        cut = cache / launcher.parent.name / launcher.name
        cut.parent.mkdir()
        cut.write_bytes(launcher.read_bytes()[:4096])
    half = cache / "unpacked" / content_digest(fmus["plant"])
    (half / "resources").mkdir(parents=True)
    (half.parent / f".{half.name}.4242.0badcafe.partial" / "binaries").mkdir(parents=True)
    assert_all_succeeded(start_all(cache, tmp_path, fmus), cache)
    if build.launcher_wanted():
        assert is_elf_whole(cut)
    assert (half / "modelDescription.xml").is_file()


def test_ensure_makes_an_entry_once_and_keeps_nothing_of_a_failure(tmp_path):
    target = tmp_path / "entry" / "file.txt"
    valid = lambda path: path.is_file() and path.read_text() == "whole"  # noqa: E731
    made = []

    def make(path):
        made.append(path)
        path.write_text("whole")
    assert ensure(target, make, valid) == target
    assert ensure(target, make, valid) == target
    assert len(made) == 1 and made[0].parent == target.parent and made[0] != target

    def fail(path):
        path.write_text("half")
        raise OSError("disk full")
    target.write_text("half")
    with pytest.raises(OSError, match="disk full"):
        ensure(target, fail, valid)
    assert not target.exists()
    assert sorted(p.name for p in target.parent.iterdir()) == [".file.txt.lock",
                                                                 ".file.txt.making"]


def test_unpacked_once_per_content_and_kept(tmp_path, fmus):
    copy = tmp_path / "copy.fmu"
    copy.write_bytes(fmus["reference"].read_bytes())
    folder = unpacked(fmus["reference"])
    assert unpacked(copy) == folder and (folder / "modelDescription.xml").is_file()
    assert unpacked(fmus["plant"]) != folder


def test_instances_share_the_unpacked_folder_and_leave_it(fmus):
    with open_block(fmus, "reference", name="a") as a, \
            open_block(fmus, "reference", name="b") as b:
        folder = unpacked(fmus["reference"])
        assert a.instance.unzipDirectory == b.instance.unzipDirectory == folder
    assert (folder / "modelDescription.xml").is_file()


@pytest.mark.skipif(not build.launcher_wanted(), reason="no launcher on this machine")
def test_truncated_files_are_told_from_whole_ones(tmp_path, fmus):
    launcher = build.launcher_binary()
    cut = tmp_path / "cut"
    assert is_elf_whole(launcher) and is_fmu_whole(fmus["plant"])
    cut.write_bytes(launcher.read_bytes()[:-1])
    assert not is_elf_whole(cut)
    cut.write_bytes(fmus["plant"].read_bytes()[:-1])
    assert not is_fmu_whole(cut)
    assert not is_fmu_whole(tmp_path / "missing.fmu")


def _fields(value, seen):
    """A model description as nested plain data (attrs objects by their fields, each
    object once), to compare a remembered one with a fresh parse."""
    if isinstance(value, (str, int, float, bool, type(None), bytes)):
        return value
    if isinstance(value, type) or callable(value):
        return ("by reference", value)
    if id(value) in seen:
        return ("seen", type(value).__name__, seen[id(value)])
    seen[id(value)] = len(seen)
    if isinstance(value, (list, tuple)):
        return [_fields(v, seen) for v in value]
    if isinstance(value, dict):
        return {k: _fields(v, seen) for k, v in value.items()}
    names = getattr(type(value), "__attrs_attrs__", None)
    names = [a.name for a in names] if names is not None else sorted(vars(value))
    return (type(value).__name__, {n: _fields(getattr(value, n), seen) for n in names})


def test_a_model_description_is_parsed_once_per_content_and_read_back_the_same(
        tmp_path, fmus):
    """load_model_description keeps fmpy's parse in the cache by the FMU's content: a copy
    elsewhere is not parsed again, and what is read back is the parse field by field."""
    from fmpy import read_model_description
    from heli_cosim.cache import cache_dir
    from heli_cosim.fmi import model_description as component
    from heli_cosim.blocks.native import ensure_native
    for fmu in [*fmus.values(), *ensure_native().values(), *ensure_native(fmi_version=3).values()]:
        fresh = read_model_description(str(fmu), validate=False)
        first = component.load_model_description(fmu)
        copy = tmp_path / fmu.name
        copy.write_bytes(fmu.read_bytes())
        parses = []
        patch = pytest.MonkeyPatch()
        patch.setattr(component, "read_model_description",
                      lambda *a, **k: parses.append(a) or fresh)
        try:
            again = component.load_model_description(copy)
        finally:
            patch.undo()
        assert parses == [] and again is not first
        assert _fields(again, {}) == _fields(fresh, {}) == _fields(first, {})
    assert list((cache_dir() / "remembered" / "descriptions").iterdir())
