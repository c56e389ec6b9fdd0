"""Source-only FMUs: an FMU that carries its C sources but no binary for a platform
(OpenModelica and the Reference FMUs ship such) is compiled into one with our own
toolchain (zig, platforms.py), for this machine on first use (``ensure_compiled``, into
the FMU cache) or for the platforms named (``add_platforms``).

What is compiled is what the FMU says, nothing guessed:

* FMI 2.0: the ``<SourceFiles>`` of the interface that is run (``<CoSimulation>`` or
  ``<ModelExchange>``), names relative to sources/, which is the include path. An FMU
  with sources/*.c but no such list is not compilable: which files make the binary is
  not said, and compiling them all can be wrong (the Reference FMUs' sources/ has all.c,
  which #includes the three others: every function would be defined twice).
* FMI 3.0: sources/buildDescription.xml (FMI 3.0 §2.5.1): the BuildConfiguration of the
  interface's model identifier (the one for the platform where one names its platform,
  else the one for all), each SourceFileSet's files with its language, compilerOptions,
  PreprocessorDefinitions (-D, with their value) and IncludeDirectories (relative to
  sources/); its external Libraries are linked (-l). A Library the FMU carries itself
  (external="false") or a language other than C makes the FMU not compilable here.

Every set is C compiled ``-std=gnuNN`` for its language CNN (C99 when none is named):
strict ISO mode hides the POSIX declarations (strdup) that C99 sources such as the
Reference FMUs' use, and a GNU dialect takes every ISO program of that year. Always
``-ffp-contract=off`` (no fused multiply-add: aarch64 rounds as x86_64, as our native
FMUs do) and libm. The FMI headers come from fmpy (toolchain.fmi_headers), after the
FMU's own sources/ folder (FMI 3.0 lets an FMU omit them).
"""
import hashlib
import re
import shlex
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from ..cache import cache_dir, ensure, is_fmu_whole, writing
from ..fmi.standards import interface, model_identifier, offered, standard
from ..version import __version__
from . import platforms as targets
from .toolchain import BuildError, fmi_headers

BUILD_DESCRIPTION = "sources/buildDescription.xml"
LANGUAGES = {"c": "gnu99", "c89": "gnu89", "c90": "gnu89", "c99": "gnu99", "c11": "gnu11",
             "c17": "gnu17", "c18": "gnu17", "c2x": "gnu2x", "c23": "gnu2x"}
FLAGS = ("-ffp-contract=off",)
# A binary's FMI functions have their plain names: FMI 3.0's header takes this to ignore
# the FMI3_FUNCTION_PREFIX that C-code sources define for static linking (the Reference
# FMUs' do, unless DISABLE_PREFIX). fmpy's FMI 2.0 header never prefixes.
FMI3_FLAGS = ("-DFMI3_OVERRIDE_FUNCTION_PREFIX",)
LIBRARIES = ("m",)
# compilers whose options clang does not take: their compilerOptions are not passed on
FOREIGN_COMPILERS = {"msvc", "cl", "cl.exe"}


class NotCompilable(BuildError):
    """The FMU has no sources we can compile for that interface; the message says why."""


@dataclass(frozen=True)
class FileSet:
    files: tuple          # relative to sources/
    flags: tuple          # -std, -D, the set's compilerOptions
    include_dirs: tuple   # relative to sources/


@dataclass(frozen=True)
class Plan:
    """What to compile into one binary: the model identifier, file sets and libraries."""
    identifier: str
    sets: tuple
    libraries: tuple


def _fmi3(md):
    return standard(md).version == 3


def plan(path, md, interface_name=None, platform=None):
    """The Plan of the FMU's binary for that interface (None: the one the master chooses)
    on ``platform`` (None: this machine's), or NotCompilable saying why not."""
    path = Path(path)
    platform = targets.platform_named(platform) if platform else _here()
    interface_name = interface_name or interface(md)
    identifier = model_identifier(md, interface_name)
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        if _fmi3(md):
            found = _fmi3_plan(z, names, identifier, platform)
        else:
            found = _fmi2_plan(z, names, identifier, interface_name)
    for file_set in found.sets:
        for name in file_set.files:
            if not _inside(name) or f"sources/{name}" not in names:
                raise NotCompilable(f"{path.name}: the source file {name} it lists is not "
                                    "in its sources/ folder")
    return found


def compilable(path, md, interface_name=None, platform=None):
    """Whether the FMU has sources we compile for that interface (plan() says why not)."""
    return why_not(path, md, interface_name, platform) is None


def why_not(path, md, interface_name=None, platform=None):
    """Why the FMU cannot be compiled for that interface, or None if it can."""
    try:
        plan(path, md, interface_name, platform)
    except NotCompilable as error:
        return str(error)
    return None


def _here():
    here = targets.this_platform()
    if here is None:
        raise NotCompilable("this machine is none of the platforms we compile for "
                            f"({', '.join(p.name for p in targets.PLATFORMS)})")
    return here


