"""Recording in memory that does not grow with the run: the streaming summary gives the
numbers of the summary of the whole arrays, the figures' series and lines are bounded and
keep every bucket's extremes. Synthetic runs, no FMUs."""
import numpy as np
import pytest

from heli_cosim.analysis.tracking import LOOP_COLUMNS, MOTOR_COLUMNS, errors, steady_mask, summary
from heli_cosim.analysis.decimate import extremes, thinned
from heli_cosim.helicopter.loop_recorder import LoopRecorder
from heli_cosim.helicopter.series import COLUMNS, FigureSeries
from support.summaries import assert_same_summary

LIMITS = (-16.55, 16.55)


def synthetic_run(n, seed=0, start=0):
    """Rows n of a run that looks like the loop's: references, angles quantised like the
    encoders, voltages that sometimes sit at their limits; a time step of 10 ms."""
    k = np.arange(start, start + n)
    t = k * 0.01
    rng = np.random.default_rng([seed, start])
    ref = {"reference.elevation_ref": 0.3 * (np.mod(t, 100.0) < 50.0),
           "reference.travel_ref": 0.2 * np.sin(t / 40.0),
           "position_ctrl.pitch_ref": 0.1 * np.sin(t / 3.0)}
    count = 2 * np.pi / 4096
    data = {"time": t, **ref,
            "plant.elevation": np.round((ref["reference.elevation_ref"]
                                         + 0.01 * rng.standard_normal(n)) / count) * count,
            "plant.travel": np.round((ref["reference.travel_ref"]
                                      + 0.02 * rng.standard_normal(n)) / count) * count,
            "plant.pitch": ref["position_ctrl.pitch_ref"] + 0.005 * rng.standard_normal(n)}
    for name in MOTOR_COLUMNS:
        data[name] = np.clip(20 * rng.standard_normal(n), *LIMITS)
    return data


def summary_of_the_whole_arrays(data, mission, v_limits):
    """The summary's definition, on whole arrays (as analysis.summary computed it before
    it streamed): the reference the streaming summary must reproduce."""
    t, steady = data["time"], steady_mask(data["time"], mission)
    out = {"mission": mission, "stop_time": float(t[-1]), "errors_deg": {}}
    for axis, e in errors(data).items():
        out["errors_deg"][axis] = {
            "peak": float(np.max(np.abs(e))),
            "steady_max": float(np.max(np.abs(e[steady]))) if steady.any() else None,
            "steady_rms": float(np.sqrt(np.mean(e[steady] ** 2))) if steady.any() else None}
    out["pitch_deg"] = {"max": float(np.max(data["plant.pitch"]) * 180 / np.pi),
                        "min": float(np.min(data["plant.pitch"]) * 180 / np.pi)}
    out["saturation_time_s"] = None
    if v_limits:
        vf, vb = (data[c] for c in MOTOR_COLUMNS)
        lo, hi = v_limits
        out["saturation_time_s"] = float(
            np.sum((vf >= hi) | (vf <= lo) | (vb >= hi) | (vb <= lo)) * (t[1] - t[0]))
    return out


def rows_with_other_types(data):
    """The master's rows and columns, with Integer, Boolean and String outputs of another
    FMU between the loop's Real columns (which the loop recorder must not read)."""
    names = list(data)
    columns = names[:3] + ["other.count", "other.flag", "other.label"] + names[3:]
    rows = [[*row[:3], i, i % 2 == 0, f"s{i}", *row[3:]]
            for i, row in enumerate(zip(*(data[n].tolist() for n in names)))]
    return columns, rows


def record(recorder, columns, rows):
    recorder.open(columns)
    for row in rows:
        recorder.record(row)
    recorder.close()
    return recorder


