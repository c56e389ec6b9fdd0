/* Message text without the C library (no stdio, no string.h): see text.h.
 *
 * text_real writes a double as Python's repr does: the shortest decimal string that reads
 * back as the same double (Steele & White's free-format algorithm, in Burger & Dybvig's
 * formulation, on exact integers), in fixed notation for 1e-4 <= |x| < 1e16 and with an
 * exponent otherwise, as CPython's float_repr_style 'short' lays it out. */
#include <math.h>
#include <stdint.h>
#include "text.h"

void text_start(Text *t, char *buf, size_t size)
{
    t->buf = buf;
    t->size = size;
    t->len = 0;
    if (size) buf[0] = '\0';
}

static void text_char(Text *t, char c)
{
    if (t->len + 1 >= t->size) return;           /* truncated, still terminated */
    t->buf[t->len++] = c;
    t->buf[t->len] = '\0';
}

void text_add(Text *t, const char *s)
{
    for (; s && *s; s++) text_char(t, *s);
}

void text_unsigned(Text *t, unsigned long value)
{
    char digits[24];
    int n = 0;
    do {
        digits[n++] = (char)('0' + value % 10);
        value /= 10;
    } while (value);
    while (n) text_char(t, digits[--n]);
}

void text_int(Text *t, long value)
{
    if (value < 0) {
        text_char(t, '-');
        text_unsigned(t, 0ul - (unsigned long)value);
    } else {
        text_unsigned(t, (unsigned long)value);
    }
}

size_t text_length(const char *s)
{
    const volatile char *p = s;    /* volatile: or the compiler calls strlen */
    size_t n = 0;
    while (p[n]) n++;
    return n;
}

int text_equal(const char *a, const char *b)
{
    while (*a && *a == *b) a++, b++;
    return *a == *b;
}

int text_starts_with(const char *s, const char *prefix)
{
    while (*prefix && *s == *prefix) s++, prefix++;
    return *prefix == '\0';
}

void copy_bytes(void *to, const void *from, size_t n)
{
    /* volatile: or the compiler makes this loop a call of memcpy */
    volatile unsigned char *d = to;
    const unsigned char *s = from;
    while (n--) *d++ = *s++;
}

/* -- exact integers, enough for a double's digits (< 2^1140) --------------------------- */

#define LIMBS 40
typedef struct { int n; uint32_t d[LIMBS]; } Big;     /* little-endian, no leading zeros */

static void big_set(Big *a, uint64_t v)
{
    a->n = 0;
    while (v) {
        a->d[a->n++] = (uint32_t)v;
        v >>= 32;
    }
}

static void big_mul_small(Big *a, uint32_t m)
{
    uint64_t carry = 0;
    for (int i = 0; i < a->n; i++) {
        uint64_t p = (uint64_t)a->d[i] * m + carry;
        a->d[i] = (uint32_t)p;
        carry = p >> 32;
    }
    if (carry) a->d[a->n++] = (uint32_t)carry;
}

static void big_shift_left(Big *a, int bits)
{
    volatile uint32_t *limbs = a->d;    /* volatile: or the compiler calls memmove */
    for (; bits >= 32 && a->n; bits -= 32) {
        for (int i = a->n; i > 0; i--) limbs[i] = limbs[i - 1];
        a->d[0] = 0;
        a->n++;
    }
    if (bits > 0 && bits < 32) big_mul_small(a, (uint32_t)1 << bits);
}

static void big_add(Big *sum, const Big *a, const Big *b)
{
    uint64_t carry = 0;
    int n = a->n > b->n ? a->n : b->n;
    for (int i = 0; i < n; i++) {
        uint64_t x = carry + (i < a->n ? a->d[i] : 0) + (i < b->n ? b->d[i] : 0);
        sum->d[i] = (uint32_t)x;
        carry = x >> 32;
    }
    sum->n = n;
    if (carry) sum->d[sum->n++] = (uint32_t)carry;
}

static int big_compare(const Big *a, const Big *b)
{
    if (a->n != b->n) return a->n < b->n ? -1 : 1;
    for (int i = a->n - 1; i >= 0; i--)
        if (a->d[i] != b->d[i]) return a->d[i] < b->d[i] ? -1 : 1;
    return 0;
}

static void big_subtract(Big *a, const Big *b)     /* a -= b, a >= b */
{
    int64_t borrow = 0;
    for (int i = 0; i < a->n; i++) {
        int64_t x = (int64_t)a->d[i] - (i < b->n ? b->d[i] : 0) - borrow;
        borrow = x < 0;
        a->d[i] = (uint32_t)(x + (borrow ? ((int64_t)1 << 32) : 0));
    }
    while (a->n && a->d[a->n - 1] == 0) a->n--;
}

static void big_times_ten(Big *a, Big *b, Big *c)
{
    big_mul_small(a, 10);
    big_mul_small(b, 10);
    big_mul_small(c, 10);
}

