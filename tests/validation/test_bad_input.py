"""Bad input gives a clear FMI error status whose logged message names the variable: in
the Python FMUs and, with the same words, in the native ones."""
import math

import pytest

from heli_cosim.blocks.python_fmus import BLOCKS
from heli_cosim.fmi.component import ERROR, Component
from heli_cosim.fmi.failures import ComponentError, fmu_message
from support.helpers import open_block


@pytest.fixture(params=["python", "native"])
def either(request, fmus, native_fmus):
    """The Python FMUs, then the native ones: every check here holds for both."""
    return fmus if request.param == "python" else native_fmus

INPUTS = {
    "plant": ["Vf", "Vb"],
    "position_ctrl": ["travel", "travel_ref", "travel_ref_dot"],
    "attitude_ctrl": ["elevation", "pitch", "elevation_ref", "elevation_ref_dot", "pitch_ref",
                      "pitch_ref_dot"],
}


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("block,name", [(b, n) for b, names in INPUTS.items() for n in names])
def test_non_finite_input_is_an_error_naming_it(either, block, name, value):
    with open_block(either, block) as c:
        with pytest.raises(ComponentError) as error:
            c.set(name, value)
    message = str(error.value)
    assert f"input '{name}'" in message and "not finite" in message
    assert c.messages and f"'{name}'" in c.messages[-1][1], "logged through the FMI logger"


BAD_PARAMETERS = [
    ("plant", "substeps", 0), ("plant", "counts_e", -1), ("plant", "counts_t", -8192),
    ("plant", "Vop", 0.0), ("plant", "v_abs_max", -24.0),
    ("plant", "elevation_max", -1.0), ("plant", "pitch_min", 2.0),
    ("plant", "elevation_0", 1.0), ("plant", "a1_e", math.nan),
    ("position_ctrl", "b_t_nom", 0.0), ("position_ctrl", "f_t", -1.0),
    ("position_ctrl", "g_t", 0.0), ("position_ctrl", "tau_prefilter", 0.0),
    ("position_ctrl", "tau_rate", -0.5), ("position_ctrl", "k_t1", -0.1),
    ("attitude_ctrl", "b_e_nom", -0.0858), ("attitude_ctrl", "b_p_nom", 0.0),
    ("attitude_ctrl", "f_e", 0.0), ("attitude_ctrl", "g_p", -5.0),
    ("attitude_ctrl", "tau_rate_e", -0.02), ("attitude_ctrl", "v_max", -20.0),
    ("reference", "mission", 7), ("reference", "tau", 0.0), ("reference", "period", -1.0),
]


@pytest.mark.parametrize("block,name,value", BAD_PARAMETERS)
def test_parameter_out_of_range_is_an_error_at_initialisation(either, block, name, value):
    with pytest.raises(ComponentError) as error:
        with open_block(either, block, **{name: value}):
            pass
    message = str(error.value)
    assert f"'{name}'" in message, message
    assert block in message


def test_parameters_are_fixed_after_initialisation(either):
    with open_block(either, "position_ctrl") as c:
        with pytest.raises(ComponentError, match="'k_t1' is fixed"):
            c.set("k_t1", 1.0)


def test_good_parameters_pass(either):
    with open_block(either, "plant", substeps=4, counts_e=0, elevation_0=0.1) as c:
        assert c.get("elevation") == 0.1


