"""FMUs that run in a process of their own: a Windows-only FMU under wine on Linux, or any
FMU isolated from the process that imports it (a crash of it ends a call, not the run).

The FMU is copied with a binary for this machine that is our proxy (fmu_server/proxy.c):
it starts our server (fmu_server/server.c, built for Windows by zig, or for this machine)
with the FMU's own binary, and forwards every FMI call to it. So the copy is an ordinary
FMU to every importer: fmpy, the master's compiled loop, a C host, an engine. The copies
and the tools are cached (keyed by the FMU's digest and the sources' own).
docs/vendor-fmus.md says what it costs and what is not forwarded.
"""
import hashlib
import os
import shutil
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from .. import fmus
from ..cache import cache_dir, ensure, is_fmu_whole
from . import platforms as targets
from .toolchain import BuildError, compile_shared, compiler, fmi_headers

SOURCES = Path(__file__).with_name("fmu_server")
# the C library the proxy and server share with the launcher (pipes, processes, mapping)
FORWARD = Path(fmus.__file__).resolve().parent / "common" / "forward"
FORWARD_SOURCES = [FORWARD / "process.c"]
SERVER = "heli_fmu_server"
WINDOWS = targets.platform_named("x86_64-windows")
RUNNERS = ("wine", "native")
# (the FMI major version, this machine's folder, the Windows folder)
FOLDERS = {2: ("linux64", "win64"), 3: ("x86_64-linux", "x86_64-windows")}


