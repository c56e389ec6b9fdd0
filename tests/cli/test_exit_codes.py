"""Honest exit codes and one-line errors (issue 36, items 7 and 9): bad input is exit 2 and
one line, with the valid choices and the name meant where one is close; a fault of ours is
exit 70, "internal error", its traceback written to a file the line names, never "bad
input"."""
import re
from pathlib import Path

import pytest

from heli_cosim.campaigns import montecarlo as montecarlo_module
from heli_cosim.campaigns.cluster import ClusterLost
from heli_cosim.cli.main import main
from heli_cosim.master.master import Master
from heli_cosim.realtime import isolation


def parse_error(capsys, argv):
    """An argparse error: SystemExit(2) and one line on stderr, no usage."""
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert done.value.code == 2, err
    assert err.count("\n") == 1 and err.startswith("heli-cosim: error: "), err
    assert "usage:" not in err and "Traceback" not in err
    return err


@pytest.mark.parametrize("argv, said", [
    (["run", "--coupling", "jacobbi", "--out", "x"],
     "run: --coupling jacobbi: not one of ordered, jacobi, jacobi-ns; did you mean 'jacobi'?"),
    (["validate", "x.fmu", "--block", "plnt"],
     "--block plnt: not one of plant, position_ctrl, attitude_ctrl, reference; "
     "did you mean 'plant'?"),
    (["rnu"], "'rnu' is not a command; the commands are build, run,"),
    (["rnu"], "did you mean 'run'?"),
    ([], "the following arguments are required: COMMAND; the commands are build, run"),
    (["run", "--cuopling", "jacobi", "--out", "x"],
     "run: unrecognized arguments: --cuopling jacobi; did you mean '--coupling'?"),
    (["export-ssp", "x.ssp", "--out", "y"], "export-ssp: unrecognized arguments: --out y\n"),
    (["build", "--fmi-version", "4"], "build: --fmi-version 4: not one of 2, 3\n"),
    (["run", "--deadline-miss", "abrot", "--out", "x"], "did you mean 'abort'?"),
    (["run", "--stop-time", "abc", "--out", "x"], "invalid float value: 'abc'"),
    (["run", "--step-size", "a=b", "--out", "x"], "--step-size a=b: H or NAME=H"),
    (["montecarlo", "--runs", "x", "--out", "y"], "montecarlo: argument --runs"),
    (["cache", "--prune", "--clear"], "not allowed with argument --prune"),
])
def test_a_parse_error_is_one_line_with_the_choices_and_the_one_meant(capsys, argv, said):
    assert said in parse_error(capsys, argv)


