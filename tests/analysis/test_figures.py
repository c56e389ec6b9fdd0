"""Figures a reader can read: the true angle's error as the line, the encoder reading's
quantisation as a band behind it (the paper's Fig. 8), where the plant gives true angles;
the readings alone otherwise. Synthetic runs, no FMU (but for the last test, the command's
figure). The figure's process, waited for or in the background, draws the very bytes of
the drawing code."""
from pathlib import Path

import numpy as np

from heli_cosim.analysis.tracking import DEG

from heli_cosim.analysis.figures import comparison_figure, responses_figure
from heli_cosim.analysis.decimate import envelope
from heli_cosim.helicopter.loop_recorder import LoopRecorder

COUNT = 2 * np.pi / 4096          # one elevation encoder count


def synthetic_run(with_true=True, n=6001, offset=0.0):
    t = np.arange(n) * 0.01
    true = 0.2 * (1 - np.exp(-t / 5)) + offset
    data = {"time": t, "reference.elevation_ref": 0.2 * (1 - np.exp(-t / 5)),
            "reference.travel_ref": 0.3 * np.ones(n), "position_ctrl.pitch_ref": np.zeros(n),
            "plant.elevation": np.round(true / COUNT) * COUNT, "plant.travel": 0.3 + 0 * t,
            "plant.pitch": 0 * t}
    if with_true:
        data.update({"plant.elevation_true": true, "plant.travel_true": 0.3 + 0 * t,
                     "plant.pitch_true": 0 * t})
    return data


def labels(fig, panel):
    return fig.axes[panel].get_legend_handles_labels()[1]


def test_comparison_draws_the_true_error_and_the_readings_band():
    fig = comparison_figure({"with RCITA": synthetic_run(), "without RCITA":
                             synthetic_run(offset=1e-4)})
    assert labels(fig, 0) == ["with RCITA: encoder reading", "with RCITA: true angle",
                              "without RCITA: encoder reading", "without RCITA: true angle"]
    band = fig.axes[0].collections[0].get_paths()[0].vertices[:, 1]
    assert band.max() - band.min() >= COUNT * DEG * 0.99       # the quantisation shows


def test_without_true_angles_the_readings_are_the_lines():
    fig = comparison_figure({"a": synthetic_run(False)})
    assert labels(fig, 0) == ["a"] and not fig.axes[0].collections
    assert labels(responses_figure(synthetic_run(False), "x"), 0)[1] == "Elevation angle"
    assert labels(responses_figure(synthetic_run(), "x"), 0)[1:] == [
        "encoder reading", "Elevation angle (true)"]


def test_envelope_is_the_range_per_bin():
    t = np.arange(1000.0)
    v = np.where(t % 2 == 0, 1.0, -1.0)
    times, low, high = envelope(t, v, bins=10)
    assert len(times) == 10 and np.all(low == -1.0) and np.all(high == 1.0)


def test_the_loop_recorder_keeps_the_true_angles_for_the_figures():
    data = synthetic_run()
    columns = list(data)
    loop = LoopRecorder("square")
    loop.open(columns)
    for row in np.column_stack([data[c] for c in columns]).tolist():
        loop.record(row)
    loop.close()
    series = loop.series.arrays()
    assert "plant.elevation_true" in series and len(series["time"]) <= len(data["time"])
    missing = LoopRecorder("square")
    missing.open([c for c in columns if not c.endswith("_true")])
    assert missing.analysable and "plant.elevation_true" not in missing.series.columns


def _drawn(path, timeout=120):
    """``path`` once it is there (a painter in the background moves it into place whole);
    the wait is bounded only so that a broken painter fails the test."""
    import time
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} was never drawn"
        time.sleep(0.02)
    return path.read_bytes()


def test_the_painter_draws_the_same_png_as_the_drawing_code(tmp_path):
    """The figure's process, waited for (the API) or in the background (the command),
    gives the very bytes plot_responses gives in this process, and leaves nothing behind
    (its series file, a partial PNG)."""
    import tempfile
    from heli_cosim.analysis.figures import plot_responses
    from heli_cosim.helicopter import painter
    data = synthetic_run()
    title = "square mission, with RCITA"
    plot_responses(data, tmp_path / "here.png", title, 12.5)
    before = set(Path(tempfile.gettempdir()).glob("heli_cosim_painter_*"))
    with painter.Painter() as p:
        p.draw(data, tmp_path / "waited.png", title, 12.5)
    (tmp_path / "background.png").write_bytes(b"an earlier run's figure")
    painter.prestart(background=True)
    with painter.Painter() as p:
        p.draw(data, tmp_path / "background.png", title, 12.5)
    expected = (tmp_path / "here.png").read_bytes()
    assert (tmp_path / "waited.png").read_bytes() == expected
    assert _drawn(tmp_path / "background.png") == expected
    assert sorted(f.name for f in tmp_path.iterdir()) == ["background.png", "here.png",
                                                          "waited.png"]
    assert set(Path(tempfile.gettempdir()).glob("heli_cosim_painter_*")) <= before


def test_the_command_answers_before_its_figure_is_needed_and_draws_the_same(tmp_path):
    """`heli-cosim run` as a process: it exits once results.csv and summary.json are
    written, and its responses.png (drawn in the background) is byte for byte the figure
    plot_responses draws of the same run's series in this process."""
    import subprocess
    import sys
    from heli_cosim.analysis.figures import plot_responses
    from heli_cosim.helicopter.runner import run
    from heli_cosim.helicopter.spec import FlightSpec
    out = tmp_path / "command"
    with open(tmp_path / "stderr.txt", "w") as err:
        done = subprocess.run([sys.executable, "-m", "heli_cosim.cli.main", "run", "--mission",
                               "square", "--stop-time", "2", "--out", str(out)],
                              stdout=subprocess.DEVNULL, stderr=err)
    assert done.returncode == 0, (tmp_path / "stderr.txt").read_text()
    assert (out / "summary.json").is_file() and (out / "results.csv").is_file()
    same = run(FlightSpec.of(mission="square", stop_time=2.0, output_dir=tmp_path / "api"))     # the API waits
    plot_responses(same.data, tmp_path / "here.png", same.label,
                   same.report.get("tracking", {}).get("lost_at_s"))
    expected = (tmp_path / "here.png").read_bytes()
    assert (tmp_path / "api" / "responses.png").read_bytes() == expected
    assert _drawn(out / "responses.png") == expected
    assert (out / "results.csv").read_bytes() == (tmp_path / "api" / "results.csv").read_bytes()