def _inside(name):
    """A path relative to sources/ that stays inside it."""
    p = PurePosixPath(name)
    return name and not p.is_absolute() and ".." not in p.parts and "\\" not in name


def _fmi2_plan(z, names, identifier, interface_name):
    root = ET.fromstring(z.read("modelDescription.xml"))
    tag = "CoSimulation" if interface_name == "co-simulation" else "ModelExchange"
    files = tuple(f.get("name") for f in root.findall(f"{tag}/SourceFiles/File"))
    if not files:
        shipped = sorted(n for n in names if n.startswith("sources/") and n.endswith(".c"))
        why = (f"its sources/ has C files ({len(shipped)}) but its <{tag}> lists none in "
               "<SourceFiles>: which of them make the binary is not said" if shipped else
               "it carries no sources")
        raise NotCompilable(f"{_name(z)}: {why}")
    return Plan(identifier, (FileSet(files, ("-std=gnu99",), ()),), ())


def _fmi3_plan(z, names, identifier, platform):
    if BUILD_DESCRIPTION not in names:
        raise NotCompilable(f"{_name(z)}: it has no {BUILD_DESCRIPTION}")
    try:
        root = ET.fromstring(z.read(BUILD_DESCRIPTION))
    except ET.ParseError as error:
        raise NotCompilable(f"{_name(z)}: its {BUILD_DESCRIPTION} is not XML: {error}") from None
    configs = [c for c in root.findall("BuildConfiguration")
               if c.get("modelIdentifier") == identifier]
    chosen = ([c for c in configs if c.get("platform") == platform.fmi3_folder]
              or [c for c in configs if not c.get("platform")])
    if not chosen:
        raise NotCompilable(f"{_name(z)}: its {BUILD_DESCRIPTION} has no BuildConfiguration "
                            f"of {identifier} for {platform.name}")
    config = chosen[0]
    sets = tuple(_file_set(z, s) for s in config.findall("SourceFileSet"))
    if not sets:
        raise NotCompilable(f"{_name(z)}: the BuildConfiguration of {identifier} has no "
                            "SourceFileSet")
    libraries = []
    for library in config.findall("Library"):
        if library.get("external", "false") not in ("true", "1"):
            raise NotCompilable(f"{_name(z)}: it links the library {library.get('name')} "
                                "that it carries itself (external=\"false\"), which we "
                                "do not link")
        libraries.append(library.get("name"))
    return Plan(identifier, sets, tuple(libraries))


def _file_set(z, element):
    language = (element.get("language") or "C").strip()
    dialect = LANGUAGES.get(language.lower())
    if dialect is None:
        raise NotCompilable(f"{_name(z)}: a SourceFileSet is {language}; we compile C "
                            f"({', '.join(sorted(LANGUAGES))})")
    flags = [f"-std={dialect}", *FMI3_FLAGS]
    for definition in element.findall("PreprocessorDefinition"):
        value = definition.get("value")
        flags.append(f"-D{definition.get('name')}" + ("" if value is None else f"={value}"))
    if (element.get("compiler") or "").lower() not in FOREIGN_COMPILERS:
        flags += shlex.split(element.get("compilerOptions") or "")
    includes = tuple(d.get("name") for d in element.findall("IncludeDirectory"))
    for folder in includes:
        if not _inside(folder):
            raise NotCompilable(f"{_name(z)}: the include directory {folder} is not inside "
                                "its sources/ folder")
    files = tuple(f.get("name") for f in element.findall("SourceFile"))
    return FileSet(files, tuple(flags), includes)


def _name(z):
    return Path(z.filename).name


# -- compiling --------------------------------------------------------------------------

def compile_binary(path, found, platform, output):
    """Compile the FMU's sources by ``found`` (a Plan) into ``output`` for ``platform``:
    one compiler call for one file set, an object per file where there are several."""
    path = Path(path)
    platform = targets.platform_named(platform)
    with tempfile.TemporaryDirectory(prefix="heli_sources_") as tmp:
        tmp = Path(tmp)
        with zipfile.ZipFile(path) as z:
            for member in z.namelist():
                if member.startswith("sources/") and not member.endswith("/"):
                    z.extract(member, tmp)
        sources = tmp / "sources"
        libraries = [*LIBRARIES, *(lib for lib in found.libraries if lib not in LIBRARIES)]

        def includes(file_set):
            return [sources, *(sources / d for d in file_set.include_dirs), fmi_headers()]

        try:
            if len(found.sets) == 1:
                (one,) = found.sets
                targets.compile_shared(platform, [sources / f for f in one.files], output,
                                       includes(one), [*FLAGS, *one.flags], libraries)
            else:
                objects = []
                for k, file_set in enumerate(found.sets):
                    for name in file_set.files:
                        obj = tmp / "objects" / f"{k}-{len(objects)}-{Path(name).stem}.o"
                        objects.append(targets.compile_object(
                            platform, sources / name, obj, includes(file_set),
                            [*FLAGS, *file_set.flags]))
                targets.compile_shared(platform, objects, output, (), FLAGS, libraries)
        except targets.ToolchainError as error:
            if "compiling failed" not in str(error):
                raise                                    # zig missing, not the sources
            raise BuildError(f"{path.name}: compiling its sources for {platform.name} "
                             f"failed: {first_error(str(error), tmp)}") from None
    return Path(output)