def bad_input(capsys, argv):
    """A check of the input: exit 2 and one line, not an internal error."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if "warning" not in line]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("heli-cosim: error: "), err
    assert "internal error" not in err and "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("options, said", [
    (["--set", "plant.a1e=1"], "plant has no variable 'a1e'; did you mean 'a1_e'?"),
    (["--set", "plnt.a1_e=1"], "unknown component 'plnt'; the system has reference, "
     "position_ctrl, attitude_ctrl, plant; did you mean 'plant'?"),
    (["--isolate", "plnt"], "--isolate plnt: unknown component; the system has"),
    (["--isolate", "plnt"], "did you mean 'plant'?"),
    (["--step-size", "plnt=0.02"], "--step-size plnt=0.02: unknown component; the system "
     "has reference, position_ctrl, attitude_ctrl, plant; did you mean 'plant'?"),
    (["--implementation", "plnt=any"], "did you mean 'plant'?"),
    (["--implementation", "plant=ModelExchnge"], "did you mean 'ModelExchange'?"),
    (["--solve-together", "plant,refrence"], "did you mean 'reference'?"),
    (["--replace", "plnt=x.fmu"], "cannot replace 'plnt': no such component; the system has "
     "reference, position_ctrl, attitude_ctrl, plant; did you mean 'plant'?"),
    (["--mission", "hovr"], "unknown mission 'hovr'; known: hover, square; did you mean "
     "'hover'?"),
    (["--record", "plant.elevaton"], "did you mean plant.elevation"),
    (["--loop-iterations", "0"], "the loop iteration cap must be at least 1, got 0"),
    (["--loop-tolerance", "-1"], "the loop tolerance must be >= 0"),
    (["--record-every", "0"], "record every N-th point needs N >= 1, got 0"),
])
def test_an_unknown_name_or_a_bad_value_is_bad_input_naming_the_one_meant(capsys, tmp_path,
                                                                          options, said):
    line = bad_input(capsys, ["run", "--stop-time", "1", *options, "--out", tmp_path / "o"])
    assert said in line


@pytest.mark.parametrize("argv, said", [
    (["montecarlo", "--runs", "1", "--spread", "2"], "--spread must be in [0, 1), got 2"),
    (["sweep", "--parameter", "attitude_ctrl.ge", "--values", "1,2"],
     "did you mean 'attitude_ctrl.g_e'?"),
    (["sweep", "--parameter", "attitude_ctrl.g_e", "--values", "1,x"],
     "--values '1,x': expected numbers separated by commas"),
    (["build", "--native", "--platforms", "x86_64-linx"], "did you mean 'x86_64-linux'?"),
])
def test_a_campaigns_or_builds_bad_input_is_exit_2(capsys, tmp_path, argv, said):
    assert said in bad_input(capsys, [*argv, "--out", tmp_path / "o"])


@pytest.mark.parametrize("argv, said", [
    (["run", "--mission", "square"], "--out: the output folder is needed"),
    (["sweep", "--parameter", "attitude_ctrl.g_e", "--out", "y"], "--values: needed"),
    (["add-platforms", "x.fmu"], "add-platforms: the following arguments are required: --out"),
])
def test_a_missing_option_is_one_line(capsys, argv, said):
    """(--out and --values may come from a --spec file: missing, they are the command's
    check, not argparse's; add-platforms's --out is argparse's.)"""
    try:
        line = bad_input(capsys, argv)
    except SystemExit as done:
        assert done.code == 2
        line = capsys.readouterr().err
        assert line.count("\n") == 1 and "usage:" not in line, line
    assert said in line


def internal_error(capsys, argv):
    """exit 70, one line: internal error, the traceback's file named (and returned)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code == 70, err
    assert err.count("\n") == 1 and err.startswith("heli-cosim: internal error"), err
    assert "bad input" not in err and "Traceback" not in err
    named = re.search(r"traceback in (\S+);", err)
    assert named, err
    return err, Path(named.group(1))


def test_a_bug_of_ours_in_a_run_is_exit_70_with_its_traceback_in_the_output_folder(
        capsys, tmp_path, monkeypatch):
    def broken(self, *args, **kwargs):
        raise ValueError("an injected bug")
    monkeypatch.setattr(Master, "run", broken)
    out = tmp_path / "out"
    err, path = internal_error(capsys, ["run", "--stop-time", "1", "--out", out])
    assert "ValueError: an injected bug" in err
    assert path == out / "internal-error.txt"
    text = path.read_text()
    assert "Traceback (most recent call last)" in text and "in broken" in text
    assert "ValueError: an injected bug" in text and "command: heli-cosim run" in text


def test_a_bug_without_an_output_folder_writes_its_traceback_to_the_temporary_folder(
        capsys, monkeypatch):
    def broken(*args, **kwargs):
        raise KeyError("injected")
    monkeypatch.setattr(isolation, "checked", broken)
    err, path = internal_error(capsys, ["latency", "--seconds", "1"])
    assert "KeyError" in err and path.name.startswith("heli-cosim-internal-error-")
    try:
        assert "Traceback" in path.read_text() and "in broken" in path.read_text()
    finally:
        path.unlink()


def test_a_bug_of_ours_in_a_campaign_is_exit_70(capsys, tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise ZeroDivisionError("injected")
    monkeypatch.setattr(montecarlo_module, "draw", broken)
    out = tmp_path / "campaign"
    out.mkdir()
    err, path = internal_error(capsys, ["montecarlo", "--runs", "1", "--out", out])
    assert path == out / "internal-error.txt" and "ZeroDivisionError" in path.read_text()


def test_a_lost_cluster_is_a_campaign_failed_part_way(capsys, tmp_path, monkeypatch):
    def lost(*args, **kwargs):
        raise ClusterLost("the campaign lost its Dask cluster (gone); the runs done are kept")
    monkeypatch.setattr(montecarlo_module, "draw", lost)
    code = main(["montecarlo", "--runs", "1", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1 and "lost its Dask cluster" in err, err
    assert "internal error" not in err and "bad input" not in err


def test_the_api_tells_a_bug_of_ours_from_bad_input(monkeypatch):
    """A script sees what the command line says: bad input a HeliCosimError, a bug of
    ours the exception itself with its traceback (it was dressed as a HeliCosimError, the
    user's mistake)."""
    import heli_cosim

    def broken(self, *args, **kwargs):
        raise ValueError("an injected bug")
    with pytest.raises(heli_cosim.HeliCosimError, match="unknown mission"):
        heli_cosim.simulate("hoover", stop_time=1)
    monkeypatch.setattr(Master, "run", broken)
    with pytest.raises(ValueError, match="an injected bug") as raised:
        heli_cosim.simulate("hover", stop_time=1)
    assert not isinstance(raised.value, heli_cosim.HeliCosimError)
