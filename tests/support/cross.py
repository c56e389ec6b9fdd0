"""Running and inspecting the binaries of every platform a native FMU carries, from this
x86_64 Linux machine: Windows programs under wine, aarch64 Linux ones under qemu-user with
Debian's aarch64 C library; macOS binaries are built and inspected, never run.
(Compiling is heli_cosim.building.platforms.)"""
import os
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

from heli_cosim.building.platforms import BY_NAME, ToolchainError, platform_named, this_platform

from .system import missing


# -- running ---------------------------------------------------------------------------------

AARCH64_SYSROOT = Path("/usr/aarch64-linux-gnu")


def wine_prefix():
    """$WINEPREFIX, else a prefix of our own in the user's cache (made on first use: ~5 s)."""
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return Path(os.environ.get("WINEPREFIX") or cache / "heli-cosim" / "wine64")


def runner(platform):
    """The command prefix that runs a program of ``platform`` on this machine: [] for its
    own, wine (headless: no DISPLAY, quiet, own prefix, no Mono/Gecko prompts) for
    Windows, qemu-aarch64 with Debian's aarch64 sysroot for aarch64 Linux."""
    platform = platform_named(platform)
    if platform == this_platform():
        return []
    if platform.windows and sys.platform.startswith("linux"):
        wine = shutil.which("wine64") or next(
            (w for w in ("/usr/lib/wine/wine64", "/usr/lib64/wine/wine64") if Path(w).is_file()),
            None) or shutil.which("wine")
        if not wine:
            raise ToolchainError(f"{platform.name}: cannot run Windows programs here: wine is "
                                 "not installed (apt-get install wine64)")
        return ["env", "-u", "DISPLAY", "-u", "WAYLAND_DISPLAY", "WINEDEBUG=-all",
                "WINEDLLOVERRIDES=mscoree,mshtml=", f"WINEPREFIX={wine_prefix()}", wine]
    if platform.name == "aarch64-linux" and sys.platform.startswith("linux"):
        qemu = shutil.which("qemu-aarch64") or shutil.which("qemu-aarch64-static")
        if not qemu:
            raise ToolchainError(f"{platform.name}: cannot run aarch64 programs here: "
                                 "qemu-user is not installed (apt-get install qemu-user)")
        if not (AARCH64_SYSROOT / "lib" / "ld-linux-aarch64.so.1").exists():
            raise ToolchainError(f"{platform.name}: no aarch64 C library at {AARCH64_SYSROOT} "
                                 "for qemu-aarch64 -L (apt-get install libc6-arm64-cross)")
        return [qemu, "-L", str(AARCH64_SYSROOT)]
    raise ToolchainError(f"{platform.name}: its programs cannot run on this machine "
                         f"({this_platform().name if this_platform() else sys.platform}); "
                         "its binaries are built and inspected only")


