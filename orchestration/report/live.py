"""The live view of a paced run (``run --real-time --live [PORT]``): the report's page
(page.py, uPlot) served on the loopback while the run flies, the three angles and their
references drawn as they come, with each period's lateness and the deadline figures;
once the run has ended, the page becomes the run's report (report.html, written then).

The run's thread does not wait for the view. ``LiveFeed`` is one of the run's recorders:
at each hand-over of rows (the compiled loop's chunk, shortened to HANDOVER_S for a live
run; the Python loop's every row) it copies the few columns shown of one row every
FEED_S of simulated time into an array made once before the run (nothing grows, no
lock: the count is raised after the row is written). Each page's stream (Server-Sent
Events, a thread of the server's own) reads those rows and the pacer's lateness array
up to the last point released, and sends what is new, POLL_S after it looked last, in
messages of at most PIECE rows (a message's encoding holds Python's lock only briefly,
so that the loop, coming back for it at a hand-over, finds it free).

After the run: the report is written (``finish``), each page attached is told where
it is and loads it, and the command ends once they have it (at most GRACE_S): the page
in the browser is then the report, which needs no server. A page opened later finds
report.html in the output folder.
"""
import contextlib
import json
import math
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np

from ..errors import UsageError
from ..realtime.isolation import background
from .page import live_page
from .write import report as write_report

HOST = "127.0.0.1"
FEED_S = 0.02         # s of simulated time: the page's rows, one per FEED_S at most
HANDOVER_S = 0.03     # s: a live run's compiled loop hands its rows over this often
POLL_S = 0.01         # s: a page's stream looks for new rows this often
PIECE = 250           # rows (and periods x 4) a message carries at most
GRACE_S = 3.0         # s: how long the pages attached have to fetch the report at the end
# the columns the page draws: each angle of the paper's loop and its reference
PAPER = ("plant.elevation", "reference.elevation_ref", "plant.travel",
         "reference.travel_ref", "plant.pitch", "position_ctrl.pitch_ref")
OTHERS = 6            # a system without them: its first recorded columns
REPORT = "report.html"


def checked_port(port):
    """The live view's port (0: a free one) checked; a UsageError for one that is not a
    whole number from 0 to 65535. (That the run is paced, running.run checks.)"""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise UsageError(f"--live must be a port from 0 to 65535 (0: a free one), got {port}")
    return port


def _number(value):
    return float(value) if isinstance(value, (int, float)) else math.nan


