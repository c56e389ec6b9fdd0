"""Shared fixture: the four FMUs, built once per test session from the sources."""
import pytest

from heli_cosim.build import build_all


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    return build_all(tmp_path_factory.mktemp("fmus"))
