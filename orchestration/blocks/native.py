"""Build step of the native blocks: each block's C model (fmus/<block>/native/model.c) and
the shared C plumbing and building blocks (fmus/common/native) compiled into an FMU.

Vendor-style FMUs, as a Modelica tool or a C code generator ships them: no Python, no
execution tool, and source-code FMUs (their C sources under ``sources/``, listed in
``SourceFiles``, compile on their own into a working binary). Connectors, parameters,
defaults and units are not written twice: the build derives each modelDescription.xml
from the block's Python FMU's completed one (new GUID and model identifier, no execution
tool) and writes ``variables.h`` (value references, types, start values) for the C code
from the same description.

``clocked=True`` (FMI 3.0, the two controllers): the same C files compiled with the
HELI_CLOCKED of their generated variables.h into a clocked FMU, ``<Block>NativeClocked``,
with one input clock ``sample`` (native_description.py).
"""
import hashlib
import shutil
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from ..cache import cache_dir, ensure, is_fmu_whole, remembered, writing
from ..version import __version__
from .native_description import (build_description, fmi3_description, native_description,
                                 variables_header)
from ..building import platforms as targets
from .python_fmus import (BLOCKS, CBUILD_SOURCE, DESCRIPTION_SOURCE, FMU_SOURCES, ensure_built,
                          facade_class)
from ..building.toolchain import BuildError, compile_shared, compiler, fmi_headers

COMMON_SOURCES = FMU_SOURCES / "common" / "native"
# what the native blocks take from the C library shared with the launcher and the FMU
# server (fmus/common/forward): the reading of a resource location
FORWARD_SOURCES = [FMU_SOURCES / "common" / "forward" / name for name in ("uri.c", "uri.h")]
# FMI version -> the plumbing file that maps its calls onto instance.c, and its headers
PLUMBING = {"2.0": "fmi2Functions.c", "3.0": "fmi3Functions.c"}
FMI_HEADERS = {"2.0": ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               "3.0": ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
# No contraction into fused multiply-adds: the C models round like the Python ones.
CFLAGS = list(targets.FMU_FLAGS)
# the blocks that have a clocked build: the sampled controllers
CLOCKED_BLOCKS = ("position_ctrl", "attitude_ctrl")


def native_identifier(block, clocked=False):
    """The native FMU's model identifier (and file name): HelicopterPlantNative, ...;
    ``clocked``: PositionControllerNativeClocked, AttitudeControllerNativeClocked."""
    return f"{BLOCKS[block]}Native{'Clocked' if clocked else ''}"


def check_clocked(block, fmi_version):
    """A clocked build is FMI 3.0, of a controller."""
    if standard(fmi_version) != "3.0":
        raise BuildError(f"a clocked FMU is FMI 3.0 (clocks are new in FMI 3.0), not FMI "
                         f"{fmi_version}: give fmi_version 3")
    if block not in CLOCKED_BLOCKS:
        raise BuildError(f"'{block}' has no clocked build; the clocked blocks are "
                         f"{', '.join(CLOCKED_BLOCKS)}")


def block_sources(block, fmi_version="2.0"):
    """The C files a block's native FMU is made of: its model, the shared code and the
    plumbing of its FMI version."""
    if block not in BLOCKS:
        raise BuildError(f"unknown block '{block}'; known: {', '.join(BLOCKS)}")
    others = {name for version, name in PLUMBING.items() if version != fmi_version}
    return [p for p in sorted(COMMON_SOURCES.glob("*.[ch]")) if p.name not in others] + \
        FORWARD_SOURCES + sorted((FMU_SOURCES / block / "native").glob("*.[ch]"))


def native_digest(block, python_fmu, fmi_version="2.0", platforms=None, clocked=False):
    """Hash of what a native block is made of: its C sources, this build step, the
    platforms, and the Python FMU's description less what differs between two builds of
    the same sources (GUID, date), so that rebuilding the Python FMU does not rebuild the
    native one."""
    head = (f"{__version__} native {block} FMI {fmi_version} {'clocked ' if clocked else ''}"
            f"{','.join(targets.checked_platforms(platforms))}")
    sources = block_sources(block, fmi_version)
    built_from = [Path(targets.__file__), *sources, Path(__file__), CBUILD_SOURCE,
                  Path(__file__).with_name("native_description.py"), DESCRIPTION_SOURCE,
                  Path(python_fmu)]

    def digest():
        h = hashlib.sha256(head.encode())
        h.update(Path(targets.__file__).read_bytes())
        for path in sources:
            h.update(path.name.encode() + b"\0" + path.read_bytes())
        h.update(Path(__file__).read_bytes() + CBUILD_SOURCE.read_bytes()
                 + Path(__file__).with_name("native_description.py").read_bytes()
                 + DESCRIPTION_SOURCE.read_bytes())
        with zipfile.ZipFile(python_fmu) as z:
            md = ET.fromstring(z.read("modelDescription.xml"))
        for varying in ("guid", "generationDateAndTime"):
            md.attrib.pop(varying, None)
        h.update(ET.tostring(md))
        return h.hexdigest()[:12]
    # (hashed again only when one of those files changes: a run's check is their stats)
    return remembered("native-digests", built_from, digest,
                      f"{head}\n{' '.join(p.name for p in sources)}")


def standard(fmi_version):
    """"2.0" or "3.0" for 2, 3, "3" or "3.0" (the CLI's and build's ints, PLUMBING's keys)."""
    key = f"{float(fmi_version):.1f}" if str(fmi_version).replace(".", "").isdigit() else None
    if key not in PLUMBING:
        raise BuildError(f"native FMUs are FMI {' or '.join(PLUMBING)}, not {fmi_version}")
    return key


def _binaries(identifier, sources, out_dir, fmi_version, platforms):
    """Compile the sources for each platform: [(path in the FMU, file)] (platforms.py
    fmu_binaries: FMI 2.0's darwin64 universal binary)."""
    c_files = sorted(sources.glob("*.c"))

    def build(platform, binary):
        try:
            targets.compile_shared(platform, c_files, binary, [sources], CFLAGS, ["m"])
        except targets.ToolchainError:
            if platform != targets.this_platform() or compiler() is None:
                raise                    # (this machine's binary: its own cc will do)
            compile_shared(c_files, binary, [sources], CFLAGS, ["m"])

    return targets.fmu_binaries(identifier, platforms, fmi_version, out_dir, build)


def compiler_name():
    """What compiles the native binaries, for the description's generationTool."""
    try:
        from importlib.metadata import version
        return f"zig cc {version('ziglang')}"
    except Exception:
        return Path(compiler() or "cc").name


def build_native(block, out_dir, python_fmu=None, fmi_version="2.0",
                 platforms=targets.DEFAULT_PLATFORMS, clocked=False):
    """Compile a native block and package it as out_dir/<identifier>.fmu (whole or not at
    all, also with other processes building into out_dir); ``fmi_version=3``: an
    FMI 3.0 co-simulation FMU of the same model.c (fmi3Functions.c); with
    ``clocked=True`` (FMI 3.0, a controller): its clocked FMU,
    <Block>NativeClocked.fmu."""
    fmi_version = standard(fmi_version)
    if clocked:
        check_clocked(block, fmi_version)
    python_fmu = python_fmu or ensure_built([block])[block]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{native_identifier(block, clocked)}.fmu"
    with writing(target) as path:
        write_native(block, path, python_fmu, fmi_version, platforms, clocked)
    return target


def build_all_native(out_dir, python_fmus=None, fmi_version="2.0",
                     platforms=targets.DEFAULT_PLATFORMS, clocked=False):
    """The four native blocks into out_dir, with binaries for ``platforms`` (default:
    x86_64 and aarch64 Linux, x86_64 Windows): block -> path; ``clocked``: the two
    controllers' clocked FMUs (FMI 3.0)."""
    python_fmus = python_fmus or {}
    return {block: build_native(block, out_dir, python_fmus.get(block), fmi_version,
                                platforms, clocked)
            for block in (CLOCKED_BLOCKS if clocked else BLOCKS)}


def build_native_plant(out_dir, python_plant_fmu=None):
    return build_native("plant", out_dir, python_plant_fmu)


def write_native(block, path, python_fmu, fmi_version="2.0", platforms=None, clocked=False):
    """The native block's FMU at ``path`` (any file name), from its Python FMU, with
    binaries for ``platforms`` (checked_platforms; None: this machine's); ``clocked``:
    its clocked FMI 3.0 FMU."""
    fmi_version = standard(fmi_version)
    if clocked:
        check_clocked(block, fmi_version)
    platforms = targets.checked_platforms(platforms)
    identifier = native_identifier(block, clocked)
    root = native_description(block, python_fmu, str(uuid.uuid4()), identifier,
                              [p.name for p in block_sources(block) if p.suffix == ".c"],
                              compiler_name())
    with tempfile.TemporaryDirectory(prefix="heli_native_") as tmp:
        tmp = Path(tmp)
        sources = tmp / "sources"
        sources.mkdir()
        for source in block_sources(block, fmi_version):
            shutil.copy2(source, sources / source.name)
        for header in FMI_HEADERS[fmi_version]:
            shutil.copy2(fmi_headers() / header, sources / header)
        (sources / "variables.h").write_text(variables_header(block, BLOCKS[block], root,
                                                              clocked))
        if fmi_version == "3.0":
            (sources / "buildDescription.xml").write_bytes(build_description(root))
            root = fmi3_description(root, clocked, [indicator.name for indicator in
                                                    facade_class(block).indicators])
        binaries = _binaries(identifier, sources, tmp / "binaries", fmi_version, platforms)
        ET.indent(root)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml",
                       ET.tostring(root, encoding="UTF-8", xml_declaration=True))
            for name, binary in binaries:
                z.write(binary, name)
            for source in sorted(sources.iterdir()):
                z.write(source, f"sources/{source.name}")
            z.write(FMU_SOURCES / block / "native" / "README.md", "documentation/README.md")


