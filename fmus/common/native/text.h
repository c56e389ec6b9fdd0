/* Message text for the FMI logger without the C library: a bounded string builder and
 * numbers written as Python writes them (repr), so that a native block's error message
 * reads, letter for letter, like its Python FMU's (fmus/common/slave.py, model.py). */
#ifndef HELI_TEXT_H
#define HELI_TEXT_H

#include <stddef.h>

/* Not exported from the FMU's binary: only the fmi2 functions are (two blocks in one
 * process, loaded RTLD_GLOBAL, must not bind each other's model_step or blocks). */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    char *buf;        /* always NUL-terminated */
    size_t size;      /* capacity of buf, NUL included */
    size_t len;
} Text;

void text_start(Text *t, char *buf, size_t size);
void text_add(Text *t, const char *s);
void text_int(Text *t, long value);           /* as Python's repr(int) */
void text_unsigned(Text *t, unsigned long value);
void text_real(Text *t, double value);        /* as Python's repr(float): shortest round trip */

size_t text_length(const char *s);
int text_equal(const char *a, const char *b);
int text_starts_with(const char *s, const char *prefix);
void copy_bytes(void *to, const void *from, size_t n);   /* memcpy, without libc */

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
