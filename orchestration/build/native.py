"""Build step of the native blocks: each block's C model (fmus/<block>/native/model.c) and
the shared C plumbing and building blocks (fmus/common/native) compiled into an FMU.

Vendor-style FMUs, as a Modelica tool or a C code generator ships them: no Python, no
execution tool, and source-code FMUs (their C sources under ``sources/``, listed in
``SourceFiles``, compile on their own into a working binary). Connectors, parameters,
defaults and units are not written twice: the build derives each modelDescription.xml
from the block's Python FMU's completed one (new GUID and model identifier, no execution
tool) and writes ``variables.h`` (value references, types, start values) for the C code
from the same description.
"""
import hashlib
import shutil
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy

from ..cache import cache_dir, ensure, is_fmu_whole, writing
from ..version import __version__
from .native_description import (build_description, fmi3_description, native_description,
                                 variables_header)
from .python_fmus import BLOCKS, CBUILD_SOURCE, FMU_SOURCES, ensure_built
from .toolchain import BuildError, compile_shared, compiler, fmi_headers

COMMON_SOURCES = FMU_SOURCES / "common" / "native"
# FMI version -> the plumbing file that maps its calls onto instance.c, and its headers
PLUMBING = {"2.0": "fmi2Functions.c", "3.0": "fmi3Functions.c"}
FMI_HEADERS = {"2.0": ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               "3.0": ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
# No contraction into fused multiply-adds: the C models round like the Python ones.
CFLAGS = ["-ffp-contract=off", "-Wextra", "-Wno-unused-parameter"]


def native_identifier(block):
    """The native FMU's model identifier (and file name): HelicopterPlantNative, ..."""
    return f"{BLOCKS[block]}Native"


def block_sources(block, fmi_version="2.0"):
    """The C files a block's native FMU is made of: its model, the shared code and the
    plumbing of its FMI version."""
    if block not in BLOCKS:
        raise BuildError(f"unknown block '{block}'; known: {', '.join(BLOCKS)}")
    others = {name for version, name in PLUMBING.items() if version != fmi_version}
    return [p for p in sorted(COMMON_SOURCES.glob("*.[ch]")) if p.name not in others] + \
        sorted((FMU_SOURCES / block / "native").glob("*.[ch]"))


def native_digest(block, python_fmu, fmi_version="2.0"):
    """Hash of what a native block is made of: its C sources, this build step, and the
    Python FMU's description less what differs between two builds of the same sources
    (GUID, date), so that rebuilding the Python FMU does not rebuild the native one."""
    h = hashlib.sha256(f"{__version__} native {block} FMI {fmi_version}".encode())
    for path in block_sources(block, fmi_version):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    h.update(Path(__file__).read_bytes() + CBUILD_SOURCE.read_bytes()
             + Path(__file__).with_name("native_description.py").read_bytes())
    with zipfile.ZipFile(python_fmu) as z:
        md = ET.fromstring(z.read("modelDescription.xml"))
    for varying in ("guid", "generationDateAndTime"):
        md.attrib.pop(varying, None)
    h.update(ET.tostring(md))
    return h.hexdigest()[:12]


def standard(fmi_version):
    """"2.0" or "3.0" for 2, 3, "3" or "3.0" (the CLI's and build's ints, PLUMBING's keys)."""
    key = f"{float(fmi_version):.1f}" if str(fmi_version).replace(".", "").isdigit() else None
    if key not in PLUMBING:
        raise BuildError(f"native FMUs are FMI {' or '.join(PLUMBING)}, not {fmi_version}")
    return key


def build_native(block, out_dir, python_fmu=None, fmi_version="2.0"):
    """Compile a native block and package it as out_dir/<identifier>.fmu (whole or not at
    all, also with other processes building into out_dir); ``fmi_version=3``: an
    FMI 3.0 co-simulation FMU of the same model.c (fmi3Functions.c)."""
    fmi_version = standard(fmi_version)
    python_fmu = python_fmu or ensure_built([block])[block]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{native_identifier(block)}.fmu"
    with writing(target) as path:
        write_native(block, path, python_fmu, fmi_version)
    return target


def build_all_native(out_dir, python_fmus=None, fmi_version="2.0"):
    """The four native blocks into out_dir: block -> path."""
    python_fmus = python_fmus or {}
    return {block: build_native(block, out_dir, python_fmus.get(block), fmi_version)
            for block in BLOCKS}


def build_native_plant(out_dir, python_plant_fmu=None):
    return build_native("plant", out_dir, python_plant_fmu)


def write_native(block, path, python_fmu, fmi_version="2.0"):
    """The native block's FMU at ``path`` (any file name), from its Python FMU."""
    fmi_version = standard(fmi_version)
    if not fmpy.platform.startswith(("linux", "darwin")):
        raise BuildError(f"the native blocks build on Linux and macOS, not on {fmpy.platform}")
    identifier = native_identifier(block)
    root = native_description(block, python_fmu, str(uuid.uuid4()), identifier,
                              [p.name for p in block_sources(block) if p.suffix == ".c"],
                              Path(compiler() or "cc").name)
    binary = f"{identifier}{fmpy.sharedLibraryExtension}"
    platform = fmpy.platform
    with tempfile.TemporaryDirectory(prefix="heli_native_") as tmp:
        tmp = Path(tmp)
        sources = tmp / "sources"
        sources.mkdir()
        for source in block_sources(block, fmi_version):
            shutil.copy2(source, sources / source.name)
        for header in FMI_HEADERS[fmi_version]:
            shutil.copy2(fmi_headers() / header, sources / header)
        (sources / "variables.h").write_text(variables_header(block, BLOCKS[block], root))
        if fmi_version == "3.0":
            platform = fmpy.platform_tuple
            (sources / "buildDescription.xml").write_bytes(build_description(root))
            root = fmi3_description(root)
        compile_shared(sorted(sources.glob("*.c")), tmp / binary, [sources], CFLAGS, ["m"])
        ET.indent(root)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml",
                       ET.tostring(root, encoding="UTF-8", xml_declaration=True))
            z.write(tmp / binary, f"binaries/{platform}/{binary}")
            for source in sorted(sources.iterdir()):
                z.write(source, f"sources/{source.name}")
            z.write(FMU_SOURCES / block / "native" / "README.md", "documentation/README.md")


def ensure_native(blocks=tuple(BLOCKS), fmi_version="2.0"):
    """The native blocks' FMUs of that FMI version, built on first use into the cache:
    block -> path."""
    fmi_version = standard(fmi_version)
    suffix = "" if fmi_version == "2.0" else "-fmi3"
    python_fmus = ensure_built(blocks)
    paths = {}
    for block in blocks:
        digest = native_digest(block, python_fmus[block], fmi_version)
        folder = cache_dir() / f"{block}-native{suffix}-{digest}"
        paths[block] = ensure(folder / f"{native_identifier(block)}.fmu",
                              lambda path, block=block: write_native(
                                  block, path, python_fmus[block], fmi_version),
                              is_fmu_whole)
    return paths


def ensure_native_plant():
    """The native plant FMU, built on first use into the cache."""
    return ensure_native(["plant"])["plant"]
