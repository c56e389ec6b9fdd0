"""The platforms a native FMU carries binaries for, and the compilers that build them all
from one machine.

zig (the PyPI package ziglang, a dependency) cross-compiles C for every platform here from
one wheel, macOS included, with a glibc 2.17 floor on Linux so that the binaries load on
old boards; Debian's gcc cross compilers (``compiler="gcc"``: cc, aarch64-linux-gnu-gcc,
x86_64-w64-mingw32-gcc) are the other choice, without macOS (docs/platforms.md says why
zig). Which of the binaries are run here, and under what, is the tests' business
(tests/support/cross.py); this module only builds.
"""
import os
import platform as _platform
import shutil
import struct
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from ..cache import ensure
from ..errors import did_you_mean
from .toolchain import BuildError


class ToolchainError(BuildError):
    """A platform cannot be built (or run) here; the message names the platform and what is
    missing (the package to install)."""


@dataclass(frozen=True)
class Platform:
    name: str            # FMI 3.0 platform tuple: binaries/<name>/ of an FMI 3.0 FMU
    fmi2_folder: str     # binaries/<fmi2_folder>/ of an FMI 2.0 FMU
    fmi3_folder: str
    extension: str       # of an FMU binary
    zig_target: str      # zig cc -target
    gcc: str = ""        # Debian's (cross) gcc for the same target, "" if none
    gcc_package: str = ""
    program_suffix: str = ""
    program_libraries: tuple = ()  # what a test host links besides its own libraries

    @property
    def windows(self):
        return self.extension == ".dll"

    @property
    def darwin(self):
        return self.extension == ".dylib"


# glibc 2.17 (2012; CentOS 7, the oldest manylinux2014 base, and the first glibc with
# aarch64): the oldest one zig offers for both Linux targets, so the .so loads on old boards.
PLATFORMS = (
    Platform("x86_64-linux", "linux64", "x86_64-linux", ".so", "x86_64-linux-gnu.2.17",
             "cc", "gcc", program_libraries=("dl",)),
    Platform("aarch64-linux", "aarch64-linux", "aarch64-linux", ".so",
             "aarch64-linux-gnu.2.17", "aarch64-linux-gnu-gcc", "gcc-aarch64-linux-gnu",
             program_libraries=("dl",)),
    Platform("x86_64-windows", "win64", "x86_64-windows", ".dll", "x86_64-windows-gnu",
             "x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64", program_suffix=".exe"),
    # macOS 11 (2020, the first with arm64): zig's default would be its newest SDK's (15.0).
    # FMI 2.0 has one darwin64 folder for both: universal_binary() merges the two.
    Platform("x86_64-darwin", "darwin64", "x86_64-darwin", ".dylib", "x86_64-macos.11.0"),
    Platform("aarch64-darwin", "darwin64", "aarch64-darwin", ".dylib", "aarch64-macos.11.0"),
)
BY_NAME = {p.name: p for p in PLATFORMS}
# What an FMU built here carries by default: the platforms whose binaries are run here.
DEFAULT_PLATFORMS = tuple(p.name for p in PLATFORMS if not p.darwin)

# The native FMUs' flags (heli_cosim.native.CFLAGS): no fused multiply-add contraction,
# so that aarch64 (which has FMA) rounds like x86_64 and like Python.
FMU_FLAGS = ("-ffp-contract=off", "-Wextra", "-Wno-unused-parameter")


def platform_named(name):
    """A Platform by its name, or by an FMI 2.0 folder of one platform only (not darwin64)."""
    if isinstance(name, Platform):
        return name
    if name in BY_NAME:
        return BY_NAME[name]
    folders = [p for p in PLATFORMS if p.fmi2_folder == name]
    if len(folders) == 1:
        return folders[0]
    raise ToolchainError(f"unknown platform '{name}'; known: "
                         f"{', '.join(p.name for p in PLATFORMS)}"
                         f"{did_you_mean(name, [p.name for p in PLATFORMS] + ['all'])}")


def this_platform():
    """This machine's Platform, or None."""
    machine = {"amd64": "x86_64", "arm64": "aarch64"}.get(_platform.machine().lower(),
                                                            _platform.machine().lower())
    system = {"linux": "linux", "win32": "windows", "darwin": "darwin"}.get(sys.platform)
    return BY_NAME.get(f"{machine}-{system}")


# -- compiling -------------------------------------------------------------------------------

def zig():
    """The zig executable of the ziglang package."""
    try:
        import ziglang
    except ImportError:
        raise ToolchainError("zig is not installed: pip install ziglang") from None
    exe = Path(ziglang.__file__).parent / ("zig.exe" if os.name == "nt" else "zig")
    if not exe.is_file():
        raise ToolchainError(f"the ziglang package has no zig executable at {exe}")
    return str(exe)


