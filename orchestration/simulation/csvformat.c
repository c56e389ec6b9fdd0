/* results.csv's text of a block of doubles, for the CSV writer (csvwriter.py): each value
 * as CPython's own repr of a float gives it (PyOS_double_to_string with 'r' and
 * Py_DTSF_ADD_DOT_0, the call float.__repr__ makes), so the text is the same by
 * construction; ',' between values and "\r\n" after each row, as Python's csv module writes
 * them. The Python functions are those of the interpreter that loads this library (with
 * ctypes.PyDLL, the GIL held: PyMem_Free needs it); the library links against nothing. */
#include <stddef.h>
#include <string.h>

extern char *PyOS_double_to_string(double value, char format_code, int precision, int flags,
                                   int *type);
extern void PyMem_Free(void *p);

#define ADD_DOT_0 0x02     /* Py_DTSF_ADD_DOT_0 */

/* The most one value takes: repr of a double is at most 24 characters ("-2.2250738585072014e-308"
 * is 24), and one separator. */
size_t csv_bound(long rows, long columns) { return (size_t)rows * ((size_t)columns * 25 + 2); }

/* Writes the rows' text at out (csv_bound bytes at least); returns its length, or 0 if
 * Python failed to format a value (out of memory). */
size_t csv_rows(const double *values, long rows, long columns, char *out)
{
    char *p = out;
    for (long r = 0; r < rows; r++) {
        for (long c = 0; c < columns; c++) {
            char *text = PyOS_double_to_string(values[r * columns + c], 'r', 0, ADD_DOT_0, NULL);
            if (text == NULL)
                return 0;
            size_t n = strlen(text);
            memcpy(p, text, n);
            p += n;
            PyMem_Free(text);
            if (c + 1 < columns)
                *p++ = ',';
        }
        *p++ = '\r';
        *p++ = '\n';
    }
    return (size_t)(p - out);
}
