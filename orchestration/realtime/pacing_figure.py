"""pacing.png: a paced run's lateness over time and its histogram, drawn after the run
from the Pacer's arrays (the figure's process is busy with responses.png, and drawing
here after the last period keeps matplotlib out of the loop)."""
import numpy as np

from . import lateness
from .pacing import MISS_FRACTION


def plot_pacing(pacer, path, title):
    """Draw the lateness of points 1 .. K (ms) against the simulated time, with the
    deadline threshold and the late periods marked as the run's own (red crosses) or the
    machine's (grey rings, lateness.py), and its histogram on a log scale; nothing for a
    run without one paced point."""
    k = pacer.figures()["steps"]
    if k < 1:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    late = pacer.lateness[1:k + 1] * 1e3
    times = np.arange(1, k + 1) * pacer.step_size
    limit = MISS_FRACTION * pacer.period * 1e3
    fig, (over_time, histogram) = plt.subplots(1, 2, figsize=(11, 4),
                                               gridspec_kw={"width_ratios": [2, 1]})
    over_time.plot(times, late, lw=0.6)
    points, cause, _ = lateness.causes(pacer, k)
    own = np.isin(cause, [lateness.CAUSES.index(c) for c in lateness.OWN])
    for mine, style, whose in ((own, dict(marker="x", color="tab:red"), "the run's own"),
                               (~own, dict(marker="o", facecolors="none",
                                           edgecolors="tab:gray"), "the machine's")):
        if mine.any():
            at = points[mine]
            over_time.scatter(at * pacer.step_size, pacer.lateness[at] * 1e3, s=18,
                              zorder=3, label=f"late, {whose} ({int(mine.sum())})", **style)
    over_time.axhline(limit, color="tab:red", lw=0.8, ls="--",
                      label=f"{MISS_FRACTION:.0%} of the period ({limit:g} ms)")
    over_time.set_xlabel("simulated time [s]")
    over_time.set_ylabel("lateness of the period's start [ms]")
    over_time.legend(loc="upper right")
    histogram.hist(late, bins=100, log=True)
    histogram.axvline(limit, color="tab:red", lw=0.8, ls="--")
    histogram.set_xlabel("lateness [ms]")
    histogram.set_ylabel("periods")
    p = np.percentile(late, [50, 99, 99.9])
    fig.suptitle(f"{title}: x{pacer.factor:g}, {pacer.loop} loop; lateness p50 {p[0]:.3f}, "
                 f"p99 {p[1]:.3f}, p99.9 {p[2]:.3f}, max {late.max():.3f} ms", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_lateness(pacer, path):
    """lateness.npz: the lateness of each paced point 1 .. K (ms, float32; point i at
    simulated time i x step_s) and the deadline threshold, for the report's histogram and
    its late periods on the time axis; nothing for a run without one paced point."""
    k = pacer.figures()["steps"]
    if k < 1:
        return
    with open(path, "wb") as f:
        np.savez_compressed(f, lateness_ms=(pacer.lateness[1:k + 1] * 1e3).astype("<f4"),
                            step_s=float(pacer.step_size),
                            threshold_ms=float(pacer.miss_limit * 1e3))