def _zig_cache_dir():
    """zig's own global cache folder, where zig looks for it (ZIG_GLOBAL_CACHE_DIR, else
    the platform's user cache)."""
    if os.environ.get("ZIG_GLOBAL_CACHE_DIR"):
        return Path(os.environ["ZIG_GLOBAL_CACHE_DIR"])
    if os.name == "nt":
        return Path(os.environ.get("LOCALAPPDATA", Path.home())) / "zig"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "zig"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "zig"


def _link_tree(source, target):
    try:
        shutil.copytree(source, target, copy_function=os.link)
    except OSError:                      # (another file system: copied)
        shutil.rmtree(target, ignore_errors=True)
        shutil.copytree(source, target)
    (Path(target) / LIB_COMPLETE).write_text("")


LIB_COMPLETE = ".heli-cosim-complete"


def zig_lib_dir():
    """The ziglang package's lib folder at a path that does not change with the virtual
    environment: zig keys its cache of the C libraries it builds for a target (mingw's
    CRT, glibc's stubs: minutes of compiling for Windows) by the path of that folder,
    which pip puts inside each environment, so that every new environment built them all
    again. Hard links (a copy across file systems) in zig's own cache folder, one per
    ziglang version; None where that cannot be made (zig then uses its own, as before)."""
    import ziglang
    lib = Path(ziglang.__file__).parent / "lib"
    try:
        version = metadata.version("ziglang")
    except metadata.PackageNotFoundError:
        return None
    target = _zig_cache_dir() / "heli-cosim" / f"lib-{version}"
    try:
        return ensure(target, lambda path: _link_tree(lib, path),
                      lambda path: (path / LIB_COMPLETE).is_file())
    except OSError:
        return None


def _zig_environment():
    lib = zig_lib_dir()
    return None if lib is None else dict(os.environ, ZIG_LIB_DIR=str(lib))


def _compiler(platform, compiler):
    if compiler == "zig":
        return [zig(), "cc", "-target", platform.zig_target]
    if compiler == "gcc":
        if not platform.gcc:
            raise ToolchainError(f"{platform.name}: Debian has no gcc for this target; "
                                 "use compiler='zig' (pip install ziglang)")
        if not shutil.which(platform.gcc):
            raise ToolchainError(f"{platform.name}: {platform.gcc} not found "
                                 f"(apt-get install {platform.gcc_package})")
        return [platform.gcc]
    raise ToolchainError(f"unknown compiler '{compiler}' (zig or gcc)")


def _compile(platform, arguments, output, compiler):
    """Run the compiler in a scratch folder (zig writes a Windows import library .lib, and
    a .pdb without -s, into the working directory) and keep only the output."""
    platform = platform_named(platform)
    command = _compiler(platform, compiler) + list(arguments)
    output = Path(output)
    with tempfile.TemporaryDirectory(prefix="heli_cc_") as tmp:
        built = Path(tmp) / output.name
        done = subprocess.run(command + ["-o", str(built)], capture_output=True, text=True,
                              cwd=tmp, env=_zig_environment() if compiler == "zig" else None)
        if done.returncode != 0 or not built.is_file():
            raise ToolchainError(f"{platform.name}: compiling failed ({' '.join(command)}):\n"
                                 f"{(done.stderr or done.stdout).strip()}")
        output.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(built), output)
    return output, done.stderr.strip()


def compile_shared(platform, sources, output, include_dirs=(), flags=(), libraries=(),
                   compiler="zig"):
    """An FMU binary for ``platform`` from C sources: -std=c99 -O2, stripped. Exports what
    the sources export: the FMI headers' FMI2_Export/FMI3_Export (visibility default on ELF
    and Mach-O, __declspec(dllexport) on Windows, where the linker then exports nothing
    else), the rest hidden by the sources' #pragma GCC visibility. Returns the output path;
    ToolchainError with the compiler's complaint (warnings: ``compile_shared.warnings``)."""
    platform = platform_named(platform)
    args = ["-std=c99", "-O2", "-shared", "-s", "-Wall", *flags]
    if not platform.windows:
        args.append("-fPIC")
    if platform.windows and compiler == "gcc":
        args.append("-static-libgcc")      # no libgcc_s_seh-1.dll
    args += [f"-I{d}" for d in include_dirs] + [str(s) for s in sources]
    args += [f"-l{lib}" for lib in libraries]
    output, compile_shared.warnings = _compile(platform, args, output, compiler)
    return output


