"""Two run summaries compared as the tests of the recording and of the command line do:
the streamed one against its definition on whole arrays."""
import pytest


def assert_same_summary(streamed, expected):
    """Equal dicts, the rms within 1e-12 relative (the squares are added chunk by chunk);
    the verdict (``tracking``), which the whole-array reference leaves out, apart."""
    streamed = {k: v for k, v in streamed.items() if k != "tracking"}
    expected = {k: v for k, v in expected.items() if k != "tracking"}
    for axis, values in expected["errors_deg"].items():
        got = streamed["errors_deg"][axis]
        if values["steady_rms"] is not None:
            assert got["steady_rms"] == pytest.approx(values["steady_rms"], rel=1e-12)
        got["steady_rms"] = values["steady_rms"]
    assert streamed == expected
