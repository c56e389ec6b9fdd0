"""The C test host (tests/harness/host.c): compiled with the system C compiler, fed a plan
written from one of our Systems, run as a separate process with no Python in it apart from
what the environment preloads."""
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import fmpy
import numpy as np

from heli_cosim.fmi.component import Component
from heli_cosim.master.master import propagation_plan
from heli_cosim.fmi.standards import standard
from heli_cosim.building.toolchain import compiler, fmi_headers

HOST_SOURCE = Path(__file__).parents[1] / "harness" / "host.c"


def build_program(source, out_dir, libraries=("dl",)):
    """A test host from tests/harness, compiled into out_dir; the executable's path."""
    exe = Path(out_dir) / Path(source).stem
    subprocess.run([compiler(), "-std=c99", "-O2", "-Wall", f"-I{fmi_headers()}",
                    str(source), "-o", str(exe), *(f"-l{lib}" for lib in libraries)],
                   check=True)
    return exe


def build_host(out_dir):
    return build_program(HOST_SOURCE, out_dir)


def libpython():
    """This interpreter's shared libpython (what a C host must preload for pythonfmu)."""
    path = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    return path if path.is_file() else None


def python_environment():
    """What a plain C host needs to run a pythonfmu 0.7 binary: libpython preloaded, and
    PYTHONHOME at the Python it belongs to."""
    env = dict(os.environ, PYTHONHOME=sys.base_prefix)
    env["LD_PRELOAD"] = str(libpython())
    return env


def clean_environment():
    """No Python at all in the host's environment: no preload, no PYTHONHOME/PATH."""
    env = dict(os.environ)
    for key in ("LD_PRELOAD", "PYTHONHOME", "PYTHONPATH", "HELI_COSIM_LIBPYTHON"):
        env.pop(key, None)
    return env


def write_plan(system, out_dir, stop_time, step=0.01, record=()):
    """Extract the system's FMUs into out_dir and write the host's plan file.
    ``record`` lists "component.variable" columns."""
    out_dir = Path(out_dir)
    comps = {name: Component(name, path, system.description(name))
             for name, path in system.components.items()}
    plan, feedthrough = propagation_plan(comps, system.connections)
    if any(is_loop for _, is_loop in plan):
        raise ValueError("the C host does not iterate algebraic loops")
    lines = [f"step {step!r}", f"stop {stop_time!r}"]
    for name, c in comps.items():
        folder = out_dir / name
        binary, identifier, token, resources = extracted(c.path, c.md, folder)
        directive = "fmu3" if c.md.fmiVersion.startswith("3") else "fmu"
        lines.append(f"{directive} {name} {binary} {identifier} {token} {resources}")
        for variable, value in system.parameters.get(name, {}).items():
            var = c.variable(variable)
            kind = {"Real": "real", "Integer": "integer", "Boolean": "boolean", "Float64": "real",
                    "Int32": "integer"}[var.type]
            text = repr(float(value)) if kind == "real" else str(int(value))
            lines.append(f"{kind} {name} {var.valueReference} {text}")
    for conn in system.connections:
        src, dst = comps[conn.source], comps[conn.target]
        lines.append(f"connect {conn.source} {src.variable(conn.output).valueReference} "
                     f"{conn.target} {dst.variable(conn.input).valueReference}")
    for group, _ in plan:
        lines.append(f"order {group[0]} {int(feedthrough[group[0]])}")
    for column in record:
        name, variable = column.split(".", 1)
        lines.append(f"record {name} {comps[name].variable(variable).valueReference} {column}")
    path = out_dir / "plan.txt"
    path.write_text("\n".join(lines) + "\n")
    return path


def run_host(exe, plan, out_csv, env=None, timeout=600):
    """Run the host; returns (completed process, timing dict, results or None)."""
    done = subprocess.run([str(exe), str(plan), str(out_csv)], capture_output=True, text=True,
                          env=env, timeout=timeout)
    timing = {}
    for line in done.stdout.splitlines():
        parts = line.split()
        if parts[0] == "fmu":
            timing[parts[1]] = {"doStep_us": float(parts[3]), "getset_us": float(parts[5])}
        elif len(parts) == 2:
            timing[parts[0]] = float(parts[1])
    data = None
    if Path(out_csv).is_file() and Path(out_csv).stat().st_size:
        data = np.genfromtxt(out_csv, delimiter=",", names=True, deletechars="")
    return done, timing, data