@pytest.mark.parametrize("block", ["plant", "position_ctrl", "attitude_ctrl", "reference"])
def test_an_error_is_fmi2Error_and_leaves_the_instance_usable(either, block):
    """The launcher turns pythonfmu's fmi2Fatal (every instance corrupted) into fmi2Error:
    the failed instance can be reset and run again, and a second instance goes on."""
    import ctypes
    from fmpy.fmi2 import fmi2Error
    bad = {"plant": ("Vop", 0.0), "position_ctrl": ("g_t", 0.0),
           "attitude_ctrl": ("f_e", 0.0), "reference": ("period", -1.0)}[block]
    output = {"plant": "elevation_true", "position_ctrl": "pitch_ref", "attitude_ctrl": "Vf",
              "reference": "travel_ref"}[block]
    with open_block(either, block, name="other") as other, \
            open_block(either, block, name="bystander") as bystander:
        for k in range(50):
            bystander.do_step(k * 0.01, 0.01)
        fmu = other.instance
        dll, c = fmu.dll, fmu.component
        assert dll.fmi2Reset(c) == 0
        vr = (ctypes.c_uint * 1)(other.variable(bad[0]).valueReference)
        kind = other.variable(bad[0]).type
        if kind == "Real":
            assert dll.fmi2SetReal(c, vr, 1, (ctypes.c_double * 1)(bad[1])) == 0
        else:
            assert dll.fmi2SetInteger(c, vr, 1, (ctypes.c_int * 1)(int(bad[1]))) == 0
        assert dll.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
        assert dll.fmi2EnterInitializationMode(c) == 0
        assert dll.fmi2ExitInitializationMode(c) == fmi2Error            # not fmi2Fatal
        assert bad[0] in other.last_message()
        for k in range(50, 100):                      # the bystander goes on undisturbed
            bystander.do_step(k * 0.01, 0.01)
        expected = bystander.get(output)
        # the same instance, reset, runs the good case again to the same value
        assert dll.fmi2Reset(c) == 0
        assert dll.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
        assert dll.fmi2EnterInitializationMode(c) == 0
        assert dll.fmi2ExitInitializationMode(c) == 0
        for k in range(100):
            assert dll.fmi2DoStep(c, ctypes.c_double(k * 0.01), ctypes.c_double(0.01), 1) == 0
        assert other.get(output) == expected


def failure(path, block, act):
    """The status and the FMU's own message (pythonfmu's prefix taken off) of the first
    failing call of ``act(component)`` on a fresh instance named 'bad'."""
    with Component("bad", path) as c:
        c.instantiate()
        with pytest.raises(ComponentError) as error:
            act(c)
        return error.value.status, fmu_message(c.last_message())


def _initialised(c):
    c.start(0.0, None)
    c.exit_initialization()


def _set_after_initialisation(name, value):
    return lambda c: (_initialised(c), c.set(name, value))


def _set_then_initialise(name, value):
    return lambda c: (c.set(name, value), _initialised(c))


CASES = [(block, f"{name}={value!r}", _set_then_initialise(name, value))
         for block, name, value in BAD_PARAMETERS]
CASES += [(block, f"input {name}=nan", _set_after_initialisation(name, math.nan))
          for block, names in INPUTS.items() for name in names[:1]]
CASES += [
    ("plant", "fixed Vop", _set_after_initialisation("Vop", 15.0)),
    ("reference", "fixed mission", _set_after_initialisation("mission", 0)),
    ("position_ctrl", "fixed rcita", _set_after_initialisation("rcita", False)),
    ("attitude_ctrl", "parameter inf", lambda c: c.set("k_e1", math.inf)),
    ("attitude_ctrl", "doStep before initialisation", lambda c: c.do_step(0.0, 0.01)),
    ("reference", "zero step", lambda c: (_initialised(c), c.do_step(0.5, 0.0))),
    ("plant", "negative step", lambda c: (_initialised(c), c.do_step(0.25, -1e-3))),
]


@pytest.mark.parametrize("block,case,act", CASES, ids=[f"{b}: {c}" for b, c, _ in CASES])
def test_native_errors_are_the_python_errors(fmus, native_fmus, block, case, act):
    """The same status (fmi2Error) and the same message, word for word and number for
    number, from the native block as from the Python one."""
    python = failure(fmus[block], block, act)
    native = failure(native_fmus[block], block, act)
    assert native == python
    assert python[0] == ERROR and python[1].startswith(f"bad ({BLOCKS[block]}): ")
    print(native[1])