_ERROR = re.compile(r"^(?P<file>[^\s:][^:]*):\d+:\d+: (?:fatal )?error: ")


def first_error(text, root):
    """The compiler's first error line, its file named relative to the unzipped FMU
    (sources/model.c:12:5: error: ...); else the first line that says error."""
    lines = text.splitlines()[1:]               # (the first is ours: the command)
    for line in lines:
        match = _ERROR.match(line)
        if match:
            file = Path(match.group("file"))
            try:
                shown = file.resolve().relative_to(Path(root).resolve()).as_posix()
            except ValueError:
                shown = file.name
            return shown + line[len(match.group("file")):]
    return next((line.strip() for line in lines if "error" in line.lower()),
                lines[0].strip() if lines else text.strip())


def _copy_with(path, target, binaries):
    """The FMU at ``path`` written to ``target`` with ``binaries`` ([(name, file)]) added,
    in place of any entry of the same name."""
    replaced = {name for name, _ in binaries}
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as out:
        for item in src.infolist():
            if item.filename not in replaced:
                out.writestr(item, src.read(item.filename))
        for name, file in binaries:
            out.write(file, name)


# -- this machine: the FMU cache ---------------------------------------------------------

def step_version():
    """What the compiled copies depend on besides the FMU: this step, the platforms'
    compiler options, our version and zig's."""
    try:
        from importlib.metadata import version
        zig = version("ziglang")
    except Exception:
        zig = "?"
    h = hashlib.sha256(f"{__version__} sources zig {zig}".encode())
    h.update(Path(__file__).read_bytes() + Path(targets.__file__).read_bytes())
    return h.hexdigest()[:8]


_DIGESTS = {}          # (path, mtime, size) -> the file's sha256


def file_digest(path):
    """The FMU file's sha256 (remembered per file version)."""
    st = Path(path).stat()
    key = (str(Path(path).absolute()), st.st_mtime_ns, st.st_size)
    if key not in _DIGESTS:
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        _DIGESTS[key] = h.hexdigest()
    return _DIGESTS[key]


def compiled_path(path, md, interface_name=None):
    """Where ensure_compiled keeps the FMU's compiled copy: keyed by the file's sha256,
    the binary and the build step's version."""
    binary = standard(md).binary(md, interface_name)
    key = hashlib.sha256(f"{file_digest(path)} {binary} {step_version()}".encode())
    return cache_dir() / f"compiled-{key.hexdigest()[:16]}" / Path(path).name


def ensure_compiled(path, md, interface_name=None):
    """The FMU with this machine's binary for that interface (None: the one the master
    chooses): the FMU itself where it has it, else a copy with the binary compiled from
    its sources, made on first use in the FMU cache (whole or not at all, by one process
    at a time). NotCompilable where it has no sources to compile, BuildError naming the
    FMU and the file the compiler complained about."""
    path = Path(path)
    binary = standard(md).binary(md, interface_name)
    with zipfile.ZipFile(path) as z:
        if binary in z.namelist():
            return path
    found = plan(path, md, interface_name)

    def make(target):
        with tempfile.TemporaryDirectory(prefix="heli_compiled_") as tmp:
            built = compile_binary(path, found, _here(), Path(tmp) / PurePosixPath(binary).name)
            _copy_with(path, target, [(binary, built)])

    return ensure(compiled_path(path, md, interface_name), make, is_fmu_whole)


# -- any platforms ----------------------------------------------------------------------

def add_platforms(fmu, platforms, out):
    """A copy of the source FMU at ``out`` with binaries for ``platforms`` (names, "all",
    or a comma-separated text of them: native.checked_platforms) for each interface it
    has sources for; binaries it has for other platforms are kept. Returns ``out``."""
    from ..fmi.model_description import load_model_description
    from .platforms import checked_platforms
    fmu, out = Path(fmu), Path(out)
    md = load_model_description(fmu, fmu.name)
    names = checked_platforms(platforms)
    interfaces, reasons = {}, []
    for interface_name in offered(md):
        identifier = model_identifier(md, interface_name)
        problem = why_not(fmu, md, interface_name, names[0])
        if problem:
            reasons.append(problem)
        else:
            interfaces.setdefault(identifier, interface_name)
    if not interfaces:
        raise NotCompilable(reasons[0])
    version = standard(md).version
    with tempfile.TemporaryDirectory(prefix="heli_platforms_") as tmp:
        binaries = []
        for identifier, interface_name in interfaces.items():
            def build(platform, output, interface_name=interface_name):
                compile_binary(fmu, plan(fmu, md, interface_name, platform), platform, output)
            binaries += targets.fmu_binaries(identifier, names, version,
                                             Path(tmp) / identifier, build)
        out.parent.mkdir(parents=True, exist_ok=True)
        with writing(out) as target:
            _copy_with(fmu, target, binaries)
    return out
