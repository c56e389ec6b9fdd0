"""The run's figure drawn by a process of its own, started when the run starts.

Importing matplotlib takes ~0.35 s and drawing the three panels ~0.3 s, as long as half
the 200 s mission itself. The simulation keeps one core busy; the painter process does its
imports on the other meanwhile and draws as soon as the run's series arrives, so that
``heli-cosim run`` ends about when the run does. Where the painter cannot start or fails,
the figure is drawn in this process as before.

    python -m heli_cosim.simulation.painter     (reads one job, a JSON line, from standard input)
"""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np


class Painter:
    """``with Painter() as p: ...; p.draw(data, path, title)``: one figure, drawn away."""

    def __init__(self):
        self._process = None
        try:
            self._process = subprocess.Popen(
                [sys.executable, "-m", "heli_cosim.simulation.painter"], stdin=subprocess.PIPE,
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                start_new_session=True)      # Ctrl-C is the run's to handle, not its own
        except OSError:
            self._process = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def draw(self, data, path, title, lost_at=None):
        """Draw plot_responses(data, path, title, lost_at); in this process if the painter
        fails."""
        if self._process is not None:
            with tempfile.TemporaryDirectory(prefix="heli_cosim_painter_") as tmp:
                series = Path(tmp) / "series.npz"
                np.savez(series, **data)
                job = json.dumps({"series": str(series), "out": str(path), "title": title,
                                  "lost_at": lost_at})
                try:
                    _, errors = self._process.communicate(job + "\n", timeout=120)
                    if self._process.returncode == 0 and Path(path).is_file():
                        return
                except (OSError, subprocess.TimeoutExpired):
                    self._process.kill()
                self._process = None
        from ..analysis.figures import plot_responses
        plot_responses(data, path, title, lost_at)

    def close(self):
        """End the painter if no figure was asked of it (a failed run)."""
        if self._process is not None and self._process.poll() is None:
            try:
                self._process.communicate("", timeout=30)
            except (OSError, subprocess.TimeoutExpired):
                self._process.kill()
        self._process = None


def main():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..analysis.figures import plot_responses
    _warm_up(plt)
    line = sys.stdin.readline()
    if not line.strip():
        return 0
    job = json.loads(line)
    with np.load(job["series"]) as z:
        data = {name: z[name] for name in z.files}
    plot_responses(data, job["out"], job["title"], job.get("lost_at"))
    return 0


def _warm_up(plt):
    """Draw a small figure with text and lines first, so that fonts and renderer are
    loaded before the run's series arrives."""
    fig, axes = plt.subplots(3, 1, figsize=(2, 2), sharex=True)
    for ax in axes:
        ax.plot([0, 1], [0, 1], "r--", label="a")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        ax.set_ylabel("y (deg)")
    fig.suptitle("warm-up")
    fig.tight_layout()
    fig.canvas.draw()
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