@pytest.mark.parametrize("mission", ["hover", "square"])
@pytest.mark.parametrize("v_limits", [None, LIMITS])
def test_streaming_summary_equals_the_summary_of_the_whole_arrays(mission, v_limits):
    data = synthetic_run(12345)                          # 123.45 s, 13 chunks, one partial
    columns, rows = rows_with_other_types(data)
    loop = record(LoopRecorder(mission, v_limits), columns, rows)
    expected = summary_of_the_whole_arrays(data, mission, v_limits)
    assert expected["errors_deg"]["travel"]["steady_rms"] is not None
    if v_limits:
        assert expected["saturation_time_s"] > 0
    assert_same_summary(loop.report(), expected)
    whole = summary(data, mission, v_limits)              # one update: bit for bit
    assert {k: v for k, v in whole.items() if k != "tracking"} == expected
    # the verdict's figures are exact whatever the chunking, like maxima and counts
    assert loop.report()["tracking"] == whole["tracking"]
    assert whole["tracking"]["verdict"] in ("ok", "degraded", "lost")


def test_without_the_voltage_columns_there_is_no_saturation_time():
    data = synthetic_run(3000)
    for name in MOTOR_COLUMNS:
        del data[name]
    columns, rows = rows_with_other_types(data)
    report = record(LoopRecorder("hover", LIMITS), columns, rows).report()
    assert report["saturation_time_s"] is None
    assert report["errors_deg"]["elevation"]["peak"] > 0


def test_a_system_without_the_loop_is_not_recorded():
    columns = ["time", "other.count", "other.label"]
    loop = record(LoopRecorder("square", LIMITS), columns, [[0.01 * i, i, "x"] for i in range(5000)])
    assert not loop.analysable and loop.report() == {} and loop.series.count == 0


def feed(series, n, chunk, seed=0):
    for start in range(0, n, chunk):
        series.update(synthetic_run(min(chunk, n - start), seed, start))
    return series


def test_the_figure_series_of_a_24_h_run_is_bounded():
    series = feed(FigureSeries(), 24 * 360_000 + 1, 200_000)
    assert series.count == 8_640_001
    assert series.bucket_size >= 4096
    assert len(series) <= series.max_buckets * (2 + 2 * 9)
    data = series.arrays()
    assert data["time"][0] == 0.0 and data["time"][-1] == pytest.approx(86400.0)
    assert np.all(np.diff(data["time"]) > 0)


