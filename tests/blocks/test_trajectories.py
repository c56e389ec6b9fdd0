"""The campaign figure's trajectories (montecarlo.Trajectories): one append-only file of
fixed-size records whatever the campaign's size, a record torn by a kill dropped on
--resume, the envelope over every run and the percentile band over a bounded sample."""
import numpy as np

from heli_cosim.campaigns import montecarlo
from heli_cosim.analysis.tracking import KEPT_ANGLES, kept_angles_record
from heli_cosim.campaigns.montecarlo import Trajectories

POINTS = 7


def trajectory(run):
    rng = np.random.default_rng(run)
    return {"time": np.arange(POINTS) * 0.1, "reference.travel_ref": np.ones(POINTS),
            "plant.travel": rng.normal(size=POINTS).astype(np.float32)}


def stored(folder, runs, flown, resume=False):
    """The store of a campaign of ``runs`` runs, the runs ``flown`` added, closed."""
    kept = Trajectories(folder, resume=resume, runs=runs)
    for run in flown:
        kept.add(run, trajectory(run))
    kept.close()
    return kept


def test_the_envelope_covers_every_run_and_the_band_a_bounded_sample(tmp_path, monkeypatch):
    monkeypatch.setattr(montecarlo, "PERCENTILE_SAMPLE", 10)
    kept = stored(tmp_path, 40, range(40))
    assert sorted(p.name for p in (tmp_path / ".trajectories").iterdir()) == \
        ["common.npz", "travel.f32"]                  # two files, not a file a run
    bands = kept.bands(chunk=3)                       # (read a few records at a time)
    every = np.vstack([trajectory(r)["plant.travel"] for r in range(40)])
    np.testing.assert_array_equal(bands["min"], every.min(axis=0))
    np.testing.assert_array_equal(bands["max"], every.max(axis=0))
    assert bands["every"] == 4 and bands["sampled"] == 10
    sample = every[::4]
    np.testing.assert_allclose(bands["p5"], np.percentile(sample, 5, axis=0))
    np.testing.assert_array_equal(bands["reference"], np.ones(POINTS))


def test_a_torn_record_is_dropped_and_a_run_flown_twice_counts_once(tmp_path, monkeypatch):
    monkeypatch.setattr(montecarlo, "PERCENTILE_SAMPLE", 100)
    stored(tmp_path, 5, range(3))
    with open(tmp_path / ".trajectories" / "travel.f32", "ab") as f:
        f.write(b"\x01\x02\x03")                      # killed while writing run 3
    again = stored(tmp_path, 5, [2, 3], resume=True)  # run 2's row was not written: again
    bands = again.bands()
    assert bands["sampled"] == 4                      # runs 0..3, run 2 once
    every = np.vstack([trajectory(r)["plant.travel"] for r in range(4)])
    np.testing.assert_array_equal(bands["max"], every.max(axis=0))
    size = (tmp_path / ".trajectories" / "travel.f32").stat().st_size
    assert size == 5 * (8 + 4 * POINTS)


def test_the_other_angles_are_kept_for_the_worst_runs_only_across_a_resume(tmp_path,
                                                                             monkeypatch):
    monkeypatch.setattr(montecarlo, "KEPT_RESPONSES", 3)

    def flown(run):                                   # run r's travel error: r / 10 degrees
        return ({**trajectory(run), "reference.elevation_ref": np.zeros(POINTS),
                 **{n: np.full(POINTS, run * 10 + k, np.float32)
                    for k, n in enumerate(KEPT_ANGLES)}},
                {"run": run, "status": "completed", "verdict": "ok",
                 "travel_steady_max_deg": run / 10})
    kept = Trajectories(tmp_path, resume=False, runs=8)
    for run in (0, 5, 1, 6):
        kept.add(run, *flown(run))
    kept.add(7, trajectory(7), {"run": 7})            # (a system without the angles)
    kept.close()
    kept = Trajectories(tmp_path, resume=True, runs=8)
    for run in (2, 4):
        kept.add(run, *flown(run))
    lost = flown(3)
    kept.add(3, lost[0], dict(lost[1], verdict="LOST"))
    kept.close()
    path = tmp_path / ".trajectories" / "angles.f32"
    stored = np.fromfile(path, dtype=kept_angles_record(POINTS))
    assert sorted(stored["run"].tolist()) == [3, 5, 6]   # the lost run, then the largest
    assert stored["angles"][stored["run"] == 6][0, :, 0].tolist() == [60, 61, 62]
    with np.load(tmp_path / ".trajectories" / "common.npz") as common:
        assert common["elevation_reference"].tolist() == [0.0] * POINTS
