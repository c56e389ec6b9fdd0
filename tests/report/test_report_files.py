"""The report's page as a file (heli-cosim report, --report, Result.report): its data
blobs give back the columns, nothing in it is fetched from the network, the square
mission's page stays small, bad input is one line and exit 2."""
import base64
import json
import re
import zlib

import numpy as np
import pytest

import heli_cosim
from heli_cosim.report.folders import read_results
from heli_cosim.report.page import packed
from support.cli import cli


def unpacked(text, layout, rows):
    """page.py's blob read back as report.js reads it: inflated, each column's planes."""
    raw, out, offset = zlib.decompress(base64.b64decode(text)), {}, 0
    for name, kind in layout:
        size = 8 if kind == "f8" else 4
        planes = np.frombuffer(raw, np.uint8, rows * size, offset).reshape(size, rows)
        out[name] = planes.T.copy().view(f"<{kind}").ravel()
        offset += rows * size
    return out


@pytest.fixture(scope="module")
def square(tmp_path_factory):
    out = tmp_path_factory.mktemp("square") / "run"
    result = heli_cosim.simulate("square", native=True, output_dir=str(out))
    assert result.completed
    return out, result


def test_a_blob_gives_back_every_column_time_in_float64_the_rest_in_float32():
    t = np.arange(0, 5.0001, 0.01)
    columns = {"time": t, "a": np.sin(t), "b": np.full(len(t), np.nan)}
    text, layout = packed(columns)
    back = unpacked(text, layout, len(t))
    assert layout == [["time", "f8"], ["a", "f4"], ["b", "f4"]]
    assert np.array_equal(back["time"], t)
    assert np.array_equal(back["a"], np.sin(t).astype("<f4"))
    assert np.isnan(back["b"]).all()


def test_the_square_missions_page_is_small_self_contained_and_holds_its_rows(square, capsys):
    out, result = square
    code, said, _ = cli(capsys, "report", out)
    page = out / "report.html"
    assert code == 0 and said.strip() == f"report: {page}"
    text = page.read_text()
    assert page.stat().st_size < 10_000_000
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)   # nothing fetched
    assert "uPlot" in text and "MIT" in text
    model = json.loads(re.search(r'<script type="application/json" id="model">(.*?)</script>',
                                 text, re.S).group(1))
    run = model["runs"][0]
    assert run["rows"] == len(result.time) == 20001
    assert run["summary"]["tracking"]["verdict"] == result.summary["tracking"]["verdict"]
    blob = re.search(r'id="blob-run0">(.*?)</script>', text, re.S).group(1)
    back = unpacked(blob, run["layout"], run["rows"])
    assert np.array_equal(back["time"], result.time)
    assert np.array_equal(back["plant.travel"], result["plant.travel"].astype("<f4"))


def test_results_csv_reads_back_as_the_run_recorded_it(square):
    out, result = square
    read = read_results(out / "results.csv")
    assert list(read) == result.columns
    assert np.allclose(read["plant.pitch"], result["plant.pitch"], rtol=1e-15, atol=0)


def test_result_report_writes_the_page_and_shows_it_inline(square, tmp_path):
    _, result = square
    shown = result.report(tmp_path / "page.html")
    assert shown.path == tmp_path / "page.html" and shown.path.stat().st_size > 100_000
    inline = shown._repr_html_()
    assert inline.startswith("<iframe srcdoc=") and "&lt;!DOCTYPE html&gt;" in inline
    unwritten = heli_cosim.simulate("hover", native=True, stop_time=2.0)
    with pytest.raises(heli_cosim.HeliCosimError, match="give the page's path"):
        unwritten.report()
    assert unwritten.report(tmp_path / "memory.html").path.stat().st_size > 50_000


@pytest.mark.parametrize("case", ["missing", "not ours", "campaign with a run", "no folder"])
def test_bad_folders_are_refused_in_one_line_naming_them(case, square, tmp_path, capsys):
    out, _ = square
    if case == "missing":
        folders, culprit = [tmp_path / "nowhere"], "nowhere: no such folder"
    elif case == "not ours":
        folders, culprit = [tmp_path], f"{tmp_path}: not an output folder of heli-cosim"
    elif case == "no folder":
        folders, culprit = [out, "--out", tmp_path / "nowhere" / "r.html"], "no folder"
    else:
        (tmp_path / "mc").mkdir()
        (tmp_path / "mc" / "campaign.json").write_text("{}")
        folders, culprit = [out, tmp_path / "mc"], "a montecarlo campaign's report is its own"
    code, said, err = cli(capsys, "report", *folders)
    assert code == 2 and said == ""
    assert len(err.strip().splitlines()) == 1 and culprit in err


def test_empty_cells_are_nan_a_text_column_is_left_out_and_a_torn_last_line_dropped(tmp_path):
    path = tmp_path / "results.csv"
    path.write_text("time,x,name\n0,1,abc\n0.01,,de\n0.02,3,\n0.03,4")
    read = read_results(path)
    assert list(read) == ["time", "x"]
    assert np.array_equal(read["time"], [0, 0.01, 0.02])
    assert read["x"][0] == 1 and np.isnan(read["x"][1]) and read["x"][2] == 3
