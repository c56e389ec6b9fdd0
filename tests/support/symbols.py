"""What a binary built from our FMUs' sources may need of its system (nm's undefined
symbols against libm's and the start-up files'): for the tests of the source FMUs, FMI 2.0
and 3.0."""
import subprocess

# What a binary built from our sources may import: libm's functions and what the
# compiler's start-up files reference (weak symbols: C++ transactional memory, gprof,
# atexit of a shared object). No printf, malloc, memcpy, strlen, ... .
MATH = {"sin", "cos", "exp", "expm1", "floor", "ceil", "fmod", "log10"}
RUNTIME = {"_ITM_deregisterTMCloneTable", "_ITM_registerTMCloneTable", "__cxa_finalize",
           "__gmon_start__"}


def undefined_symbols(binary):
    done = subprocess.run(["nm", "-u", "-D", str(binary)], capture_output=True, text=True,
                          check=True)
    return {line.split()[-1].split("@")[0] for line in done.stdout.splitlines() if line}
