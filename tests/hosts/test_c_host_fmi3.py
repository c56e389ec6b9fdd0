"""FMI 3.0 FMUs in the plain C host (tests/harness/host.c), alone and mixed with FMI 2.0
ones, as a tool loads them: our Python FMI 3.0 builds (their launcher loads libpython into
a host that has none) and the native FMI 3.0 blocks (no Python in the process at all)."""
import numpy as np
import pytest

from heli_cosim.blocks.python_fmus import ensure_built
from heli_cosim.blocks.native import ensure_native
from heli_cosim.helicopter.runner import make_system

from support.chost import build_host, clean_environment, run_host, write_plan
from support.host_cases import ALL_OUTPUTS, fmpy_run, square_system

STOP = 60.0


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    return build_host(tmp_path_factory.mktemp("host3"))


@pytest.fixture(scope="module")
def fmi2_square():
    return fmpy_run(make_system("square"), STOP)


@pytest.mark.parametrize("kind", ["python FMI 3.0", "native FMI 3.0", "mixed"])
def test_fmi3_fmus_fly_the_mission_in_the_c_host(host, fmi2_square, tmp_path, kind):
    python3, native3 = ensure_built(fmi_version=3), ensure_native(fmi_version=3)
    paths = {"python FMI 3.0": python3, "native FMI 3.0": native3,
             "mixed": {"plant": native3["plant"], "attitude_ctrl": python3["attitude_ctrl"],
                       **{b: p for b, p in ensure_built().items()
                          if b in ("position_ctrl", "reference")}}}[kind]
    plan = write_plan(square_system(paths), tmp_path, STOP, record=ALL_OUTPUTS)
    done, timing, data = run_host(host, plan, tmp_path / "out.csv", env=clean_environment())
    assert done.returncode == 0, done.stderr
    assert len(data) == int(STOP / 0.01) + 1
    for column in ALL_OUTPUTS:
        assert np.array_equal(data[column], fmi2_square[column]), column
    python_inside = kind != "native FMI 3.0"
    assert timing["libpython_mapped"] == int(python_inside)
    print(kind, "C host loop [s]:", timing["loop_s"], "per call [us]:",
          {k: v for k, v in timing.items() if isinstance(v, dict)})


def test_fmi3_error_in_the_c_host_is_named_and_not_fatal(host, tmp_path):
    """A parameter out of range in our Python FMI 3.0 attitude controller: the host hears
    fmi3Error (status 3, not fmi3Fatal) with the message naming the parameter, in the
    exception's words, and exits 1 after freeing every instance."""
    system = square_system(ensure_built(fmi_version=3))
    system.set_parameter("attitude_ctrl", "f_e", -1.0)
    plan = write_plan(system, tmp_path, 1.0, record=["plant.elevation"])
    done, _, _ = run_host(host, plan, tmp_path / "out.csv", env=clean_environment())
    assert done.returncode == 1
    assert "(status 3): attitude_ctrl (AttitudeController): parameter 'f_e' = -1.0 is " \
           "invalid: must be > 0" in done.stderr
    assert "exit initialisation mode failed with status 3" in done.stderr
    assert "Fatal py exception" not in done.stderr and "PyObject_" not in done.stderr
