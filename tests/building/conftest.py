"""The building tests' shared fixture: one wine session (a prefix of its own, its server
kept running) for the tests that run Windows binaries."""
import pytest

from support.cross import wine_session


@pytest.fixture(scope="module")
def wine():
    with wine_session() as session:
        yield session