class LiveFeed:
    """The rows a live view shows, as the run hands them over (a recorder of the run;
    ``watching`` is told of the pacer and the run's times before it starts)."""

    def __init__(self):
        self.names, self.rows, self.count = [], None, 0
        self.pacer, self.stop, self.step, self.label = None, None, None, ""
        self.last_t, self.closed = None, False
        self.started = None             # called once the run starts (the page's address told)
        self._pick, self._bucket = [], -1

    def watching(self, pacer, times):
        """Before the run: its pacer (the lateness read from it) and times (``stop``,
        ``step``, ``label``); a compiled loop's chunks shortened to HANDOVER_S."""
        self.pacer, self.stop, self.step, self.label = pacer, times.stop, times.step, \
            times.label
        if pacer is not None:
            pacer.chunk_wall = min(pacer.chunk_wall, HANDOVER_S)
        if self.started is not None:
            self.started()

    def open(self, columns):
        columns = list(columns)
        chosen = [c for c in PAPER if c in columns]
        if len(chosen) < len(PAPER):
            chosen = columns[1:1 + OTHERS]
        self._pick = [0] + [columns.index(c) for c in chosen]
        stop = self.stop if self.stop is not None else 3600.0
        self.rows = np.full((int(stop / FEED_S) + 3, len(self._pick)), np.nan)
        self.names = ["time"] + chosen       # (set last: a stream starts on the names)

    def record(self, row):
        t = row[0]
        bucket = int(t / FEED_S + 1e-9)
        if bucket > self._bucket and self.count < len(self.rows):
            self.rows[self.count] = [_number(row[i]) for i in self._pick]
            self._bucket = bucket
            self.count += 1
        self.last_t = t

    def record_rows(self, rows):
        """A block of rows (the compiled loop's): those that start a new FEED_S kept."""
        t = rows[:, 0]
        buckets = np.floor(t / FEED_S + 1e-9).astype(np.int64)
        before = np.concatenate(([self._bucket], buckets[:-1]))
        kept = rows[buckets > before][:, self._pick][:len(self.rows) - self.count]
        self.rows[self.count:self.count + len(kept)] = kept
        self._bucket = int(buckets[-1])
        self.count += len(kept)
        self.last_t = float(t[-1])

    def close(self):
        self.closed = True

    def head(self):
        """What a page learns first: the columns, the times, the deadline threshold."""
        p = self.pacer
        return {"names": self.names, "stop": self.stop, "step": self.step,
                "label": self.label, "capacity": len(self.rows),
                "factor": p.factor if p else None,
                "period_ms": p.period * 1e3 if p else None,
                "threshold_ms": p.miss_limit * 1e3 if p else None}

    def lateness_ms(self, start, most):
        """The lateness (ms) of the points start, start + 1, ... released so far (at
        most ``most``), and the next point to send."""
        p = self.pacer
        if p is None:
            return [], start
        last = min(p.last_point, len(p.lateness) - 1)
        end = min(last + 1, start + most)
        if end <= start:
            return [], start
        return np.round(p.lateness[start:end] * 1e3, 4).tolist(), end


class _Handler(BaseHTTPRequestHandler):
    """The page (/), its stream (/feed) and, after the run, the report (/report.html)."""
    server_version = "heli-cosim-live"

    def log_message(self, *args):          # (nothing on the run's terminal)
        pass

    def do_GET(self):
        view = self.server.view
        path = self.path.split("?")[0]
        try:
            if path in ("/", "/index.html"):
                if view.report is not None:
                    self._redirect("/" + REPORT)
                else:
                    self._send(view.page, "text/html; charset=utf-8")
            elif path == "/feed":
                view.stream(self)
            elif path == "/favicon.ico":
                self.send_response(HTTPStatus.NO_CONTENT)
                self.end_headers()
            elif path == "/" + REPORT and view.report is not None:
                self._send(_no_icon(view.report.read_bytes()), "text/html; charset=utf-8")
                view.fetched()
            else:
                self.send_error(HTTPStatus.NOT_FOUND, "not here (yet)" if path == "/" +
                                REPORT else None)
        except (BrokenPipeError, ConnectionResetError, OSError):
            pass                           # (the page went away)

    def _send(self, body, kind):
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _redirect(self, where):
        self.send_response(HTTPStatus.FOUND)
        self.send_header("Location", where)
        self.send_header("Content-Length", "0")
        self.end_headers()