ERRORS_SOURCE = Path(__file__).parents[1] / "harness" / "native_errors.c"


def build_errors_host(out_dir):
    """tests/harness/native_errors.c: bad input to one native FMU from a C host."""
    return build_program(ERRORS_SOURCE, out_dir, ("dl", "m"))


ME_SOURCE = Path(__file__).parents[1] / "harness" / "me_host.c"


def build_me_host(out_dir):
    """tests/harness/me_host.c: an FMI 2.0 FMU imported as model exchange, integrated by
    the host (RK4 at a fixed step, events at the steps' ends)."""
    return build_program(ME_SOURCE, out_dir, ("dl", "m"))


THREADS_SOURCE = Path(__file__).parents[1] / "harness" / "threads.c"


def build_threads_host(out_dir):
    """tests/harness/threads.c: the engines' threading patterns on a set of FMUs."""
    return build_program(THREADS_SOURCE, out_dir, ("dl", "pthread"))


def extracted(fmu, md, folder):
    """Extract an FMU into folder: (binary, model identifier, GUID or instantiation token,
    resource location: a file URI for FMI 2.0, a path for FMI 3.0)."""
    fmpy.extract(str(fmu), str(folder))
    resources = Path(folder) / "resources"
    location = f"{resources}/" if md.fmiVersion.startswith("3") else resources.as_uri()
    return (Path(folder) / standard(md).binary(md), md.coSimulation.modelIdentifier, md.guid,
            location)


def fmu_argument(fmu, folder):
    """Extract an FMU into folder; the threads host's BINARY,IDENTIFIER,GUID,URI."""
    return ",".join(map(str, extracted(fmu, fmpy.read_model_description(str(fmu)), folder)))


def ecos_binary(folder):
    """Ecos's command-line binary from the ecospy package, executable (the wheel's copy may
    have lost its execute bit: then a copy in folder), or (None, why it cannot run)."""
    import os
    import shutil
    import stat
    try:
        import ecospy
    except ImportError:
        return None, "ecospy is not installed (pip install ecospy)"
    except OSError as error:          # ecospy loads its library, which needs libtbb, on import
        return None, (f"ecospy cannot load its library ({error}; Debian: apt-get install "
                      "libtbb12)")
    binary = Path(ecospy.__file__).parent / "binaries" / "ecos"
    if not binary.is_file():
        return None, f"ecospy has no Linux binary at {binary}"
    missing = [line.split()[0] for line in subprocess.run(
        ["ldd", str(binary)], capture_output=True, text=True).stdout.splitlines()
        if "not found" in line]
    if missing:
        return None, (f"Ecos's binary needs {', '.join(missing)} (Debian: apt-get install "
                      "libtbb12)")
    if not os.access(binary, os.X_OK):
        copy = Path(folder) / "ecos"
        shutil.copy(binary, copy)
        copy.chmod(copy.stat().st_mode | stat.S_IXUSR)
        binary = copy
    return binary, ""


def libcosim_process(archive, out_csv, stop, step, timeout=600):
    """libcosim (libcosimpy) run on the archive by tests/support/run_libcosim.py in a process of its
    own (a crash fails the test, not pytest), every Real output to out_csv; the completed
    process. Skips where libcosimpy cannot run here (missing(): a failure in CI)."""
    import importlib.util
    import platform
    import pytest
    from .system import missing
    if platform.system() != "Linux" or platform.machine() != "x86_64":
        pytest.skip("libcosimpy's wheel is for x86_64 Linux only")
    if importlib.util.find_spec("libcosimpy") is None:
        missing("libcosimpy is not installed (pip install '.[test]' installs it)")
    Path(out_csv).parent.mkdir(parents=True, exist_ok=True)
    done = subprocess.run([sys.executable, str(Path(__file__).parent / "run_libcosim.py"),
                           str(archive), str(out_csv), repr(float(stop)), repr(float(step))],
                          capture_output=True, text=True, timeout=timeout)
    if "libatomic.so" in done.stderr:
        missing("libcosimpy's libcosimc needs libatomic1 (Debian: apt-get install libatomic1)")
    return done
