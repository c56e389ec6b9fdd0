"""results.csv written by a process of its own, beside the run.

Writing a row of doubles as text costs ~11 us (CPython's float repr, ~0.45 us a value),
as much as a third of a step; the simulation keeps one core busy, so the compiled loop's
chunks go through a pipe, as raw doubles, to this process on the other core, which writes
them with the same repr as ``CsvRecorder.record``. It needs only the standard library.
A reader thread takes the frames off the pipe as they come, so the run never waits for
the formatting; a run that ends or dies leaves every frame sent written, since the writer
goes on to the end of its input.

Where csvformat.c is compiled (LIBRARY, which the run passes), the values are formatted
there, by the very function float.__repr__ calls, without a Python object per value: the
same text in ~0.6 of the time.

    python -m heli_cosim.simulation.csvwriter PATH [LIBRARY]    (frames on standard input:
                    rows, columns as two little-endian int64, then the doubles)
"""
import ctypes
import queue
import struct
import sys
import threading
from array import array

HEADER = struct.Struct("<qq")


def frame_text(library=None):
    """A function (rows, columns, raw doubles) -> their CSV text (that of ``csv_text``):
    csvformat.c's, loaded from ``library``, else Python's."""
    if library:
        try:
            lib = ctypes.PyDLL(library)        # (the GIL held: the C code calls Python's)
            lib.csv_bound.restype = ctypes.c_size_t
            lib.csv_bound.argtypes = [ctypes.c_long, ctypes.c_long]
            lib.csv_rows.restype = ctypes.c_size_t
            lib.csv_rows.argtypes = [ctypes.c_char_p, ctypes.c_long, ctypes.c_long,
                                     ctypes.c_char_p]
        except (OSError, AttributeError):
            lib = None
        if lib is not None:
            def compiled(rows, columns, raw):
                if rows * columns == 0:
                    return ""
                out = ctypes.create_string_buffer(lib.csv_bound(rows, columns))
                n = lib.csv_rows(raw, rows, columns, out)
                return out.raw[:n].decode("ascii")
            return compiled

    def python(rows, columns, raw):
        values = array("d")
        values.frombytes(raw)
        values = values.tolist()
        return csv_text(values[i * columns:(i + 1) * columns] for i in range(rows))
    return python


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


def main(path, library=None):
    text = frame_text(library)
    frames = queue.Queue()
    threading.Thread(target=_read_frames, args=(sys.stdin.buffer, frames), daemon=True).start()
    with open(path, "a", newline="") as out:
        while True:
            frame = frames.get()
            if frame is None:
                return 0
            out.write(text(*frame))
            out.flush()


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