class LiveView:
    """The live view's server, on HOST at ``port`` (0: a free one), in a daemon thread:
    ``feed`` (the run's recorder), ``url``; ``finish(out_dir)`` writes the report and
    hands the pages over to it; ``close()`` ends the server (after the hand-over)."""

    def __init__(self, port, title="heli-cosim live view", tell=None):
        self.feed = LiveFeed()
        self.page = live_page(title).encode()
        self.report, self.ended, self.unwritten = None, False, None
        self._lock = threading.Condition()
        self._streams, self._told, self._fetched = 0, 0, 0
        try:
            self._server = ThreadingHTTPServer((HOST, port), _Handler)
        except OSError as error:
            raise UsageError(f"--live {port}: cannot serve on {HOST}:{port}: "
                             f"{error.strerror or error}") from None
        self._server.daemon_threads = True
        self._server.view = self
        self.url = f"http://{HOST}:{self._server.server_address[1]}/"
        if tell is not None:
            self.feed.started = lambda: tell(f"live view: {self.url} (the run's page while "
                                             "it flies; its report after)")
        self._thread = threading.Thread(target=self._server.serve_forever, args=(0.1,),
                                        name="live-view", daemon=True)
        self._thread.start()

    def stream(self, handler):
        """A page's stream: the head once the run has its columns, then what is new every
        POLL_S; at the end the rest, then the "end" event naming the report."""
        handler.send_response(HTTPStatus.OK)
        handler.send_header("Content-Type", "text/event-stream")
        handler.send_header("Cache-Control", "no-store")
        handler.end_headers()
        feed, rows, late, headed, aside = self.feed, 0, 1, False, False
        with self._lock:
            self._streams += 1
        try:
            while True:
                aside = aside or background()       # off an isolated loop's CPU, once it is
                ended = self.ended                  # (read first: then the rest is sent)
                if not headed and feed.names:
                    message, headed = feed.head(), True
                else:
                    message = {}
                if headed:
                    count = min(feed.count, rows + PIECE)
                    if count > rows:
                        message["rows"] = _plain_rows(feed.rows[rows:count])
                        message["t"] = feed.last_t
                        rows = count
                    more, late = feed.lateness_ms(late, 4 * PIECE)
                    if more:
                        message["late"] = more
                if message:
                    handler.wfile.write(b"data: " + _json(message) + b"\n\n")
                    handler.wfile.flush()
                elif ended:
                    end = {"report": "/" + REPORT if self.report else None}
                    handler.wfile.write(b"event: end\ndata: " + _json(end) + b"\n\n")
                    handler.wfile.flush()
                    with self._lock:
                        self._told += 1
                    return
                else:
                    time.sleep(POLL_S)
        finally:
            with self._lock:
                self._streams -= 1
                self._lock.notify_all()

    def fetched(self):
        with self._lock:
            self._fetched += 1
            self._lock.notify_all()

    def finish(self, out_dir):
        """After the run: its report written in ``out_dir`` (where it left a summary;
        report.html, as --report writes it) and the pages told to load it; its path, or
        None (no report: the pages say the run ended; ``unwritten`` says why, where one
        could not be written)."""
        summary = None if out_dir is None else Path(out_dir) / "summary.json"
        try:
            if summary is not None and summary.is_file():
                self.report = Path(write_report([out_dir]))
        except (UsageError, OSError) as error:     # (rows unreadable, a full disk)
            self.unwritten = str(error)
        finally:
            self.ended = True
        return self.report

    def close(self, wait=GRACE_S):
        """The server ended; after ``finish``, once each page attached has fetched the
        report (at most ``wait`` s)."""
        if self.ended and wait:
            deadline = time.monotonic() + wait
            with self._lock:
                while time.monotonic() < deadline and (
                        self._streams or self.report is not None and
                        self._fetched < self._told):
                    self._lock.wait(max(0.0, deadline - time.monotonic()))
        self._server.shutdown()
        self._server.server_close()


def _no_icon(page):
    """The report as served: with an empty icon of its own, so that the browser asks the
    server for none once it has gone (the file itself unchanged)."""
    return page.replace(b"<head>", b'<head><link rel="icon" href="data:,">', 1)


def _json(message):
    return json.dumps(message, separators=(",", ":"), allow_nan=False).encode()


def _plain_rows(block):
    """Rows as JSON takes them: a value that is not finite (a text column's) as null."""
    if np.isfinite(block).all():
        return block.tolist()
    return [[v if math.isfinite(v) else None for v in row] for row in block.tolist()]


@contextlib.contextmanager
def serving(port, tell=None):
    """``with serving(port, tell) as view:`` a live view at ``port`` while the body flies
    the run (``view.feed`` its recorder; None where ``port`` is None: no live view);
    ``tell(line)`` is told the page's address as the run starts. Ended at the end, after
    the pages have the report where ``view.finish`` wrote one."""
    if port is None:
        yield None
        return
    view = LiveView(checked_port(port), tell=tell)
    try:
        yield view
    finally:
        view.close()
