"""heli_cosim.compare, .montecarlo and .sweep: the tables the commands write, as arrays."""
import csv
import json
import math
import sys

import numpy as np
import pytest

import heli_cosim
from heli_cosim.api.tables import Table, structured
from support.cli import cli

CAMPAIGN = {"mission": "square", "runs": 2, "workers": 1, "stop_time": 3, "seed": 4}
SWEEP = {"parameter": "attitude_ctrl.g_e", "values": [2, 5], "couple": ["f=5g"],
         "mission": "hover", "workers": 1, "stop_time": 2}


def assert_table_is_csv(table, path):
    """The structured array holds the CSV's columns and cells, typed ("" is NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(table.dtype.names) == list(rows[0])
    assert len(table) == len(rows)
    for name in table.dtype.names:
        cells, kind = [r[name] for r in rows], table.dtype[name].kind
        if kind == "f":
            expected = np.array([float(c) if c else math.nan for c in cells])
            assert np.array_equal(table[name], expected, equal_nan=True), name
        elif kind == "b":
            assert list(table[name]) == [c == "True" for c in cells], name
        elif kind == "i":
            assert list(table[name]) == [int(c) for c in cells], name
        else:
            assert list(table[name]) == cells, name


def test_montecarlo_table_is_the_clis_runs_csv(tmp_path, capsys, monkeypatch):
    code, _, err = cli(capsys, "montecarlo", "--runs", 2, "--workers", 1, "--stop-time", 3,
                       "--seed", 4, "--out", tmp_path / "cli")
    assert code == 0, err
    monkeypatch.chdir(tmp_path)
    result = heli_cosim.montecarlo(**CAMPAIGN)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cli"]     # nothing written
    assert list(result.table["status"]) == ["completed", "completed"]
    assert "plant.a1_e" in result.table.dtype.names
    assert_table_is_csv(result.table, tmp_path / "cli" / "runs.csv")
    assert result.summary["completed"] == 2 and result.summary["seed"] == 4


def test_sweep_table_is_the_clis_sweep_csv(tmp_path, capsys):
    code, _, err = cli(capsys, "sweep", "--parameter", "attitude_ctrl.g_e", "--values", "2,5",
                       "--couple", "f=5g", "--mission", "hover", "--workers", 1,
                       "--stop-time", 2, "--out", tmp_path / "cli")
    assert code == 0, err
    result = heli_cosim.sweep(**SWEEP, output_dir=tmp_path / "api")
    assert list(result.table["attitude_ctrl.f_e"]) == [10.0, 25.0]
    assert_table_is_csv(result.table, tmp_path / "cli" / "sweep.csv")
    assert_table_is_csv(result.table, tmp_path / "api" / "sweep.csv")
    assert result.summary["values"] == [2.0, 5.0]
    assert (tmp_path / "api" / "sweep.png").is_file()


def test_compare_gives_the_clis_comparison(tmp_path, capsys):
    code, out, err = cli(capsys, "compare", "--mission", "hover", "--stop-time", 40,
                         "--out", tmp_path / "cli")
    assert code == 0, err
    written = json.loads((tmp_path / "cli" / "comparison.json").read_text())
    result = heli_cosim.compare("hover", stop_time=40)
    assert result.text in out
    assert set(result.summaries) == {"with RCITA", "without RCITA"}
    for label, summary in written.items():
        assert result.summaries[label]["errors_deg"] == summary["errors_deg"]
    row = result.table[result.table["quantity"] == "travel steady_max"][0]
    assert row["with_rcita"] == written["with RCITA"]["errors_deg"]["travel"]["steady_max"]
    assert row["without_rcita"] == \
        written["without RCITA"]["errors_deg"]["travel"]["steady_max"]
    assert len(result.table) == 6


@pytest.mark.parametrize("call, cli_args", [
    (lambda: heli_cosim.compare("orbit", stop_time=1),
     ["compare", "--mission", "orbit", "--stop-time", "1"]),
    (lambda: heli_cosim.montecarlo(**{**CAMPAIGN, "runs": 0}),
     ["montecarlo", "--runs", "0", "--stop-time", "3"]),
    (lambda: heli_cosim.sweep(**{**SWEEP, "parameter": "plant.a1_e"}),
     ["sweep", "--parameter", "plant.a1_e", "--values", "2,5"]),
    (lambda: heli_cosim.sweep(**{**SWEEP, "values": [2]}),
     ["sweep", "--parameter", "attitude_ctrl.g_e", "--values", "2"]),
])
def test_bad_input_raises_our_error_with_the_clis_message(tmp_path, capsys, call, cli_args):
    with pytest.raises(heli_cosim.HeliCosimError) as raised:
        call()
    code, _, err = cli(capsys, *cli_args, "--out", tmp_path)
    assert code == 2
    assert err.strip() == f"heli-cosim: error: {raised.value}"


def test_structured_types_columns_and_fills_what_a_failed_row_lacks():
    rows = [{"run": 0, "x": 1.5, "ok": True, "status": "completed"},
            {"run": 1, "status": "failed"}]
    table = structured(rows, ["run", "x", "ok", "status"])
    assert [table.dtype[n].kind for n in table.dtype.names] == ["i", "f", "b", "U"]
    assert math.isnan(table["x"][1]) and not table["ok"][1]
    assert list(table["status"]) == ["completed", "failed"]


def test_frame_without_pandas_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)         # import pandas fails
    with pytest.raises(heli_cosim.HeliCosimError, match="pip install pandas"):
        Table(structured([{"run": 0}], ["run"])).frame()


def test_frame_is_the_table_as_a_dataframe():
    pytest.importorskip("pandas")
    frame = Table(structured([{"run": 0, "x": 2.0}], ["run", "x"])).frame()
    assert list(frame.columns) == ["run", "x"] and frame["x"][0] == 2.0


def test_api_names_are_the_functions_after_the_cli_is_imported():
    """A submodule of the same name would replace the package attribute on import."""
    import heli_cosim.cli.campaigns  # noqa: F401
    assert all(callable(getattr(heli_cosim, name)) for name in heli_cosim.__all__)


def test_montecarlo_with_native_or_fmi3_fmus_gives_the_same_table():
    """The campaign's runs fly our native C FMUs or our FMI 3.0 builds when asked (the
    command's --native, --fmi-version): the same draws give the same table, bit for bit."""
    tables = {kind: heli_cosim.montecarlo(**CAMPAIGN, **options).table
              for kind, options in [("python", {}), ("native", {"native": True}),
                                    ("fmi3", {"fmi_version": 3}),
                                    ("native fmi3", {"native": True, "fmi_version": 3})]}
    measured = [n for n in tables["python"].dtype.names if n.endswith("_deg")]
    assert measured
    for kind, table in tables.items():
        assert list(table["status"]) == ["completed", "completed"], kind
        for name in tables["python"].dtype.names:
            np.testing.assert_array_equal(table[name], tables["python"][name],
                                          err_msg=f"{kind}: {name}")


