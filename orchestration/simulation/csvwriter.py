"""results.csv written by a process of its own, beside the run.

Writing a row of doubles as text costs ~11 us (CPython's float repr, ~0.45 us a value),
as much as a third of a step; the simulation keeps one core busy, so the compiled loop's
chunks go through a pipe, as raw doubles, to this process on the other core, which writes
them with the same repr as ``CsvRecorder.record``. It needs only the standard library.
A reader thread takes the frames off the pipe as they come, so the run never waits for
the formatting; a run that ends or dies leaves every frame sent written, since the writer
goes on to the end of its input.

    python -m heli_cosim.simulation.csvwriter PATH      (frames on standard input: rows, columns as
                                              two little-endian int64, then the doubles)
"""
import queue
import struct
import sys
import threading
from array import array

HEADER = struct.Struct("<qq")


def csv_text(rows):
    """Rows of doubles (lists) as CSV text: the text ``CsvRecorder.record`` writes for
    them, a float's repr, "\r\n" line ends as Python's csv module writes them."""
    return "".join(",".join(map(repr, row)) + "\r\n" for row in rows)


def _read_frames(stream, frames):
    while True:
        head = stream.read(HEADER.size)
        if len(head) < HEADER.size:
            break
        rows, columns = HEADER.unpack(head)
        frames.put((rows, columns, stream.read(8 * rows * columns)))
    frames.put(None)


def main(path):
    frames = queue.Queue()
    threading.Thread(target=_read_frames, args=(sys.stdin.buffer, frames), daemon=True).start()
    with open(path, "a", newline="") as out:
        while True:
            frame = frames.get()
            if frame is None:
                return 0
            rows, columns, raw = frame
            values = array("d")
            values.frombytes(raw)
            values = values.tolist()
            out.write(csv_text(values[i * columns:(i + 1) * columns] for i in range(rows)))
            out.flush()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
