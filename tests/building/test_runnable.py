"""The building step before a run (heli_cosim.building.runnable): the system describes,
``prepare`` makes each component's FMU runnable once and hands the system its answers,
which ``System.route`` gives; asked before, the system says it was not prepared."""
import pytest

from heli_cosim.blocks.native import ensure_native
from heli_cosim.building import runnable
from heli_cosim.building.runnable import Runnable, prepare
from heli_cosim.system.system import System


@pytest.fixture
def plant():
    return ensure_native(["plant"])["plant"]


def test_the_system_answers_only_what_the_building_step_prepared(plant):
    system = System({"plant": plant}, [])
    with pytest.raises(RuntimeError, match=r"plant: not prepared to run; "
                                           r"building\.runnable\.prepare"):
        system.route("plant")
    system.check()
    assert prepare(system) == {"plant": Runnable(plant, None)}    # its own binary, here
    assert system.route("plant") == (plant, None)


def test_each_fmu_is_prepared_once_per_file_isolation_and_interface(plant, monkeypatch):
    """A campaign's runs of one system prepare nothing again; asking another isolation
    prepares the component anew (the answer the system had no longer describes it)."""
    asked = []

    def counted(component, path, md, interface, isolated):
        asked.append((component, isolated))
        return Runnable(path, f"isolated {isolated}")
    monkeypatch.setattr(runnable, "runnable", counted)
    system = System({"plant": plant}, [])
    for _ in range(3):
        prepare(system)
    assert asked == [("plant", False)]
    system.isolated = {"plant"}
    assert system.prepared("plant") is None
    assert prepare(system)["plant"] == (plant, "isolated True")
    assert asked == [("plant", False), ("plant", True)]
