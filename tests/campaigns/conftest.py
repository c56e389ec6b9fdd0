"""The campaigns' shared fixture: our blocks with a plant that crashes, exits or hangs
when told to (tests/fmus/misbehaving_plant.py), for the isolation tests, local and on an
external cluster."""
from pathlib import Path

import pytest
from pythonfmu import FmuBuilder

from heli_cosim.blocks import python_fmus as build


@pytest.fixture(scope="module")
def misbehaving(tmp_path_factory):
    built = FmuBuilder.build_FMU(Path(__file__).parents[1] / "fmus" / "misbehaving_plant.py",
                                 dest=tmp_path_factory.mktemp("misbehaving"))
    return dict(build.ensure_built(), plant=Path(built))