def compile_object(platform, source, output, include_dirs=(), flags=(), compiler="zig"):
    """One C file compiled, not linked, with compile_shared's options: for sources whose
    file sets take flags of their own (an FMI 3.0 buildDescription.xml's SourceFileSets);
    compile_shared then links the objects."""
    platform = platform_named(platform)
    args = ["-std=c99", "-O2", "-c", "-Wall", *flags]
    if not platform.windows:
        args.append("-fPIC")
    args += [f"-I{d}" for d in include_dirs] + [str(source)]
    output, compile_object.warnings = _compile(platform, args, output, compiler)
    return output


def compile_program(platform, sources, output, include_dirs=(), libraries=(),
                    compiler="zig"):
    """A test host (an executable) for ``platform``; Linux adds -ldl (glibc 2.17 keeps
    dlopen in libdl). Linked dynamically: under qemu-user it needs runner()'s sysroot."""
    platform = platform_named(platform)
    libraries = [*libraries, *(lib for lib in platform.program_libraries
                               if lib not in libraries)]
    args = ["-std=c99", "-O2", "-Wall", "-Wextra"]
    if platform.windows and compiler == "gcc":
        args.append("-static-libgcc")
    args += [f"-I{d}" for d in include_dirs] + [str(s) for s in sources]
    args += [f"-l{lib}" for lib in libraries]
    output, compile_program.warnings = _compile(platform, args, output, compiler)
    return output


compile_shared.warnings = compile_object.warnings = compile_program.warnings = ""


def universal_binary(slices, output):
    """A macOS universal (fat) Mach-O binary from thin ones (what lipo -create makes; FMI
    2.0's darwin64 folder has one binary for x86_64 and arm64). Each slice keeps its own
    code signature (zig signs arm64 binaries ad hoc)."""
    align = 14                                   # 16 KiB, as lipo aligns arm64 slices
    entries, blobs, offset = [], [], 4096
    for path in slices:
        data = Path(path).read_bytes()
        magic, cputype, cpusubtype = struct.unpack_from("<III", data)
        if magic != 0xFEEDFACF:
            raise ToolchainError(f"{path} is not a thin 64-bit Mach-O binary")
        offset = (offset + (1 << align) - 1) & ~((1 << align) - 1)
        entries.append(struct.pack(">IIIII", cputype, cpusubtype, offset, len(data), align))
        blobs.append((offset, data))
        offset += len(data)
    out = bytearray(offset)
    out[:8] = struct.pack(">II", 0xCAFEBABE, len(entries))
    out[8:8 + 20 * len(entries)] = b"".join(entries)
    for at, data in blobs:
        out[at:at + len(data)] = data
    Path(output).write_bytes(bytes(out))
    return Path(output)


def fmu_binaries(identifier, platforms, fmi_version, out_dir, build):
    """The binaries of an FMU for each of ``platforms`` (names): [(path in the FMU, file)],
    each made by ``build(platform, output)`` under out_dir. FMI 2.0 has one darwin64
    folder for both macOS architectures: a universal binary of the two (a thin one where
    only one is named). Shared by our native FMUs and the source FMUs we compile."""
    fmi3 = str(fmi_version).startswith("3")
    out_dir = Path(out_dir)
    files, darwin = [], []
    for name in platforms:
        platform = platform_named(name)
        binary = out_dir / platform.name / f"{identifier}{platform.extension}"
        build(platform, binary)
        if not fmi3 and platform.darwin:
            darwin.append(binary)
            continue
        folder = platform.fmi3_folder if fmi3 else platform.fmi2_folder
        files.append((f"binaries/{folder}/{binary.name}", binary))
    if darwin:
        universal = out_dir / f"{identifier}.dylib"
        if len(darwin) > 1:
            universal_binary(darwin, universal)
        else:
            shutil.copy2(darwin[0], universal)
        files.append((f"binaries/darwin64/{universal.name}", universal))
    return files


def checked_platforms(platforms=None):
    """The platform names of ``platforms`` (names, FMI 2.0 folders, "all", or a
    comma-separated text of them), in build order; None: this machine's alone."""
    if platforms is None:
        here = this_platform()
        if here is None:
            raise BuildError("this machine is none of the native FMUs' platforms "
                             f"({', '.join(p.name for p in PLATFORMS)}): name them")
        return (here.name,)
    if isinstance(platforms, str):
        platforms = [p.strip() for p in platforms.split(",") if p.strip()]
    if list(platforms) == ["all"]:
        platforms = [p.name for p in PLATFORMS]
    names = [platform_named(p).name for p in platforms]
    if not names:
        raise BuildError("no platform named to build for")
    return tuple(p.name for p in PLATFORMS if p.name in names)
