"""The paper's figures of a run: the responses (Figs. 4-7) and the comparison with and
without RCITA (Fig. 8), drawn from a run's arrays. matplotlib is imported inside each
function, so that the numbers (``tracking``) never pay for it."""
from .decimate import envelope, thinned
from .tracking import AXES, DEG, REFERENCES, TRUE_ANGLES, errors, true_errors


def plot_responses(data, path, title, lost_at=None):
    """The three angles against their references, as in the paper's Figs. 4-7; where the
    verdict says the tracking was lost, a line marks when."""
    responses_figure(data, title, lost_at).savefig(path, dpi=120)


def responses_figure(data, title, lost_at=None):
    """plot_responses' figure, returned: a matplotlib Figure made without pyplot, so that
    neither a backend is chosen nor a window opened for a script or a notebook. Each angle
    is drawn as its true value where the plant gives it, with the encoder reading (what
    the controllers see) as a thin light line behind."""
    from matplotlib.figure import Figure
    t = data["time"]
    fig = Figure(figsize=(7, 8))
    axes = fig.subplots(3, 1, sharex=True)
    for ax, axis in zip(axes, AXES):
        label, reading, true = axis.capitalize(), f"plant.{axis}", TRUE_ANGLES[axis]
        ax.plot(*thinned(t, data[REFERENCES[axis]] * DEG), "r--", label="Reference signal")
        if true in data:
            ax.plot(*thinned(t, data[reading] * DEG), color="0.55", lw=0.6, alpha=0.6,
                    label="encoder reading")
            ax.plot(*thinned(t, data[true] * DEG), "b-", lw=0.9, label=f"{label} angle (true)")
        else:
            ax.plot(*thinned(t, data[reading] * DEG), "b-", lw=0.9, label=f"{label} angle")
        if lost_at is not None:
            ax.axvline(lost_at, color="k", lw=1.2, ls=":",
                       label=f"tracking lost (t = {lost_at:g} s)")
        ax.set_ylabel(f"{label} angle (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("Time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def comparison_figure(runs):
    """Tracking errors of elevation and travel with and without RCITA (the paper's Fig. 8):
    the true angle's error as the line where the plant gives it, and the encoder reading's
    error, which moves in whole counts (0.088° for 4096 counts a turn), as a light band of
    its range per time bin behind it."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7, 6))
    axes = fig.subplots(2, 1, sharex=True)
    colours = ["C0", "C1", "C2", "C3"]
    for (label, data), colour in zip(runs.items(), colours):
        t, reading, true = data["time"], errors(data), true_errors(data)
        for ax, axis in zip(axes, ("elevation", "travel")):
            if axis in true:
                ax.fill_between(*envelope(t, reading[axis]), color=colour, alpha=0.18, lw=0,
                                label=f"{label}: encoder reading")
                ax.plot(*thinned(t, true[axis]), color=colour, lw=0.9,
                        label=f"{label}: true angle")
            else:
                ax.plot(*thinned(t, reading[axis]), color=colour, lw=0.9, label=label)
    for ax, axis in zip(axes, ("Elevation", "Travel")):
        ax.set_ylabel(f"{axis} error (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("Time (s)")
    fig.suptitle("Tracking errors with and without RCITA")
    fig.tight_layout()
    return fig


def plot_comparison(runs, path):
    comparison_figure(runs).savefig(path, dpi=120)
