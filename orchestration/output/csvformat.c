/* results.csv's text of a block of doubles: each value as Python's repr of a float writes
 * it (the shortest decimal that reads back as the same double, the closest to it where
 * several are as short, laid out as repr lays it out), ',' between values and "\r\n"
 * after each row, as Python's csv module writes them. So the compiled loop's rows read
 * the same, byte for byte, as rows recorded one by one (tested against repr).
 *
 * The shortest decimal comes from the Schubfach algorithm (R. Giulietti, "The Schubfach
 * way to render doubles", 2020-2021): the interval of reals that round to the double is
 * scaled by a 126-bit power of ten, g(k), and the decimal of the fewest digits inside it
 * read off directly. The table of g(k) is generated when this file is compiled
 * (csvformat.py writes csvformat_powers.h from exact integers). No Python, no locale, no
 * lock: safe from any thread, the GIL released (ctypes.CDLL). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "csvformat_powers.h"   /* K_MIN, K_MAX and G[]: g1, g0 of k = K_MIN .. K_MAX */

#define Q_MIN (-1074)           /* a double is c 2^q, c < 2^53, q >= Q_MIN */
#define C_MIN (1ULL << 52)
#define MASK63 0x7fffffffffffffffULL

static uint64_t multiply_high(uint64_t a, uint64_t b)
{
#ifdef __SIZEOF_INT128__
    return (uint64_t)(((unsigned __int128)a * b) >> 64);
#else
    uint64_t a0 = a & 0xffffffffULL, a1 = a >> 32, b0 = b & 0xffffffffULL, b1 = b >> 32;
    uint64_t low = a0 * b0, mid1 = a1 * b0, mid2 = a0 * b1;
    uint64_t carry = ((low >> 32) + (mid1 & 0xffffffffULL) + (mid2 & 0xffffffffULL)) >> 32;
    return a1 * b1 + (mid1 >> 32) + (mid2 >> 32) + carry;
#endif
}

/* floor(q log10 2), floor(log10(3/4 2^q)), floor(e log2 10), for the exponents a double
 * has (checked exhaustively by the generator). */
static int flog10pow2(int q) { return (int)(((int64_t)q * 661971961083LL) >> 41); }
static int flog10_three_quarters_pow2(int q)
{
    return (int)(((int64_t)q * 661971961083LL - 274743187321LL) >> 41);
}
static int flog2pow10(int e) { return (int)(((int64_t)e * 913124641741LL) >> 38); }

/* Round to odd of g cp / 2^127 (g = g1 2^63 + g0): the scaled bound, its lowest bit set
 * where the division was not exact. */
static uint64_t round_odd(uint64_t g1, uint64_t g0, uint64_t cp)
{
    uint64_t x1 = multiply_high(g0, cp);
    uint64_t y0 = g1 * cp;
    uint64_t y1 = multiply_high(g1, cp);
    uint64_t z = (y0 >> 1) + x1;
    uint64_t vbp = y1 + (z >> 63);
    return vbp | (((z & MASK63) + MASK63) >> 63);
}

/* The shortest decimal f 10^e inside the rounding interval of c 2^q. */
static void shortest(int q, uint64_t c, uint64_t *f, int *e)
{
    uint64_t out = c & 1;                /* an odd c: the interval's ends are not in it */
    uint64_t cb = c << 2, cbr = cb + 2, cbl;
    int k;
    if (c != C_MIN || q == Q_MIN) {
        cbl = cb - 2;
        k = flog10pow2(q);
    } else {                             /* at a power of two the interval below is half */
        cbl = cb - 1;
        k = flog10_three_quarters_pow2(q);
    }
    int h = q + flog2pow10(-k) + 2;
    uint64_t g1 = G[2 * (k - K_MIN)], g0 = G[2 * (k - K_MIN) + 1];
    uint64_t vb = round_odd(g1, g0, cb << h);
    uint64_t vbl = round_odd(g1, g0, cbl << h);
    uint64_t vbr = round_odd(g1, g0, cbr << h);
    uint64_t s = vb >> 2;
    if (s >= 10) {                       /* one digit fewer, where just one of the two */
        uint64_t sp10 = s / 10 * 10, tp10 = sp10 + 10;   /* neighbours is inside (the */
                                         /* interval is under 10 units 10^k wide) */
        int upin = vbl + out <= sp10 << 2;
        int wpin = (tp10 << 2) + out <= vbr;
        if (upin != wpin) {
            *f = upin ? sp10 : tp10;
            *e = k;
            return;
        }
    }
    uint64_t t = s + 1;
    int uin = vbl + out <= s << 2;
    int win = (t << 2) + out <= vbr;
    *e = k;
    if (uin != win) {
        *f = uin ? s : t;
        return;
    }
    int64_t cmp = (int64_t)(vb - ((s + t) << 1));   /* both inside: the closer, ties even */
    *f = (cmp < 0 || (cmp == 0 && (s & 1) == 0)) ? s : t;
}