def _digest(*extra):
    h = hashlib.sha256("out-of-process 1".encode())
    for path in sorted(SOURCES.iterdir()) + sorted(FORWARD.glob("*.[ch]")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    h.update(Path(__file__).read_bytes())
    for item in extra:
        h.update(str(item).encode() + b"\0")
    return h.hexdigest()[:12]


def _tool(name, make):
    """A tool (proxy or server) built once into the cache."""
    return ensure(cache_dir() / f"fmu-server-{_digest()}" / name, make,
                  lambda p: p.is_file() and p.stat().st_size > 0)


def proxy(version):
    """The proxy library of FMI ``version`` (2 or 3) for this machine."""
    if compiler() is None:
        raise BuildError("an FMU in a process of its own needs a C compiler here for its "
                         "proxy (set CC, or install gcc)")
    return _tool(f"proxy{version}.so", lambda path: compile_shared(
        [SOURCES / "proxy.c", *FORWARD_SOURCES], path, [SOURCES, FORWARD],
        [f"-DPROXY_FMI={version}", "-Wno-format-truncation"], ["dl"]))


def server(runner):
    """The server executable: for Windows (wine) or for this machine (native)."""
    if runner == "wine":
        return _tool(f"{SERVER}.exe", lambda path: targets.compile_program(
            WINDOWS, [SOURCES / "server.c", *FORWARD_SOURCES], path,
            [SOURCES, FORWARD, fmi_headers()]))

    def make(path):
        import subprocess
        done = subprocess.run([compiler(), "-std=c99", "-O2", "-Wall", f"-I{fmi_headers()}",
                               f"-I{FORWARD}", str(SOURCES / "server.c"),
                               *map(str, FORWARD_SOURCES), "-o", str(path), "-ldl"],
                              capture_output=True, text=True)
        if done.returncode != 0:
            raise BuildError(f"compiling the FMU server failed:\n{done.stderr.strip()}")
    return _tool(SERVER, make)


def wine():
    """The wine program that runs the Windows server here, or None."""
    for choice in (os.environ.get("HELI_COSIM_WINE"), "/usr/lib/wine/wine64",
                   shutil.which("wine64"), shutil.which("wine")):
        if choice and Path(choice).is_file() and os.access(choice, os.X_OK):
            return choice
    return None


def serve_python(fmu):
    """Where the FMU is a plain pythonfmu one (resources/slavemodule.txt: its binary takes
    Python from its importer), the server of an isolated instance is told this
    interpreter's libpython, home and path (HELI_COSIM_SERVER_*: our server alone reads
    them; a child Python of ours must not get a PYTHONHOME)."""
    import sysconfig
    with zipfile.ZipFile(fmu) as z:
        if "resources/slavemodule.txt" not in z.namelist():
            return
    library = Path(sysconfig.get_config_var("LIBDIR") or "") / \
        (sysconfig.get_config_var("LDLIBRARY") or "")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not library.is_file():
        raise BuildError(f"{Path(fmu).name}: a pythonfmu FMU in a process of its own needs "
                         "a Python built as a shared library (this one is not)")
    os.environ.setdefault("HELI_COSIM_SERVER_PRELOAD", str(library))
    os.environ.setdefault("HELI_COSIM_SERVER_PYTHONHOME", sys.base_prefix)
    os.environ.setdefault("HELI_COSIM_SERVER_PYTHONPATH",
                          os.pathsep.join(p for p in sys.path if p))


def identifiers(md_root):
    """The model identifiers of the FMU's interfaces, from its modelDescription.xml."""
    return sorted({el.get("modelIdentifier") for el in md_root
                   if el.tag in ("CoSimulation", "ModelExchange") and el.get("modelIdentifier")})


def out_of_process(fmu, runner):
    """A copy of ``fmu`` whose binary for this machine runs it in a process of its own:
    ``runner`` "wine" (its x86_64 Windows binary, under wine) or "native" (its binary for
    this machine, isolated). Cached by the FMU's digest; BuildError names what is
    missing."""
    if runner not in RUNNERS:
        raise BuildError(f"runner '{runner}': one of {', '.join(RUNNERS)}")
    fmu = Path(fmu)
    if runner == "native":
        serve_python(fmu)
    data = fmu.read_bytes()
    key = hashlib.sha256(data).hexdigest()[:16]
    target = cache_dir() / f"out-of-process-{runner}-{_digest()}" / key / fmu.name
    return ensure(target, lambda path: _write(fmu, path, runner), is_fmu_whole)


def _write(fmu, path, runner):
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        members = {name: z.read(name) for name in z.namelist() if not name.endswith("/")}
    version = int(root.get("fmiVersion", "2").split(".")[0])
    here, windows = FOLDERS[version]
    extension = ".so"
    out = dict(members)
    tool = server(runner)
    for identifier in identifiers(root):
        mine = f"binaries/{here}/{identifier}{extension}"
        if runner == "wine":
            theirs = f"binaries/{windows}/{identifier}.dll"
            if theirs not in members:
                raise BuildError(f"{fmu.name}: no x86_64 Windows binary {theirs} to run "
                                 "under wine")
            out[f"binaries/{windows}/{SERVER}.exe"] = tool.read_bytes()
            config = f"runner wine\nserver ../{windows}/{SERVER}.exe\nlibrary ../{windows}/" \
                     f"{identifier}.dll\n"
        else:
            if mine not in members:
                raise BuildError(f"{fmu.name}: no binary {mine} for this machine to isolate")
            for name, blob in members.items():      # the binary's folder whole: its
                if name.startswith(f"binaries/{here}/"):      # siblings are its own
                    out[f"binaries/{here}/out-of-process/{name.split('/', 2)[2]}"] = blob
            out[f"binaries/{here}/{SERVER}"] = tool.read_bytes()
            config = f"runner native\nserver {SERVER}\nlibrary out-of-process/" \
                     f"{identifier}{extension}\n"
        out[mine] = proxy(version).read_bytes()
        out[f"binaries/{here}/{identifier}.remote"] = config.encode()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, blob in out.items():
            info = zipfile.ZipInfo(name, (1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.endswith(SERVER) else 0o644) << 16
            z.writestr(info, blob)


__all__ = ["out_of_process", "wine", "proxy", "server", "BuildError"]
