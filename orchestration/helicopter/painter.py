"""The run's figure drawn by a process of its own, started when the run starts.

Importing matplotlib takes ~0.5-0.8 s and drawing the three panels ~0.7 s, longer than a
native run of the 200 s mission. The command line starts the painter process first of all
(``prestart``), before its own imports, and does not wait for the figure: the command
answers when results.csv and summary.json are written, and responses.png appears (moved
into place whole, never half-written) when the painter is done, a second or two later; a
failure of the painter there is told on the command's standard error. That painter, in
the background, waits for the run's series before it imports matplotlib: its imports
beside the run, even at niceness 10 or SCHED_IDLE, made a run of the Python FMUs ~0.4 s
slower on this project's 2-core machine, and the command does not wait for the figure
anyway. The Python API (and anything else that makes a ``Painter()`` itself) waits for
the figure: its painter does its imports (and warms up its fonts and renderer) on the
other core while the run goes, and draws as soon as the series arrives. Where the painter
cannot start or fails before it has the job, the figure is drawn in this process.

    python -m heli_cosim.helicopter.painter [--nice]    (reads one job, a JSON line, from
                                                        standard input; --nice: niceness 10)
"""
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

_prestarted = []          # [(process, background)], the command line's painter


def _start(background):
    """The painter process, or None where it cannot start. In the background its standard
    error is ours (a failure is told there, after the command may have answered) and
    nothing of it holds our standard output."""
    try:
        return subprocess.Popen(
            [sys.executable, "-m", "heli_cosim.helicopter.painter"]
            + (["--nice"] if background else []), stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL, stderr=None if background else subprocess.PIPE,
            text=True, start_new_session=True)   # Ctrl-C is the run's to handle, not its own
    except OSError:
        return None


def prestart(background=True):
    """Start the painter now, for the next ``Painter()`` to take: the command line calls
    this before its imports, so that matplotlib's are done by the time the run ends.
    ``background``: that Painter does not wait for the figure."""
    discard()
    _prestarted.append((_start(background), background))


def discard():
    """End a prestarted painter that no run took (a command that failed early)."""
    while _prestarted:
        _end(_prestarted.pop()[0])


def _end(process):
    """End a painter that has no job, at once (it has written nothing: it only imports
    and warms up until a job comes), rather than wait for its imports."""
    if process is not None:
        if process.poll() is None:
            process.kill()
        process.wait()
        for pipe in (process.stdin, process.stderr):
            if pipe is not None:
                try:
                    pipe.close()
                except OSError:
                    pass


class Painter:
    """``with Painter() as p: ...; p.draw(data, path, title)``: one figure, drawn away; the
    prestarted painter if there is one."""

    def __init__(self):
        if _prestarted:
            self._process, self._background = _prestarted.pop()
        else:
            self._process, self._background = _start(False), False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def draw(self, data, path, title, lost_at=None):
        """Draw plot_responses(data, path, title, lost_at): in the painter (waited for,
        unless it runs in the background), in this process if the painter fails."""
        path = Path(path)
        process, self._process = self._process, None
        if process is not None and process.poll() is None:
            import numpy as np
            handle, series = tempfile.mkstemp(prefix="heli_cosim_painter_", suffix=".npz")
            with os.fdopen(handle, "wb") as f:
                np.savez(f, **data)
            job = json.dumps({"series": series, "out": str(path), "title": title,
                              "lost_at": lost_at}) + "\n"
            handed = False
            try:
                if self._background:
                    path.unlink(missing_ok=True)      # an earlier run's figure is not ours
                    process.stdin.write(job)
                    process.stdin.close()
                    handed = True                     # the painter removes the series
                    # detached: it finishes the figure after the command has answered;
                    # no exit status of it is waited for (nor warned of, -X dev)
                    process.returncode = 0
                    return
                process.communicate(job, timeout=120)
                if process.returncode == 0 and path.is_file():
                    return
            except (OSError, ValueError, subprocess.TimeoutExpired):
                _end(process)
            finally:
                if not handed:
                    Path(series).unlink(missing_ok=True)
        from ..analysis.figures import plot_responses
        plot_responses(data, path, title, lost_at)

    def close(self):
        """End the painter if no figure was asked of it (a failed run)."""
        process, self._process = self._process, None
        _end(process)


def main(argv=()):
    background = "--nice" in argv
    if background and hasattr(os, "nice"):
        os.nice(10)          # in the background: the run and its CSV writer go first
    if background:           # the job first, then the imports (see the module's notes)
        line = sys.stdin.readline()
        if not line.strip():
            return 0
    import numpy as np
    from matplotlib.figure import Figure
    from ..analysis.figures import plot_responses
    if not background:
        _warm_up(Figure)
        line = sys.stdin.readline()
        if not line.strip():
            return 0
    job = json.loads(line)
    try:
        with np.load(job["series"]) as z:
            data = {name: z[name] for name in z.files}
    finally:
        Path(job["series"]).unlink(missing_ok=True)
    out = Path(job["out"])
    partial = out.with_name(f".{out.stem}.{os.getpid()}.partial{out.suffix}")
    try:
        plot_responses(data, partial, job["title"], job.get("lost_at"))
        os.replace(partial, out)                  # whole, or not at all
    except BaseException:
        partial.unlink(missing_ok=True)
        print(f"heli-cosim: error: the figure {out} could not be drawn", file=sys.stderr)
        raise
    return 0


def _warm_up(Figure):
    """Draw a small figure with text and lines first, so that fonts and renderer are
    loaded before the run's series arrives (without pyplot, as the figure itself)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = Figure(figsize=(2, 2))
    for ax in fig.subplots(3, 1, sharex=True):
        ax.plot([0, 1], [0, 1], "r--", label="a")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        ax.set_ylabel("y (deg)")
    fig.suptitle("warm-up")
    fig.tight_layout()
    FigureCanvasAgg(fig).draw()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
