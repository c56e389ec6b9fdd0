"""Shared fixtures: the four FMUs, built once per test session from the sources, and what
tests of more than one group use.

The tests are grouped as the package is (tests/<layer>/test_*.py); what they share lies in
the package tests/support (helpers, foreign FMUs, C hosts, ...), imported by name (``from
support import chost``): pyproject.toml's pytest ``pythonpath`` puts tests/ on the import
path, and nothing here adds to it. No test module imports another
(tests/project/test_tests.py)."""
import pytest

from heli_cosim.blocks.python_fmus import build_all

pytest.register_assert_rewrite("support")      # (its asserts explain themselves as a test's)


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
    from support.fmi3_fmus import run_fmi2_square
    return run_fmi2_square(tmp_path_factory.mktemp("fmi2_run"))


@pytest.fixture(scope="session")
def native_fmus(fmus, tmp_path_factory):
    """The four native C FMUs, built once per test session from the same descriptions."""
    from heli_cosim.blocks.native import build_all_native
    return build_all_native(tmp_path_factory.mktemp("native"), fmus)


@pytest.fixture(scope="module")
def failing_plant(tmp_path_factory):
    """Our native plant rebuilt to return fmi2Discard (no end: fmi2Terminated false) from
    t = 0.5 s on (tests/support/ending.py; pythonfmu's Discard says fmi2Terminated, an end)."""
    from support.ending import ending_plant
    from heli_cosim.blocks.native import ensure_native
    return ending_plant("discards", 2, ensure_native(["plant"])["plant"],
                        tmp_path_factory.mktemp("failing"))
