"""--record on FMUs of others (the Reference FMUs, taken from the package registry by
tests/support/foreign.py): their interesting values are locals (the derivatives) and parameters,
which only outputs would leave out of results.csv.

BouncingBall and VanDerPol (FMI 2.0) in a pyssp-standard archive, their locals,
parameters and outputs recorded: fmpy's own simulate_fmu, asked for the same variables of
BouncingBall, gives the same values to the bit at every point, and the derivatives are
what the models say (der(h) = v, der(x0) = x1). The same pair in FMI 3.0, everything
recorded (``--record '*'``), against Ecos, which records every variable: 12 columns
agree to the 6 decimals Ecos prints (without --record the comparison had 4). The FMI 3.0 Feedthrough, its inputs
recorded with its outputs: every type (Float32, the integers to UInt64 beyond 2^53,
Boolean, String, Binary, Enumeration) written as the recorder writes an output of it,
each input's text equal to the output it passes on. The FMI 3.0 StateSpace: arrays (a
parameter matrix, the input, the local state) recorded element by element.
"""
import csv
from pathlib import Path

import numpy as np

from heli_cosim.cli.main import main
from support.foreign_runs import (ECOS_DIGITS, STEP, deviation, ecos, fmu_set, read_table,
                                  write_archive)


def test_reference_locals_and_parameters_are_recorded_as_fmpy_gives_them(tmp_path):
    ref = fmu_set("reference2")
    archive = write_archive(tmp_path / "vdp_ball.ssp",
                            {"vdp": ref["VanDerPol"], "ball": ref["BouncingBall"]}, [], 3.0)
    out = tmp_path / "ours"
    assert main(["run", "--system", str(archive), "--record", "local", "--record",
                 "parameter", "--record", "output", "--out", str(out)]) == 0
    table = read_table(out / "results.csv")
    assert list(table) == ["time", "vdp.x0", "vdp.der(x0)", "vdp.x1", "vdp.der(x1)",
                           "vdp.mu", "ball.h", "ball.der(h)", "ball.v", "ball.der(v)",
                           "ball.g", "ball.e", "ball.v_min"]
    assert np.array_equal(table["ball.der(h)"], table["ball.v"])
    assert np.array_equal(table["vdp.der(x0)"], table["vdp.x1"])
    assert set(table["ball.der(v)"]) == {-9.81, 0.0}          # falling, and at rest
    from fmpy import simulate_fmu
    names = ["h", "der(h)", "v", "der(v)", "g", "e", "v_min"]
    theirs = simulate_fmu(str(ref["BouncingBall"]), stop_time=3.0, step_size=STEP,
                          output_interval=STEP, output=names, fmi_type="CoSimulation")
    assert len(theirs) == len(table["time"]) == 301
    assert np.max(np.abs(theirs["time"] - table["time"])) < 1e-12
    for name in names:
        assert np.array_equal(theirs[name], table[f"ball.{name}"]), name


def test_reference_feedthrough_3_inputs_of_every_type_are_recorded(tmp_path):
    ref = fmu_set("reference3")
    archive = write_archive(tmp_path / "ft.ssp", {"ft": ref["Feedthrough"]}, [], 0.05)
    out = tmp_path / "ours"
    sets = {"UInt64_input": "18446744073709551615", "Int8_input": "-7",
            "Binary_input": "0badc0de", "String_input": 'a, "b"',
            "Float32_continuous_input": "0.1", "Boolean_input": "true"}
    args = ["run", "--system", str(archive), "--record", "input", "--record", "output",
            "--out", str(out)]
    for name, value in sets.items():
        args += ["--set", f"ft.{name}={value}"]
    assert main(args) == 0
    with open(Path(out) / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    inputs = [c for c in header if c.endswith("_input")]
    assert len(inputs) == 16 and header.index(inputs[0]) == 1
    for row in rows[1:]:
        cells = dict(zip(header, row))
        for name in inputs:
            assert cells[name] == cells[name[:-len("input")] + "output"], name
        assert cells["ft.UInt64_input"] == "18446744073709551615"
        assert cells["ft.Int8_input"] == "-7" and cells["ft.Boolean_input"] == "1"
        assert cells["ft.Binary_input"] == "0badc0de" and cells["ft.String_input"] == 'a, "b"'
        assert cells["ft.Float32_continuous_input"] == "0.10000000149011612"
    assert len(rows) == 7


def test_reference_fmus_3_every_variable_agrees_with_ecos(tmp_path):
    ref = fmu_set("reference3")
    archive = write_archive(tmp_path / "reference3.ssp",
                            {"vdp": ref["VanDerPol"], "ball": ref["BouncingBall"]}, [], 3.0)
    out = tmp_path / "ours"
    assert main(["run", "--system", str(archive), "--coupling", "jacobi", "--record", "*",
                 "--out", str(out)]) == 0
    table = read_table(out / "results.csv")
    theirs, done = ecos(archive, tmp_path / "ecos", 3.0)
    assert done.returncode == 0, done.stderr[-2000:]
    worst, shared = deviation(table, theirs)
    assert shared == ["ball.der(h)", "ball.der(v)", "ball.e", "ball.g", "ball.h", "ball.v",
                      "ball.v_min", "vdp.der(x0)", "vdp.der(x1)", "vdp.mu", "vdp.x0",
                      "vdp.x1"]
    assert worst <= ECOS_DIGITS, worst


def test_reference_state_space_arrays_are_recorded_element_by_element(tmp_path):
    """The FMI 3.0 StateSpace (arrays sized by structural parameters): its matrix A, its
    input u (kept at its start, 1 2 3), its local state x and its output y = C x + D u,
    C = D = I, recorded element-wise in the FMU's variable order (A, u, y, x)."""
    ref = fmu_set("reference3")
    archive = write_archive(tmp_path / "ss.ssp", {"ss": ref["StateSpace"]}, [], 0.5)
    out = tmp_path / "ours"
    assert main(["run", "--system", str(archive), "--record", "ss.[Axuy]",
                 "--out", str(out)]) == 0
    with open(out / "results.csv", newline="") as f:      # ("ss.A[1,2]": quoted)
        header, *rows = list(csv.reader(f))
    table = {name: np.array([float(row[i]) for row in rows]) for i, name in enumerate(header)}
    assert list(table) == ["time"] + [f"ss.A[{i},{j}]" for i in (1, 2, 3) for j in (1, 2, 3)] \
        + [f"ss.{v}[{i}]" for v in "uyx" for i in (1, 2, 3)]
    assert np.all(table["ss.A[2,2]"] == 1.0) and np.all(table["ss.A[1,2]"] == 0.0)
    for i in (1, 2, 3):
        assert np.all(table[f"ss.u[{i}]"] == i)
        assert np.allclose(table[f"ss.y[{i}]"], table[f"ss.x[{i}]"] + i, rtol=0, atol=1e-15)
    assert table["ss.x[3]"][-1] > 1.0                 # (x grows: dx/dt = A x + B u)
