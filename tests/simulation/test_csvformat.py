"""The compiled loop's CSV text (csvformat.c, our shortest-digits formatter) is Python's
repr of every double: random bit patterns, the edges of the exponent range, powers of two
and their neighbours, subnormals, integers, short decimals and the special values."""
import numpy as np
import pytest

from heli_cosim.output import csvformat

pytestmark = pytest.mark.skipif(csvformat.library() is None, reason="no C compiler")


def assert_as_repr(values):
    values = np.ascontiguousarray(np.asarray(values, dtype=np.float64).reshape(-1, 1))
    got = csvformat.rows_text(values).decode("ascii").split("\r\n")[:-1]
    want = [repr(v) for v in values[:, 0].tolist()]
    wrong = [(w, g) for w, g in zip(want, got) if w != g]
    assert len(got) == len(want) and not wrong, wrong[:10]


def test_random_bit_patterns_read_as_repr():
    bits = np.random.default_rng(29).integers(0, 2**64, size=1_000_000, dtype=np.uint64)
    assert_as_repr(bits.view(np.float64))


def test_values_of_every_magnitude_read_as_repr():
    rng = np.random.default_rng(30)
    assert_as_repr(rng.standard_normal(200_000) * 10.0 ** rng.integers(-320, 300, 200_000))
    assert_as_repr([i * 0.01 for i in range(20001)] + [i / 1000 for i in range(-5000, 5000)])


def test_powers_of_two_and_their_neighbours_read_as_repr():
    """At a power of two the interval below is half the one above: the 3/4 case."""
    powers = [2.0 ** e for e in range(-1074, 1024)]
    assert_as_repr(powers + [-p for p in powers]
                   + [np.nextafter(p, np.inf) for p in powers[:-1]]
                   + [np.nextafter(p, 0.0) for p in powers])


def test_subnormals_integers_and_short_decimals_read_as_repr():
    assert_as_repr(np.arange(1, 100_000, dtype=np.uint64).view(np.float64))   # subnormals
    assert_as_repr([float(i) for i in range(-20000, 20000)]
                   + [float(10 ** i) for i in range(309)]
                   + [float(2 ** 53 + i) for i in range(-50, 50)])
    assert_as_repr([float(f"{d}e{x}") for d in (1, 2, 5, 9, 12, 25, 123, 999)
                    for x in range(-325, 309)])


def test_the_special_values_and_the_layout_switches_read_as_repr():
    assert_as_repr([0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, 2.2250738585072014e-308,
                    2.225073858507201e-308, 1.7976931348623157e308, 1e-5, 1e-4, 0.0001234,
                    1e15, 1e16, 1234567890123456.0, 12345678901234567.0, 9007199254740993.0])


def test_rows_are_separated_and_ended_as_the_csv_module_writes_them():
    rows = np.array([[0.0, 1.5, -2.0], [0.01, 1e-300, 3.0]])
    assert csvformat.rows_text(rows) == csvformat.csv_text(rows.tolist()).encode() \
        == b"0.0,1.5,-2.0\r\n0.01,1e-300,3.0\r\n"
    assert csvformat.rows_text(np.empty((0, 3))) == b""


def test_the_powers_table_is_exact():
    """The generator checks the C code's exponent shortcuts over every exponent a double
    has, and each g(k) against its definition; 617 powers, two words each."""
    header = csvformat.powers_header()
    assert header.count("ULL,") == 2 * (csvformat.K_MAX - csvformat.K_MIN + 1)
    assert "0x4000000000000000ULL,\n    0x0000000000000001ULL," in header   # g(0) = 2^125 + 1