def test_the_figure_series_keeps_exactly_each_buckets_first_last_and_extremes():
    n = 123_457
    whole = synthetic_run(n)
    series = FigureSeries(max_buckets=50)
    for start in range(0, n, 777):
        series.update({name: v[start:start + 777] for name, v in whole.items()})
    b = series.bucket_size
    assert (n - 1) // b < 50 <= (n - 1) // (b // 2)        # doubled as far as needed
    signals = [whole[c] for c in LOOP_COLUMNS] + list(errors(whole).values())
    expected = extremes(np.arange(n) // b, signals)
    kept = series.arrays()
    assert set(kept) == set(COLUMNS)
    for name in COLUMNS:                              # the same rows, every value exact
        assert np.array_equal(kept[name], whole[name][expected])
    assert len(kept["time"]) <= 50 * 20 < n


def test_extremes_keep_the_first_of_equal_values_and_each_groups_ends():
    groups = np.array([0, 0, 0, 0, 1, 1, 1, 2])
    signal = np.array([5.0, 1.0, 1.0, 5.0, 2.0, 9.0, 9.0, 3.0])
    keep = extremes(groups, [signal])
    assert keep.tolist() == [True, True, False, True, True, True, True, True]
    assert extremes(groups, [np.array([2.0, 3.0, 3.0, 1.0, 7.0, 7.0, 7.0, 0.0])]).tolist() \
        == [True, True, False, True, True, False, True, True]


def test_a_thinned_line_is_bounded_and_keeps_every_bins_peaks():
    t = np.arange(1_000_001) * 0.01
    v = np.sin(t) + 0.1 * np.random.default_rng(1).standard_normal(len(t))
    tt, vv = thinned(t, v, bins=500)
    assert len(tt) <= 4 * 500 and tt[0] == t[0] and tt[-1] == t[-1]
    assert vv.max() == v.max() and vv.min() == v.min()
    bins = np.minimum((t * 500 / t[-1]).astype(int), 499)
    kept_bins = np.minimum((tt * 500 / t[-1]).astype(int), 499)
    assert np.array_equal(np.maximum.reduceat(vv, np.flatnonzero(np.r_[True, np.diff(kept_bins) > 0])),
                          np.maximum.reduceat(v, np.flatnonzero(np.r_[True, np.diff(bins) > 0])))
    short = np.arange(100.0)
    assert thinned(short, short)[0] is short                 # a short line is drawn as is


def test_a_failed_write_of_the_rows_is_named_and_the_rows_before_it_are_kept(tmp_path,
                                                                              monkeypatch):
    """The compiled loop's chunks are written by the recorder's thread; if a write fails
    (a full disk), the recorder keeps the failure and the time of its last row, and the
    rows written before it are in the file, whole (a real full disk: test_faults.py)."""
    from heli_cosim.output import csvformat, recorders
    written = []
    real = csvformat.rows_text

    def failing(rows):
        if len(written) == 3:
            raise OSError(28, "No space left on device")
        written.append(rows)
        return real(rows)
    monkeypatch.setattr(csvformat, "rows_text", failing)
    path = tmp_path / "results.csv"
    recorder = recorders.CsvRecorder(path)
    recorder.open(["time", "x"])
    blocks = [np.column_stack([np.arange(k, k + 500) * 0.01, np.arange(500) / 7.0])
              for k in range(0, 5000, 500)]
    for block in blocks:
        recorder.record_rows(block)
    recorder.close()
    assert recorder.failure.errno == 28 and recorder.last_time == blocks[2][-1, 0]
    assert path.read_bytes().decode() == "time,x\r\n" + "".join(
        csvformat.csv_text(b.tolist()) for b in blocks[:3])


def test_the_figure_series_knowing_its_length_keeps_the_same_rows():
    """FigureSeries(rows=n) starts at the bucket size its doublings would reach: the kept
    rows are the same as when the length is not known."""
    data = synthetic_run(20001, seed=4)
    chunk = {c: data[c] for c in COLUMNS}
    series = []
    for rows in (None, 20001):
        s = FigureSeries(rows=rows)
        for i in range(0, 20001, 1000):
            s.update({c: v[i:i + 1000] for c, v in chunk.items()})
        series.append(s.arrays())
    assert series[0].keys() == series[1].keys()
    for c in series[0]:
        np.testing.assert_array_equal(series[0][c], series[1][c])


def test_the_csv_of_a_run_faster_than_its_writer_is_the_text_of_row_by_row(tmp_path):
    """A native run queues its chunks faster than the writer thread writes them (and
    reuses the buffer they come in); a row recorded one by one after them goes after
    them: the file is the same text, in the same order, as every row recorded one by
    one."""
    from heli_cosim.output.recorders import CsvRecorder
    rng = np.random.default_rng(7)
    blocks = [np.column_stack([np.arange(k, k + 500) * 0.01, rng.standard_normal((500, 3)),
                               np.full(500, -0.0), rng.random(500) * 1e-300])
              for k in range(0, 40 * 500, 500)]
    blocks[3][7, 1], blocks[-1][-1, 2] = np.inf, np.nan
    columns = ["time", "a", "b", "c", "z", "tiny"]
    chunked, single = CsvRecorder(tmp_path / "chunked.csv"), CsvRecorder(tmp_path / "rows.csv")
    chunked.open(columns)
    buffer = np.empty_like(blocks[0])
    for block in blocks[:-1]:               # all queued at once, as a native run does,
        buffer[:] = block                   # in the one buffer the compiled loop reuses
        chunked.record_rows(buffer)
    for row in blocks[-1].tolist():
        chunked.record(row)
    chunked.close()
    single.open(columns)
    for row in np.concatenate(blocks).tolist():
        single.record(row)
    single.close()
    assert (tmp_path / "chunked.csv").read_bytes() == (tmp_path / "rows.csv").read_bytes()
