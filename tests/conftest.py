"""Shared fixture: the four FMUs, built once per test session from the sources.

The tests are grouped as the package is (tests/<layer>/test_*.py); the modules they share
(helpers, foreign FMUs, C hosts, ...) lie in tests/ itself. Both are put on the import
path here, so a test imports a shared module, or another group's test module, by name."""
import sys
from pathlib import Path

import pytest

_TESTS = Path(__file__).parent
for _folder in [_TESTS] + sorted(p for p in _TESTS.iterdir()
                                 if p.is_dir() and p.glob("test_*.py") and
                                 any(p.glob("test_*.py"))):
    if str(_folder) not in sys.path:
        sys.path.insert(0, str(_folder))

from heli_cosim.blocks.python_fmus import build_all


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    return build_all(tmp_path_factory.mktemp("fmus"))


@pytest.fixture(scope="session", autouse=True)
def fmu_cache(tmp_path_factory):
    """The CLI's FMU cache, kept out of the user's home during the tests."""
    path = tmp_path_factory.mktemp("cache")
    patch = pytest.MonkeyPatch()
    patch.setenv("HELI_COSIM_CACHE", str(path))
    yield path
    patch.undo()


@pytest.fixture(scope="session")
def fmi2_run(tmp_path_factory):
    """The all-FMI-2.0 square mission's results (fmi3_fmus.STOP), to compare FMI 3.0
    replacements with."""
    from fmi3_fmus import run_fmi2_square
    return run_fmi2_square(tmp_path_factory.mktemp("fmi2_run"))


@pytest.fixture(scope="session")
def native_fmus(fmus, tmp_path_factory):
    """The four native C FMUs, built once per test session from the same descriptions."""
    from heli_cosim.blocks.native import build_all_native
    return build_all_native(tmp_path_factory.mktemp("native"), fmus)