def ensure_native(blocks=None, fmi_version="2.0", platforms=None, clocked=False):
    """The native blocks' FMUs of that FMI version, built on first use into the cache:
    block -> path. ``blocks`` None: all four (``clocked``: the two controllers, their
    clocked FMI 3.0 FMUs). ``platforms`` None: this machine's binary only (what a run
    here loads, built in seconds); an export names them (export-ssp: the default
    three)."""
    fmi_version = standard(fmi_version)
    blocks = tuple(blocks or (CLOCKED_BLOCKS if clocked else BLOCKS))
    for block in blocks if clocked else ():
        check_clocked(block, fmi_version)
    platforms = targets.checked_platforms(platforms)
    suffix = ("" if fmi_version == "2.0" else "-fmi3") + ("-clocked" if clocked else "")
    python_fmus = ensure_built(blocks)
    paths = {}
    for block in blocks:
        digest = native_digest(block, python_fmus[block], fmi_version, platforms, clocked)
        folder = cache_dir() / f"{block}-native{suffix}-{digest}"
        paths[block] = ensure(folder / f"{native_identifier(block, clocked)}.fmu",
                              lambda path, block=block: write_native(
                                  block, path, python_fmus[block], fmi_version, platforms,
                                  clocked),
                              is_fmu_whole)
    return paths


def ensure_native_plant():
    """The native plant FMU, built on first use into the cache."""
    return ensure_native(["plant"])["plant"]
