"""--coupling ordered | jacobi: the master's two ways of passing values (master.master);
the Ecos comparison that pins jacobi down to the digit is in test_engines."""
import pytest

import heli_cosim
from heli_cosim.master.master import Master
from heli_cosim.helicopter.runner import make_system


def test_an_unknown_coupling_is_refused_by_name():
    with pytest.raises(ValueError, match="coupling .gauss.*ordered, jacobi, jacobi-ns"):
        Master(make_system("hover"), 0.01, coupling="gauss")
    with pytest.raises(heli_cosim.HeliCosimError, match="coupling 'gauss'"):
        heli_cosim.simulate("hover", stop_time=1, coupling="gauss")


def test_jacobi_delays_each_feedthrough_connection_by_one_step():
    """Ordered: the plant gets this point's voltages; jacobi: the voltages computed from
    the previous point's measurements. The reference has no inputs, so its outputs are
    the same in both (to the last bits: jacobi's points are sums, t + h, as Ecos's); the
    loop's figures differ (Ecos's 0.164° / 2.369° peaks)."""
    runs = {c: heli_cosim.simulate("square", stop_time=60, native=True, coupling=c)
            for c in ("ordered", "jacobi")}
    ordered, jacobi = runs["ordered"], runs["jacobi"]
    assert jacobi["reference.elevation_ref"] == pytest.approx(ordered["reference.elevation_ref"],
                                                              abs=1e-12)
    assert jacobi.time == pytest.approx(ordered.time, abs=1e-9)
    assert (ordered["plant.elevation_true"] != jacobi["plant.elevation_true"]).any()
    assert jacobi.summary["coupling"] == "jacobi"
    assert jacobi.summary["errors_deg"]["elevation"]["peak"] == pytest.approx(0.1638, abs=5e-4)
    assert ordered.summary["errors_deg"]["elevation"]["peak"] == pytest.approx(0.1570, abs=5e-4)
    assert jacobi.summary["tracking"]["verdict"] == "ok"


def test_campaigns_fly_the_coupling_asked_for():
    tables = {c: heli_cosim.montecarlo(runs=2, seed=5, workers=1, stop_time=30, native=True,
                                       coupling=c).table for c in ("ordered", "jacobi")}
    assert (tables["ordered"]["elevation_peak_deg"]
            != tables["jacobi"]["elevation_peak_deg"]).all()


@pytest.mark.parametrize("coupling", ["ordered", "jacobi", "jacobi-ns"])
def test_an_fmu_that_refuses_steps_past_its_stop_time_runs_under_every_coupling(coupling):
    """OpenModelica's co-simulation FMUs refuse a doStep that ends past the stop time they
    were given. jacobi's clock sums the steps (as Ecos's does): 100 steps of 10 ms end a
    bit past 1 s, so its last step is cut to end on it (it failed at 0.99 s)."""
    from support.foreign import fmus
    from heli_cosim.system.system import Connection, System
    om = fmus("openmodelica")
    system = System({"s1": om["MassSpringSubSystem1"], "s2": om["MassSpringSubSystem2"]},
                    [Connection("s1", "x1", "s2", "x1"), Connection("s2", "x2", "s1", "x2")])
    result = Master(system, 0.01, coupling=coupling).run(1.0, [])
    assert result.completed, result.error
