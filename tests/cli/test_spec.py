"""The run spec: one value for a run, its file (run --spec, rerun, montecarlo --spec),
summary.json recording it, its keys checked and documented, and the ticks a run would
not carry out refused."""
import hashlib
import json
import pickle
import re
from pathlib import Path

import pytest

import heli_cosim
from heli_cosim.cli.main import main
from heli_cosim.helicopter.spec import FlightSpec
from heli_cosim.running.spec import RunSpec, keys_table

MAIN_JOB_MD5 = "52cb293eb022f8c30a4a6d132a36ffc6"
USAGE = Path(__file__).resolve().parents[2] / "docs" / "usage.md"


def cli(capsys, *args):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def md5(path):
    return hashlib.md5(Path(path).read_bytes()).hexdigest()


def test_a_spec_round_trips_through_json_toml_and_pickle():
    spec = FlightSpec.of(mission="hover", stop_time=2.5, parameters={"plant.a1_e": 1.2},
                         ticks={"clocks.inClock2": [0, 1.5]}, isolate="plant,reference",
                         solve_together=["a,b"], record="plant.*", rcita=False)
    assert spec.ticks == {"clocks": {"inClock2": (0.0, 1.5)}}
    assert spec.isolate == ("plant", "reference") and spec.solve_together == (("a", "b"),)
    assert FlightSpec.of(json.loads(json.dumps(spec.as_dict()))) == spec
    assert pickle.loads(pickle.dumps(spec)) == spec
    with pytest.raises(TypeError):
        spec.parameters["plant.a1_e"] = 2.0          # immutable, its tables too
    assert spec.but(stop_time=3.0).stop_time == 3.0 and spec.stop_time == 2.5


@pytest.mark.parametrize("keys, message", [
    ({"coupleing": "jacobi"}, r"unknown key 'coupleing' \(did you mean coupling\?\)"),
    ({"stop_time": "long"}, r"stop_time: expected a number > 0 or none, got 'long'"),
    ({"stop_time": -1}, r"stop_time must be positive, got -1"),
    ({"coupling": "gauss"}, r"coupling: 'gauss' is not one of ordered, jacobi, jacobi-ns"),
    ({"record_every": 0}, r"record_every must be >= 1, got 0"),
    ({"ticks": {"plant": 5}}, r"ticks plant: expected \{CLOCK: \[T, ...\]\}"),
])
def test_a_spec_file_with_a_bad_key_is_one_line_naming_it_exit_2(tmp_path, capsys, keys,
                                                                 message):
    path = tmp_path / "flight.json"
    path.write_text(json.dumps(keys))
    code, out, err = cli(capsys, "run", "--spec", path, "--out", tmp_path / "out")
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert re.search(re.escape(str(path)) + ": " + message, err), err
    with pytest.raises(heli_cosim.HeliCosimError, match=message):
        heli_cosim.simulate(spec=path)


def test_the_main_job_rerun_and_run_from_its_summary_give_the_same_results(tmp_path, capsys):
    out = tmp_path / "main"
    assert cli(capsys, "run", "--mission", "square", "--out", out)[0] == 0
    assert md5(out / "results.csv") == MAIN_JOB_MD5
    recorded = json.loads((out / "summary.json").read_text())["spec"]
    assert recorded["mission"] == "square" and recorded["output_dir"] == str(out)
    assert cli(capsys, "rerun", out, "--out", tmp_path / "again")[0] == 0
    assert md5(tmp_path / "again" / "results.csv") == MAIN_JOB_MD5
    assert cli(capsys, "run", "--spec", out / "summary.json", "--out", tmp_path / "spec")[0] == 0
    assert md5(tmp_path / "spec" / "results.csv") == MAIN_JOB_MD5