/* The shortest digits of v > 0 (finite) that read back as v; v = 0.DIGITS x 10^decpt. */
static int shortest_digits(double v, char *digits, int *decpt)
{
    union { double d; uint64_t u; } bits;
    bits.d = v;
    int biased = (int)((bits.u >> 52) & 0x7ff);
    uint64_t f = bits.u & ((1ull << 52) - 1);
    int e = -1074;
    if (biased) {
        f |= 1ull << 52;
        e = biased - 1075;
    }
    int even = (f & 1) == 0;
    int closer_below = biased > 1 && f == (1ull << 52);   /* the gap below is half the one above */
    Big r, s, high, low, sum;
    /* v = r / s; the numbers that read back as v lie within (v - low/s, v + high/s) */
    big_set(&r, f);
    if (e >= 0) {
        big_shift_left(&r, e + 1 + closer_below);
        big_set(&s, 2u << closer_below);
        big_set(&high, 1);
        big_shift_left(&high, e + closer_below);
        big_set(&low, 1);
        big_shift_left(&low, e);
    } else {
        big_shift_left(&r, 1 + closer_below);
        big_set(&s, 1);
        big_shift_left(&s, 1 - e + closer_below);
        big_set(&high, 1u << closer_below);
        big_set(&low, 1);
    }
    int k = (int)ceil(log10(v) - 1e-10);                 /* an estimate, corrected below */
    for (int i = 0; i < k; i++) big_mul_small(&s, 10);
    for (int i = 0; i < -k; i++) big_times_ten(&r, &high, &low);
    for (;;) {                                           /* (r + high) / s must be < 1 */
        big_add(&sum, &r, &high);
        int c = big_compare(&sum, &s);
        if (!(even ? c >= 0 : c > 0)) break;
        big_mul_small(&s, 10);
        k++;
    }
    for (;;) {                                           /* ... and >= 1/10 */
        big_add(&sum, &r, &high);
        big_mul_small(&sum, 10);
        int c = big_compare(&sum, &s);
        if (!(even ? c < 0 : c <= 0)) break;
        big_times_ten(&r, &high, &low);
        k--;
    }
    int n = 0;
    for (;;) {
        big_times_ten(&r, &high, &low);
        int d = 0;
        while (big_compare(&r, &s) >= 0) {
            big_subtract(&r, &s);
            d++;
        }
        int c_low = big_compare(&r, &low);
        big_add(&sum, &r, &high);
        int c_high = big_compare(&sum, &s);
        int stop_low = even ? c_low <= 0 : c_low < 0;
        int stop_high = even ? c_high >= 0 : c_high > 0;
        if (!stop_low && !stop_high && n < 20) {
            digits[n++] = (char)('0' + d);
            continue;
        }
        if (stop_low && stop_high) {                     /* both round back: the nearer */
            big_add(&sum, &r, &r);
            int c = big_compare(&sum, &s);
            if (c > 0 || (c == 0 && (d & 1))) d++;
        } else if (stop_high) {
            d++;
        }
        digits[n++] = (char)('0' + d);
        break;
    }
    *decpt = k;
    return n;
}

static void text_zeros(Text *t, int n)
{
    while (n-- > 0) text_char(t, '0');
}

void text_real(Text *t, double value)
{
    char digits[24];
    int decpt;
    union { double d; uint64_t u; } bits;
    bits.d = value;
    if (isnan(value)) { text_add(t, "nan"); return; }
    if (bits.u >> 63) {
        text_char(t, '-');
        value = -value;
    }
    if (isinf(value)) { text_add(t, "inf"); return; }
    if (value == 0.0) { text_add(t, "0.0"); return; }
    int n = shortest_digits(value, digits, &decpt);
    if (decpt > 16 || decpt < -3) {                      /* 1.5e+16, 1e-05 */
        text_char(t, digits[0]);
        if (n > 1) {
            text_char(t, '.');
            for (int i = 1; i < n; i++) text_char(t, digits[i]);
        }
        int exponent = decpt - 1;
        text_char(t, 'e');
        text_char(t, exponent < 0 ? '-' : '+');
        if (exponent < 0) exponent = -exponent;
        if (exponent < 10) text_char(t, '0');
        text_int(t, exponent);
    } else if (decpt <= 0) {                             /* 0.0025 */
        text_add(t, "0.");
        text_zeros(t, -decpt);
        for (int i = 0; i < n; i++) text_char(t, digits[i]);
    } else if (decpt >= n) {                             /* 2500.0 */
        for (int i = 0; i < n; i++) text_char(t, digits[i]);
        text_zeros(t, decpt - n);
        text_add(t, ".0");
    } else {                                             /* 2.5 */
        for (int i = 0; i < n; i++) {
            if (i == decpt) text_char(t, '.');
            text_char(t, digits[i]);
        }
    }
}
