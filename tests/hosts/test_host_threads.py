"""Our FMUs under the threading patterns of real co-simulation engines (tests/harness/threads.c).

libcosim steps FMUs on a thread pool and unloads them before its threads end (it crashed
at exit in a thread-specific-data destructor of an unloaded FMU); Ecos ends its worker
threads after the run (it aborted in PyGILState_Release). Each pattern must exit 0, and
run clean under valgrind, with all four Python FMUs and the four native ones in one process;
and the same with their FMI 3.0 builds (pythonfmu3 behind our FMI 3.0 launcher, the native
FMI 3.0 plumbing), alone and with the FMI 2.0 ones: sixteen FMUs, two launchers, one
interpreter.
"""
import shutil
import subprocess

import pytest

from support.chost import build_threads_host, clean_environment, fmu_argument
from support.system import need_program

PATTERNS = ["pool-before-free", "pool-after-free", "handoff", "unload-live-threads",
            "exit-without-free", "exit-after-free"]


@pytest.fixture(scope="module")
def threads_host(tmp_path_factory):
    return build_threads_host(tmp_path_factory.mktemp("threads"))


def thread_arguments(folder, python, native):
    """The threads host's arguments for the four Python and the four native FMUs."""
    paths = dict(python, **{f"native_{block}": path for block, path in native.items()})
    return [fmu_argument(path, folder / name) for name, path in paths.items()]


@pytest.fixture(scope="module")
def fmu_arguments(fmus, native_fmus, tmp_path_factory):
    return thread_arguments(tmp_path_factory.mktemp("extracted"), fmus, native_fmus)


@pytest.fixture(scope="module")
def fmi3_arguments(tmp_path_factory):
    from heli_cosim.blocks.python_fmus import ensure_built
    from heli_cosim.blocks.native import ensure_native
    return thread_arguments(tmp_path_factory.mktemp("extracted3"), ensure_built(fmi_version=3),
                     ensure_native(fmi_version=3))


@pytest.fixture(scope="module")
def arguments(fmu_arguments, fmi3_arguments):
    """The FMUs of each standard, and of both in one process."""
    return {"fmi2": fmu_arguments, "fmi3": fmi3_arguments,
            "both": fmu_arguments + fmi3_arguments}


def run_pattern(host, pattern, arguments, wrapper=(), steps=20):
    return subprocess.run([*wrapper, str(host), pattern, str(steps), *arguments],
                          capture_output=True, text=True, env=clean_environment(), timeout=600)


@pytest.mark.parametrize("standards", ["fmi2", "fmi3", "both"])
@pytest.mark.parametrize("pattern", PATTERNS)
def test_threading_pattern_exits_cleanly(threads_host, arguments, standards, pattern):
    fmus = arguments[standards]
    done = run_pattern(threads_host, pattern, fmus, steps=200 if standards != "both" else 100)
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"{pattern}: {len(fmus)} FMUs, done" in done.stdout


@pytest.mark.parametrize("standards", ["fmi2", "fmi3"])
@pytest.mark.parametrize("pattern", PATTERNS)
def test_threading_pattern_is_clean_under_valgrind(threads_host, arguments, standards,
                                                   pattern):
    done = run_pattern(threads_host, pattern, arguments[standards],
                       [need_program("valgrind"), "--quiet", "--error-exitcode=99"])
    assert done.returncode == 0, done.stderr[-3000:]
    assert "Invalid" not in done.stderr


def test_the_patterns_reach_a_defect(threads_host, fmu_arguments, tmp_path):
    """The harness can fail: a launcher whose thread destructor uses PyGILState_Release
    (as ours did) aborts in the pool pattern."""
    import heli_cosim.blocks.python_fmus as build
    from heli_cosim.building.toolchain import compile_shared
    host_source = build.LAUNCHER_SOURCE.with_name("python_host.c")
    source = host_source.read_text()
    old = source.replace("py.ThreadStateClear(tstate);\n    py.ThreadStateDeleteCurrent();",
                         "((void (*)(int))dlsym(RTLD_DEFAULT, \"PyGILState_Release\"))(1);")
    assert old != source
    (tmp_path / "old.c").write_text(old)
    compile_shared([tmp_path / "old.c" if p == host_source else p
                    for p in build.launcher_sources(2)],
                   tmp_path / "old.so",
                   include_dirs=[build.LAUNCHER_SOURCE.parent, *build.LAUNCHER_INCLUDES],
                   libraries=["dl", "pthread"])
    plant = fmu_arguments[list(build.BLOCKS).index("plant")]
    binary = plant.split(",")[0]
    copy = tmp_path / "plant"
    shutil.copytree(binary.rsplit("/binaries/", 1)[0], copy)
    shutil.copy(tmp_path / "old.so", copy / "binaries" / binary.rsplit("/binaries/", 1)[1])
    argument = plant.replace(binary.rsplit("/binaries/", 1)[0], str(copy))
    done = run_pattern(threads_host, "pool-before-free", [argument])
    assert done.returncode != 0 and "PyGILState_Release" in done.stderr