def test_compare_with_native_fmi3_fmus_gives_the_same_table(tmp_path, capsys):
    python = heli_cosim.compare("hover", stop_time=40)
    code, out, err = cli(capsys, "compare", "--mission", "hover", "--stop-time", 40,
                         "--native", "--fmi-version", 3, "--out", tmp_path)
    assert code == 0, err
    assert python.text in out                     # the same table, to the last digit
    native = heli_cosim.compare("hover", stop_time=40, native=True, fmi_version=3)
    assert native.summaries["with RCITA"]["errors_deg"] == \
        python.summaries["with RCITA"]["errors_deg"]


UNGUARDED = """import heli_cosim
m = heli_cosim.montecarlo(runs=2, spread=0.3, seed=1, workers=2, stop_time=2, output_dir={out!r})
print("rows", len(m.table), sorted(set(map(str, m.table["status"]))))
"""


@pytest.mark.parametrize("how", ["file", "stdin", "-c"])
def test_a_campaign_from_a_script_without_a_main_guard(tmp_path, how):
    """The README's API lines pasted into a script (no ``if __name__ == "__main__":``),
    fed to ``python -`` or ``python -c``: the local workers are processes of their own,
    which do not run the caller's script again (a spawned worker would re-import it and
    start the campaign inside itself)."""
    import subprocess
    source = UNGUARDED.format(out=str(tmp_path / "mc"))
    script = tmp_path / "taste.py"
    script.write_text(source)
    argv, given = {"file": ([str(script)], None), "stdin": (["-"], source),
                   "-c": (["-c", source], None)}[how]
    done = subprocess.run([sys.executable, *argv], input=given, capture_output=True,
                          text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "rows 2 ['completed']" in done.stdout, done.stdout
    assert "bootstrapping phase" not in done.stderr
    assert "Traceback" not in done.stderr, done.stderr[-3000:]