class wine_session:
    """A persistent wineserver for the runs inside the ``with`` block, primed (wineboot,
    the prefix made on first use) with no pipes open: without it every wine run whose
    output is captured waits ~2.4 s for the wineserver and wine's services that it started,
    which keep the pipes open; with it a run costs ~0.02 s. Stopped (wineserver -k) at the
    end. Does nothing where Windows programs need no wine."""

    def __init__(self):
        self.server = None

    def __enter__(self):
        windows = BY_NAME["x86_64-windows"]
        if this_platform() == windows or not sys.platform.startswith("linux"):
            return self
        command = runner(windows)                 # env ... WINEPREFIX=... wine64
        self.env = dict(os.environ, **dict(a.split("=", 1) for a in command if "=" in a))
        for name in ("DISPLAY", "WAYLAND_DISPLAY"):
            self.env.pop(name, None)
        wine = command[-1]
        server = shutil.which("wineserver") or str(Path(wine).with_name("wineserver"))
        Path(self.env["WINEPREFIX"]).parent.mkdir(parents=True, exist_ok=True)
        quiet = dict(stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                     stderr=subprocess.DEVNULL, env=self.env)
        self.command = server
        self.server = subprocess.Popen([server, "-p", "-f"], start_new_session=True, **quiet)
        subprocess.run([wine, "wineboot", "-i"], timeout=300, **quiet)
        return self

    def __exit__(self, *exc):
        if self.server:
            subprocess.run([self.command, "-k"], env=self.env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
            try:
                self.server.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.server.kill()
                self.server.wait()
        return False


def target_path(platform, path):
    """``path`` (of this machine) as a program of ``platform`` run by runner() sees it:
    under wine, drive Z: is this machine's root (Z:\\work\\...)."""
    platform = platform_named(platform)
    path = Path(path).resolve()
    if platform.windows and os.name != "nt":
        return "Z:" + str(path).replace("/", "\\")
    return str(path)


def file_uri(platform, path):
    """An FMI 2.0 resource URI for ``path`` as ``platform`` sees it: file:///Z:/work/...
    under wine."""
    platform = platform_named(platform)
    if platform.windows and os.name != "nt":
        return "file:///Z:" + Path(path).resolve().as_posix()
    return Path(path).resolve().as_uri()


# -- inspecting ------------------------------------------------------------------------------

def _run(command):
    tool = shutil.which(command[0])
    if not tool:
        raise ToolchainError(f"{command[0]} not found (apt-get install binutils)")
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise ToolchainError(f"{' '.join(command)} failed: {done.stderr.strip()}")
    return done.stdout


def _pe_objdump():
    return "objdump" if shutil.which("objdump") else "x86_64-w64-mingw32-objdump"


def _pe_tables(path):
    text = _run([_pe_objdump(), "-p", str(path)])
    imports = re.findall(r"^\s*DLL Name: (\S+)", text, re.M)
    table = text.split("[Ordinal/Name Pointer] Table", 1)
    exports = re.findall(r"^\s*\[\s*\d+\] (\S+)", table[1], re.M) if len(table) == 2 else []
    return imports, exports


def pe_imported_functions(path):
    """DLL -> the functions a PE binary imports from it."""
    text = _run([_pe_objdump(), "-p", str(path)]).split("The Export Tables", 1)[0]
    found, dll = {}, None
    for line in text.splitlines():
        match = re.match(r"\s*DLL Name: (\S+)", line)
        if match:
            dll = found.setdefault(match.group(1), [])
        elif dll is not None and re.match(r"\s*[0-9a-f]+\s+\d+\s+[A-Za-z_]", line):
            dll.append(line.split()[2])
    return found


def macos_minimum(path):
    """The oldest macOS a Mach-O binary loads on (LC_BUILD_VERSION), e.g. '11.0'."""
    for cmd, body in _macho_load_commands(path)[1]:
        if cmd in (0x32, 0x24):                 # LC_BUILD_VERSION, LC_VERSION_MIN_MACOSX
            version = struct.unpack_from("<I", body, 12 if cmd == 0x32 else 8)[0]
            return f"{version >> 16}.{(version >> 8) & 0xFF}"
    return None


def _macho_load_commands(path):
    """(command, bytes) of a thin 64-bit Mach-O binary, or of the first slice of a fat one."""
    data = Path(path).read_bytes()
    if struct.unpack_from(">I", data)[0] == 0xCAFEBABE:
        offset, size = struct.unpack_from(">II", data, 16)
        data = data[offset:offset + size]
    magic, _, _, _, ncmds = struct.unpack_from("<IiiII", data)
    if magic != 0xFEEDFACF:
        raise ToolchainError(f"{path} is not a 64-bit Mach-O binary")
    at, commands = 32, []
    for _ in range(ncmds):
        cmd, size = struct.unpack_from("<II", data, at)
        commands.append((cmd, data[at:at + size]))
        at += size
    return data, commands


def _macho_imports(path):
    _, commands = _macho_load_commands(path)
    names = []
    for cmd, body in commands:
        if cmd in (0xC, 0x18 | 0x80000000, 0x1F | 0x80000000):  # LOAD_DYLIB, WEAK, REEXPORT
            offset = struct.unpack_from("<I", body, 8)[0]
            names.append(body[offset:].split(b"\0", 1)[0].decode())
    return names


def _uleb(data, at):
    value = shift = 0
    while True:
        byte = data[at]
        at += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, at


def _macho_exports(path):
    """The names in the binary's export trie (what dyld binds; the symbol table also lists
    the linker's own __mh_dylib_header and ___dso_handle)."""
    data, commands = _macho_load_commands(path)
    trie = None
    for cmd, body in commands:
        if cmd in (0x22, 0x80000022):                   # LC_DYLD_INFO(_ONLY)
            offset, size = struct.unpack_from("<II", body, 40)
            trie = data[offset:offset + size] if size else trie
        elif cmd == 0x80000033:                         # LC_DYLD_EXPORTS_TRIE
            offset, size = struct.unpack_from("<II", body, 8)
            trie = data[offset:offset + size]
    names, stack = [], [(0, b"")] if trie else []
    while stack:
        node, prefix = stack.pop()
        terminal, at = _uleb(trie, node)
        if terminal:
            names.append(prefix.decode())
        at += terminal
        for _ in range(trie[at] if at < len(trie) else 0):
            at += 1
            end = trie.index(b"\0", at)
            label, at = trie[at:end], end + 1
            child, at = _uleb(trie, at)
            stack.append((child, prefix + label))
            at -= 1
    return [n[1:] if n.startswith("_") else n for n in names]


def binary_imports(platform, path):
    """The shared libraries a binary needs: NEEDED (ELF), the DLLs of its import table (PE),
    LC_LOAD_DYLIB (Mach-O)."""
    platform = platform_named(platform)
    if platform.windows:
        return _pe_tables(path)[0]
    if platform.darwin:
        return _macho_imports(path)
    return re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", _run(["readelf", "-d", str(path)]))


def binary_exports(platform, path):
    """The functions and data a binary exports, sorted."""
    platform = platform_named(platform)
    if platform.windows:
        return sorted(_pe_tables(path)[1])
    if platform.darwin:
        return sorted(_macho_exports(path))
    text = _run(["nm", "-D", "--defined-only", str(path)])
    return sorted(line.split()[-1] for line in text.splitlines() if line.strip())


def glibc_versions(path):
    """The GLIBC_x.y symbol versions an ELF binary asks for (the newest bounds where it loads)."""
    found = set(re.findall(r"GLIBC_([0-9.]+)", _run(["objdump", "-T", str(path)])))
    return sorted(found, key=lambda v: tuple(map(int, v.split("."))))


def binary_format(path):
    """What the file says it is, to check a build's target: ('ELF', machine) / ('PE', ...)."""
    data = Path(path).read_bytes()[:4096]
    if data[:4] == b"\x7fELF":
        return "ELF", {0x3E: "x86_64", 0xB7: "aarch64"}.get(struct.unpack_from("<H", data, 18)[0])
    if data[:2] == b"MZ":
        pe = struct.unpack_from("<I", data, 0x3C)[0]
        return "PE", {0x8664: "x86_64", 0xAA64: "aarch64"}.get(struct.unpack_from("<H", data, pe + 4)[0])
    magic = struct.unpack_from(">I", data)[0]
    if magic == 0xCAFEBABE:
        return "Mach-O universal", None
    if struct.unpack_from("<I", data)[0] == 0xFEEDFACF:
        return "Mach-O", {0x01000007: "x86_64", 0x0100000C: "aarch64"}.get(
            struct.unpack_from("<I", data, 4)[0])
    return "unknown", None


def run_prefix(platform):
    try:
        return runner(platform)
    except ToolchainError as error:
        missing(str(error))


def cross_plan(plan, platform, version):
    """The Linux plan rewritten for ``platform``: each FMU's binary of that platform, its
    resource location, as a program of the platform sees them."""
    p = BY_NAME[platform]
    lines = []
    for line in plan.read_text().splitlines():
        words = line.split(" ")
        if words[0] in ("fmu", "fmu3"):
            binary, identifier = words[2], words[3]
            folder = p.fmi2_folder if words[0] == "fmu" else p.fmi3_folder
            extracted = binary.split("/binaries/")[0]
            words[2] = target_path(platform, f"{extracted}/binaries/{folder}/{identifier}"
                                             f"{p.extension}")
            if words[0] == "fmu":
                words[5] = file_uri(platform, f"{extracted}/resources")
            else:
                words[5] = target_path(platform, f"{extracted}/resources") + \
                    ("\\" if p.windows else "/")
        lines.append(" ".join(words))
    out = plan.with_name(f"plan-{platform}.txt")
    out.write_text("\n".join(lines) + "\n")
    return out
