"""Figures a reader can read: the true angle's error as the line, the encoder reading's
quantisation as a band behind it (the paper's Fig. 8), where the plant gives true angles;
the readings alone otherwise. Synthetic runs, no FMU."""
import numpy as np

from heli_cosim.analysis.tracking import DEG

from heli_cosim.analysis.figures import comparison_figure, responses_figure
from heli_cosim.analysis.decimate import envelope
from heli_cosim.simulation.recorders import LoopRecorder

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
