"""Our helicopter plant as model exchange, solved together with model-exchange FMUs of
our own, flown on the square mission against the co-simulation run.

The second model-exchange FMU is the mission's reference itself: the square wave through
1/(3 s + 1)^2 made of three LinearExchange FMUs (the wave, whose edges are time events,
and the filter's two lags; tests/support/exchange_fmus.py), in place of the reference block, so
that the system is the same one and any difference is the integration's: one CVODE over
the plant's six states and the reference's three, the wave-to-filter connections solved
at every right-hand side, the plant's voltages (from the co-simulated controllers) held
over each 10 ms step. The co-simulation run: the plant's RK4 and the reference's exact
discretisation. The plant native and Python, FMI 2.0 and 3.0. Measured over 60 s
(docs/model-exchange.md has the 200 s figures): the reference within 6e-6 rad of the
exact one (CVODE's relative tolerance of 1e-6), the plant's true angles within 2.0e-4
(elevation), 1.6e-2 (pitch, in its fast transients) and 2.7e-4 rad (travel), the
encoders a count apart at most.
"""
import json
import math

import pytest

from heli_cosim.cli.main import main

from support.exchange_fmus import ME_GROUP, deviations, me_square_archive, read_results

STOP = "60"                   # past the square wave's first edge, at 50 s
COUNT_ELEVATION = 2 * math.pi / 4096           # the encoders' counts (SPEC §6)
COUNT_TRAVEL = 2 * math.pi / 8192
# what the test holds the model-exchange run to (the figures above, with room)
BOUNDS = {"plant.elevation_true": 1e-3, "plant.pitch_true": 5e-2, "plant.travel_true": 1e-3,
          "plant.elevation": 1.01 * COUNT_ELEVATION, "plant.travel": 1.01 * COUNT_TRAVEL,
          "reference.elevation_ref": 1e-4, "reference.elevation_ref_dot": 1e-4}


@pytest.fixture(scope="module", params=[(2, True), (3, True), (2, False), (3, False)],
                ids=["native-fmi2", "native-fmi3", "python-fmi2", "python-fmi3"])
def flown(request, tmp_path_factory):
    """(folder, the archive, the options of our FMUs' co-simulation run): our native or
    Python FMUs of that FMI version, the LinearExchange members FMI 2.0 (a group may mix
    the two)."""
    version, native = request.param
    folder = tmp_path_factory.mktemp(f"me_square_{'native' if native else 'python'}"
                                     f"_fmi{version}")
    options = ["--fmi-version", str(version)] + (["--native"] if native else [])
    return folder, me_square_archive(folder, version, native), options


def test_the_plant_solved_together_flies_the_square_mission_as_co_simulation_does(flown,
                                                                                 capsys):
    folder, archive, ours = flown
    assert main(["run", "--system", str(archive), "--solve-together", ME_GROUP,
                 "--stop-time", STOP, "--out", str(folder / "me")]) == 0
    terminal = capsys.readouterr().out
    said = [line for line in terminal.splitlines() if "solved together" in line]
    assert len(said) == 1 and said[0].startswith(
        "square, filter1, filter2, plant: solved together, integrated by CVODE"), terminal
    how = json.loads((folder / "me" / "summary.json").read_text())["model_exchange"]
    assert how["plant"]["solved_together"] == ["square", "filter1", "filter2", "plant"]
    assert how["plant"]["continuous_states"] == 9 and how["plant"]["connections_solved"] == 2
    assert how["plant"]["events"]["time"] == 1                  # (the edge at 50 s)
    assert main(["run", "--mission", "square", *ours, "--stop-time", STOP,
                 "--out", str(folder / "cs")]) == 0
    me, cs = read_results(folder / "me" / "results.csv"), read_results(folder / "cs" /
                                                                       "results.csv")
    assert list(me["time"]) == list(cs["time"])
    off = deviations(me, cs)
    assert all(off[c] < bound for c, bound in BOUNDS.items()), off
    assert off["plant.pitch_true"] > 0                          # (not the same run twice)


def test_a_member_that_runs_co_simulation_is_refused_in_one_line(flown, capsys):
    """The plant asked to run co-simulation (--implementation) in the group: one line
    naming it, exit 2, nothing run."""
    folder, archive, _ = flown
    assert main(["run", "--system", str(archive), "--solve-together", ME_GROUP,
                 "--implementation", "plant=CoSimulation", "--stop-time", "1",
                 "--out", str(folder / "refused")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plant" in err[0] and "model exchange" in err[0], err
