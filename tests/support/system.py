"""Tests that need a system package (Debian's libtbb12 for Ecos, valgrind, wine, qemu-user,
...): where it is missing they skip and name the package; where the environment sets
HELI_COSIM_REQUIRE_SYSTEM=1 (.ci/run does, after installing them) a missing package is a
failure, so that CI proves those tests ran."""
import os
import shutil

import pytest

REQUIRE = "HELI_COSIM_REQUIRE_SYSTEM"


def required():
    return os.environ.get(REQUIRE, "") not in ("", "0")


def missing(reason):
    """Skip with ``reason`` (which names the package to install), or fail under CI."""
    if required():
        pytest.fail(f"{reason} ({REQUIRE} is set: the package must be installed)")
    pytest.skip(reason)


def need_program(name, package=None):
    """The path of program ``name`` on the PATH, or missing() naming its Debian package."""
    path = shutil.which(name)
    if path is None:
        missing(f"{name} is not installed (Debian: apt-get install {package or name})")
    return path


def mounted_tmpfs(path, size):
    """A tmpfs of ``size`` (e.g. "2m") mounted on ``path`` (a full disk made for real);
    missing() where it cannot be (not root, or a container without CAP_SYS_ADMIN).
    Returns the unmount function (lazy, so a process still in it does not stop it)."""
    import subprocess
    path.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0:
        missing("mounting a tmpfs for the full-disk tests needs root (run them as root)")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        missing(f"mount -t tmpfs refused ({done.stderr.strip()}): the full-disk tests need "
                f"CAP_SYS_ADMIN (a privileged container)")
    return lambda: subprocess.run(["umount", "-l", str(path)], capture_output=True)
