"""The native FMUs are source-code FMUs, ready for a real-time target: their sources
alone compile into a working binary (with fmpy's CMake build and with a bare cc), which
needs nothing beyond libm, and runs bit for bit as the shipped one."""
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description

from heli_cosim.blocks.python_fmus import BLOCKS
from heli_cosim.building.toolchain import compiler
from heli_cosim.blocks.native import native_identifier
from heli_cosim.validation.references import run_scenario
from support.symbols import MATH, RUNTIME, undefined_symbols


def source_only_copy(fmu, folder):
    """The FMU unzipped without its binaries: what a tool that compiles FMUs gets."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    shutil.rmtree(folder / "binaries")
    return folder


def repack(folder, path):
    with zipfile.ZipFile(path, "w") as z:
        for item in sorted(folder.rglob("*")):
            if item.is_file():
                z.write(item, item.relative_to(folder).as_posix())
    return path


@pytest.mark.parametrize("block", BLOCKS)
def test_sources_are_listed_and_complete(native_fmus, block):
    md = read_model_description(str(native_fmus[block]))
    (files,) = [s.sourceFiles for s in md.buildConfigurations[0].sourceFileSets]
    names = zipfile.ZipFile(native_fmus[block]).namelist()
    shipped = sorted(n.split("/", 1)[1] for n in names if n.startswith("sources/"))
    assert sorted(files) == sorted(n for n in shipped if n.endswith(".c"))
    assert {"fmi2Functions.c", "blocks.c", "model.c", "variables.h",
            "fmi2Functions.h"} <= set(shipped)


@pytest.mark.parametrize("block", BLOCKS)
def test_shipped_binary_imports_only_libm(native_fmus, block, tmp_path):
    with zipfile.ZipFile(native_fmus[block]) as z:
        z.extractall(tmp_path)
    binary = (tmp_path / "binaries" / fmpy.platform /
              f"{native_identifier(block)}{fmpy.sharedLibraryExtension}")
    symbols = undefined_symbols(binary)
    assert symbols - RUNTIME <= MATH, symbols - RUNTIME - MATH
    assert symbols & MATH                                         # it does use libm
    # it exports the FMI functions and nothing of its own: two blocks in one process, even
    # loaded RTLD_GLOBAL, cannot bind each other's model_step or building blocks
    done = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True,
                          text=True, check=True)
    exported = {line.split()[-1] for line in done.stdout.splitlines() if line}
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal"} <= exported
    assert all(name.startswith("fmi2") for name in exported - {"_init", "_fini"}), exported


@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's build needs cmake")
@pytest.mark.parametrize("block", BLOCKS)
def test_fmpy_builds_a_working_binary_from_the_sources(native_fmus, fmus, block, tmp_path):
    from fmpy.build import build_platform_binary
    folder = source_only_copy(native_fmus[block], tmp_path / "fmu")
    (tmp_path / "build").mkdir()
    build_platform_binary(folder, tmp_path / "build")
    binary = (folder / "binaries" / fmpy.platform /
              f"{native_identifier(block)}{fmpy.sharedLibraryExtension}")
    assert binary.is_file()
    assert undefined_symbols(binary) - RUNTIME <= MATH
    rebuilt = repack(folder, tmp_path / f"{native_identifier(block)}.fmu")
    # fmpy's Release build (-O3, no -ffp-contract=off) still rounds as Python on x86-64,
    # whose baseline has no fused multiply-add
    assert run_scenario(block, rebuilt) == run_scenario(block, fmus[block])


@pytest.mark.skipif(compiler() is None, reason="no C compiler")
@pytest.mark.parametrize("block", BLOCKS)
def test_a_bare_cc_builds_a_working_binary_from_the_sources(native_fmus, fmus, block,
                                                            tmp_path):
    """`cc -shared -fPIC sources/*.c -lm`, nothing else: no include path, no definition."""
    folder = source_only_copy(native_fmus[block], tmp_path / "fmu")
    binary = (folder / "binaries" / fmpy.platform /
              f"{native_identifier(block)}{fmpy.sharedLibraryExtension}")
    binary.parent.mkdir(parents=True)
    sources = sorted(str(p.relative_to(folder)) for p in (folder / "sources").glob("*.c"))
    subprocess.run([compiler(), "-shared", "-fPIC", *sources, "-lm", "-o", str(binary)],
                   cwd=folder, check=True)
    assert undefined_symbols(binary) - RUNTIME <= MATH
    rebuilt = repack(folder, tmp_path / f"{native_identifier(block)}.fmu")
    python = np.array(run_scenario(block, fmus[block])[1:])
    assert np.array_equal(np.array(run_scenario(block, rebuilt)[1:]), python)


def test_numbers_in_messages_are_written_as_python_writes_them(tmp_path):
    """text_real (the native FMUs' number formatting, no C library) against repr(float)
    on 60 000 doubles: random bit patterns (subnormals, huge, NaN, inf), random values
    and short decimals, powers of ten and the edges of fixed notation."""
    import random
    import struct
    from heli_cosim.blocks.native import COMMON_SOURCES
    exe = tmp_path / "repr_check"
    subprocess.run([compiler(), "-std=c99", "-O2", "-Wall", f"-I{COMMON_SOURCES}",
                    str(Path(__file__).parents[1] / "harness" / "repr_check.c"),
                    str(COMMON_SOURCES / "text.c"), "-lm", "-o", str(exe)], check=True)
    rng = random.Random(13)
    values = [0.0, -0.0, 1.0, 0.1, 1e-4, 1e-5, 1e16, 1e15, 9999999999999998.0, 5e-324,
              2.2250738585072014e-308, 1.7976931348623157e308, float("nan"), float("inf"),
              -float("inf"), 0.0825, -16.55, 2.0 ** 52, 2.0 ** -1022, 1e23, 2 / 3]
    values += [10.0 ** k for k in range(-320, 309)]
    for _ in range(20000):
        values.append(struct.unpack("<d", struct.pack("<Q", rng.getrandbits(64)))[0])
        values.append(rng.uniform(-100, 100))
        values.append(round(rng.uniform(-1e4, 1e4), rng.randint(0, 8)))
    text = "".join(f"{struct.unpack('<Q', struct.pack('<d', v))[0]:016x}\n" for v in values)
    done = subprocess.run([str(exe)], input=text, capture_output=True, text=True, check=True)
    written = done.stdout.splitlines()
    assert len(written) == len(values)
    wrong = [(repr(v), w) for v, w in zip(values, written) if repr(v) != w]
    assert wrong == []