/* One value's text at p, as repr(float) writes it; returns the end. */
static char *format_double(double v, char *p)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    uint64_t t = bits & (C_MIN - 1);
    int bq = (int)((bits >> 52) & 0x7ff);
    if (bq == 0x7ff) {
        const char *text = t ? "nan" : (bits >> 63) ? "-inf" : "inf";
        size_t n = strlen(text);
        memcpy(p, text, n);
        return p + n;
    }
    if (bits >> 63) *p++ = '-';
    uint64_t f;
    int e;
    if (bq != 0) {
        int mq = -Q_MIN + 1 - bq;        /* v = c 2^-mq */
        uint64_t c = C_MIN | t;
        if (0 < mq && mq < 53 && ((c >> mq) << mq) == c) {
            f = c >> mq;                 /* an integer below 2^53: its own digits */
            e = 0;
        } else {
            shortest(-mq, c, &f, &e);
        }
    } else if (t != 0) {                 /* subnormal */
        shortest(Q_MIN, t, &f, &e);
    } else {
        memcpy(p, "0.0", 3);
        return p + 3;
    }
    while (f % 10 == 0) {                /* the digits, without trailing zeros */
        f /= 10;
        e++;
    }
    char digits[20];
    int n = 0;
    for (uint64_t x = f; x; x /= 10) digits[n++] = (char)('0' + x % 10);
    for (int i = 0; i < n / 2; i++) {
        char swap = digits[i];
        digits[i] = digits[n - 1 - i];
        digits[n - 1 - i] = swap;
    }
    int point = n + e;                   /* v = 0.digits 10^point */
    if (point <= -4 || point > 16) {     /* repr's exponent form: d[.ddd]e+XX */
        *p++ = digits[0];
        if (n > 1) {
            *p++ = '.';
            memcpy(p, digits + 1, (size_t)(n - 1));
            p += n - 1;
        }
        int x = point - 1;
        *p++ = 'e';
        *p++ = x < 0 ? '-' : '+';
        if (x < 0) x = -x;
        if (x >= 100) *p++ = (char)('0' + x / 100);
        *p++ = (char)('0' + x / 10 % 10);
        *p++ = (char)('0' + x % 10);
    } else if (point <= 0) {             /* 0.000ddd */
        *p++ = '0';
        *p++ = '.';
        memset(p, '0', (size_t)-point);
        p += -point;
        memcpy(p, digits, (size_t)n);
        p += n;
    } else if (point < n) {              /* dd.ddd */
        memcpy(p, digits, (size_t)point);
        p += point;
        *p++ = '.';
        memcpy(p, digits + point, (size_t)(n - point));
        p += n - point;
    } else {                             /* ddd00.0 */
        memcpy(p, digits, (size_t)n);
        p += n;
        memset(p, '0', (size_t)(point - n));
        p += point - n;
        *p++ = '.';
        *p++ = '0';
    }
    return p;
}

/* The most one value takes: repr of a double is at most 24 characters
 * ("-2.2250738585072014e-308"), and one separator. */
size_t csv_bound(long rows, long columns) { return (size_t)rows * ((size_t)columns * 25 + 2); }

/* Writes the rows' text at out (csv_bound bytes at least); returns its length. */
size_t csv_rows(const double *values, long rows, long columns, char *out)
{
    char *p = out;
    for (long r = 0; r < rows; r++) {
        for (long c = 0; c < columns; c++) {
            p = format_double(values[r * columns + c], p);
            if (c + 1 < columns) *p++ = ',';
        }
        *p++ = '\r';
        *p++ = '\n';
    }
    return (size_t)(p - out);
}
