"""tune --identify's estimate of the nominal gains (tuning/identify.py, docs/tuning.md):
flown through our plant (its true gains known: a1_e 0.09438, a1_p 0.53452, b_t 0.09075),
through our plant with its motor gains and damping 2x off, and through a plant of another
make (tests/fmus/lagged_plant.py: other coefficients, motor lags, coarser encoders). The
requirement is 10 %; each test holds the estimator to what it measures (under 1 % on our
plant, about 2 % on the lagged one), so that a regression shows long before 10 %."""
from pathlib import Path

import pytest
from pythonfmu import FmuBuilder

from heli_cosim.errors import HeliCosimError
from heli_cosim.helicopter.runner import our_fmus, run
from heli_cosim.helicopter.spec import FlightSpec
from heli_cosim.tuning.identify import Identification, identify

FMUS = Path(__file__).parents[1] / "fmus"
TRUE = {"a1_e": 0.09438, "a1_p": 0.53452, "b_t": 0.09075}
DAMPING_2X = {"plant.a2_e": -0.1, "plant.a2_p": -0.046, "plant.a2_t": -0.012}


def errors(found, true):
    """The relative errors of an Identification's gains against (a1_e, a1_p, b_t)."""
    return {"e": found.b_e_nom / true["a1_e"] - 1, "p": found.b_p_nom / true["a1_p"] - 1,
            "t": found.b_t_nom / true["b_t"] - 1}


def identified(**spec):
    told = []
    found = identify(FlightSpec(native=True, **spec), warn=told.append)
    return found, told


def test_our_plant_gives_its_true_gains_within_one_percent():
    found, told = identified()
    assert isinstance(found, Identification) and told == []
    assert all(abs(e) < 0.01 for e in errors(found, TRUE).values()), errors(found, TRUE)
    assert all(r2 > 0.99 for r2 in found.r2.values()), found.r2
    assert found.mission == "square" and found.stop_time == 60.0
    assert "square mission for 60 s" in found.experiment()


@pytest.mark.parametrize("factors", [(2.0, 0.5, 2.0), (0.5, 2.0, 0.5)],
                         ids=["e2x-p0.5x-t2x", "e0.5x-p2x-t0.5x"])
def test_a_plant_2x_off_gives_its_set_gains_within_one_percent(factors):
    true = {name: f * TRUE[name] for name, f in zip(TRUE, factors)}
    found, told = identified(parameters={**{f"plant.{n}": v for n, v in true.items()},
                                         **DAMPING_2X})
    assert told == []
    assert all(abs(e) < 0.01 for e in errors(found, true).values()), errors(found, true)


def test_a_plant_of_another_make_gives_its_gains_within_three_percent(tmp_path):
    plant = FmuBuilder.build_FMU(FMUS / "lagged_plant.py", dest=tmp_path)
    found, told = identified(replace={"plant": str(plant)})
    true = {"a1_e": 0.12, "a1_p": 0.42, "b_t": 0.07}         # (lagged_plant.PARAMETERS)
    assert told == []
    assert all(abs(e) < 0.03 for e in errors(found, true).values()), errors(found, true)


def test_the_gains_are_the_controllers_values_and_fly():
    found = Identification(0.1, 0.5, 0.09, {}, {})
    assert found.parameters() == {"attitude_ctrl": {"b_e_nom": 0.1, "b_p_nom": 0.5},
                                  "position_ctrl": {"b_t_nom": 0.09}}
    values = {f"{c}.{v}": x for c, named in found.parameters().items() for v, x in named.items()}
    done = run(FlightSpec(mission="hover", stop_time=1.0, native=True, parameters=values))
    assert done.result.completed


def test_a_plant_without_the_connectors_is_refused_by_name():
    with pytest.raises(HeliCosimError, match=r"plant: .* no output 'travel'"):
        identify(FlightSpec(native=True, replace={"plant": our_fmus(True)["reference"]}))


def test_an_experiment_that_ends_early_is_refused_saying_when(tmp_path):
    plant = FmuBuilder.build_FMU(FMUS / "failing_plant.py", dest=tmp_path)   # (ends at 1 s)
    with pytest.raises(HeliCosimError, match=r"experiment ended at t = 1 s of 60 s"):
        identify(FlightSpec(native=True, replace={"plant": str(plant)}))