def test_options_beside_a_spec_file_override_its_keys(tmp_path, capsys):
    path = tmp_path / "flight.toml"
    path.write_text('mission = "hover"\nstop_time = 2.0\ncoupling = "jacobi"\n'
                    f'output_dir = "{tmp_path / "from_file"}"\n'
                    'parameters = { "plant.a1_e" = 1.1 }\n')
    assert cli(capsys, "run", "--spec", path, "--stop-time", "1", "--coupling", "ordered",
               "--set", "plant.a1_e=1.2")[0] == 0
    spec = json.loads((tmp_path / "from_file" / "summary.json").read_text())["spec"]
    assert (spec["mission"], spec["stop_time"], spec["coupling"]) == ("hover", 1.0, "ordered")
    assert spec["parameters"] == {"plant.a1_e": "1.2"}
    done = heli_cosim.simulate(spec=path, stop_time=0.5)        # the API's door: the same
    assert done.summary["spec"]["stop_time"] == 0.5 and done.summary["coupling"] == "jacobi"
    assert done.time[-1] == pytest.approx(0.5)


def test_a_campaign_is_a_file_a_colleague_can_run(tmp_path, capsys):
    path = tmp_path / "campaign.toml"
    path.write_text(f'runs = 2\nseed = 4\nworkers = 1\nmission = "hover"\nstop_time = 1.0\n'
                    f'output_dir = "{tmp_path / "campaign"}"\n')
    code, out, err = cli(capsys, "montecarlo", "--spec", path)
    assert code == 0, err
    report = json.loads((tmp_path / "campaign" / "campaign.json").read_text())
    assert (report["runs"], report["seed"], report["mission"]) == (2, 4, "hover")
    path.write_text("runs = 2\nsped = 0.1\n")
    code, out, err = cli(capsys, "montecarlo", "--spec", path, "--out", tmp_path / "x")
    assert code == 2 and "unknown key 'sped' (did you mean spread?)" in err, err


@pytest.mark.parametrize("tick, message", [
    ("plant.sample=0.5", "--tick plant.sample: plant has no clocks"),
    ("plant.travel=0.5", "--tick plant.travel: plant has no clocks"),
    ("plantt.sample=0.5", "--tick plantt.sample: unknown component"),
])
def test_a_tick_nothing_would_carry_out_is_refused_naming_it(tmp_path, capsys, tick, message):
    code, out, err = cli(capsys, "run", "--stop-time", "0.1", "--tick", tick,
                         "--out", tmp_path)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("ticks, message", [
    ({"plant": {"foo": [0.5]}}, "--tick plant.foo: plant has no clocks"),
    ({"plant.foo": [0.5]}, "--tick plant.foo: plant has no clocks"),
    ({"plant": [0.5]}, r"ticks 'plant': a list of times belongs to a clock"),
    ({"plant": {"foo": 0.5}}, r"ticks plant.foo: expected a list of times"),
])
def test_the_apis_ticks_nothing_would_carry_out_raise_naming_them(ticks, message):
    with pytest.raises(heli_cosim.HeliCosimError, match=message):
        heli_cosim.simulate("hover", stop_time=0.1, ticks=ticks)


def test_a_tick_of_a_value_that_is_not_a_clock_is_refused_naming_its_kind():
    from heli_cosim.running.setup import given_ticks
    from heli_cosim.helicopter.runner import make_system
    from heli_cosim.errors import UsageError
    system = make_system("hover", native=True, fmi_version=3, clocked=True)
    clocked = next(n for n in system.components
                   if any(v.type == "Clock" for v in system.description(n).modelVariables))
    with pytest.raises(UsageError, match=rf"--tick {clocked}.travel: {clocked}.travel is a "
                       rf"\w+ input, not a clock; {clocked}'s clocks: sample"):
        given_ticks(system, {clocked: {"travel": (0.5,)}})
    with pytest.raises(UsageError, match=rf"{clocked} has no clock 'tick'; its clocks: sample"):
        given_ticks(system, {clocked: {"tick": (0.5,)}})


def test_the_documented_keys_are_the_specs():
    text = USAGE.read_text()
    documented = text.split("<!-- spec keys: begin -->\n")[1].split("\n<!-- spec keys: end -->")[0]
    assert documented == keys_table(RunSpec, FlightSpec), \
        "docs/usage.md's spec keys differ from the spec: regenerate them (keys_table)"
    assert {f"`{key}`" for key in FlightSpec.keys()} <= set(re.findall(r"`\w+`", documented))
