"""Our C parts rebuilt with AddressSanitizer and UndefinedBehaviorSanitizer, for the C test
hosts (test_sanitizers.py): the hosts themselves, the native FMUs' binaries (from the
sources every native FMU ships), and the launchers in front of pythonfmu's binaries.
The sanitized binaries replace the plain ones in an FMU's extracted folder, so the host
loads them as it loads any FMU. Any report is fatal (halt_on_error, and UB is not
recovered from). LeakSanitizer runs at the host's exit where no Python is in the process;
with our Python FMUs it is off: the launcher never finalises the interpreter (by design,
as a Python host ends with it alive), so all that the interpreter holds is unfreed at
exit; their leaks are checked by memcheck instead, attributed to our frames
(test_memcheck.py)."""
import os
import subprocess
from pathlib import Path

from heli_cosim.blocks.native import CFLAGS
from heli_cosim.blocks.python_fmus import LAUNCHER_INCLUDES, launcher_sources
from heli_cosim.building.toolchain import compile_shared, compiler, fmi_headers

from .system import missing

FLAGS = ["-fsanitize=address,undefined", "-fno-sanitize-recover=undefined",
         "-fno-omit-frame-pointer", "-g"]
OPTIONS = {"ASAN_OPTIONS": "halt_on_error=1:detect_leaks=1:exitcode=97",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=98"}
REPORTS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:",
           "SUMMARY: ")


def need_sanitizers(folder):
    """The C compiler, if it builds and runs a program with both sanitizers; missing()
    otherwise (GCC's runtimes: Debian's libasan8 and libubsan1)."""
    cc = compiler()
    if cc is None:
        missing("no C compiler (Debian: apt-get install gcc)")
    probe = Path(folder) / "probe.c"
    probe.write_text("int main(void) { return 0; }\n")
    built = subprocess.run([cc, *FLAGS, str(probe), "-o", str(probe.with_suffix(""))],
                           capture_output=True, text=True)
    if built.returncode != 0 or subprocess.run([str(probe.with_suffix(""))]).returncode:
        missing("the C compiler cannot build with -fsanitize=address,undefined (Debian: "
                f"apt-get install libasan8 libubsan1): {built.stderr.strip()[:300]}")
    return cc


def build_host(source, out_dir, libraries=("dl",)):
    """A tests/harness host compiled with the sanitizers."""
    exe = Path(out_dir) / f"{Path(source).stem}-sanitized"
    subprocess.run([compiler(), "-std=c99", "-O1", "-Wall", *FLAGS, f"-I{fmi_headers()}",
                    str(source), "-o", str(exe), *(f"-l{lib}" for lib in libraries)],
                   check=True)
    return exe


def sanitize_native(binary):
    """Rebuild an extracted native FMU's binary from its sources/ folder, in place."""
    binary = Path(binary)
    sources = binary.parents[2] / "sources"
    compile_shared(sorted(sources.glob("*.c")), binary, [sources], [*CFLAGS, *FLAGS], ["m"])


def sanitize_launcher(binary, fmi_version):
    """Put a sanitized launcher of the standard in place of an extracted Python FMU's
    (pythonfmu's own binary beside it stays as it is: not ours)."""
    compile_shared(launcher_sources(fmi_version), binary, LAUNCHER_INCLUDES, flags=FLAGS,
                   libraries=["dl", "pthread"])


def environment(base, python=False):
    """The sanitizers' options over ``base``; ``python``: without leak detection."""
    env = dict(base, **OPTIONS)
    if python:
        env["ASAN_OPTIONS"] = env["ASAN_OPTIONS"].replace("detect_leaks=1", "detect_leaks=0")
    return env


def reports(text):
    """The sanitizer reports in a process's output (empty: none)."""
    return [line for line in text.splitlines() if any(r in line for r in REPORTS)]
