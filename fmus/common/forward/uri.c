/* Resource locations (uri.h). Plain C99 that calls nothing of the C library: compiled
 * into the native FMUs for every platform we build (zig), whose binaries import libm
 * alone (tests/building/test_native_sources.py), and into the launcher and the server. */
#include <stddef.h>
#include "uri.h"

static int starts_with(const char *s, const char *prefix)
{
    while (*prefix)
        if (*s++ != *prefix++) return 0;
    return 1;
}

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

int uri_is_file_uri(const char *uri) { return uri && starts_with(uri, "file:"); }

const char *uri_path_part(const char *uri)
{
    const char *p = uri;
    if (!uri) return NULL;
    if (uri_is_file_uri(p)) {
        p += 5;
        if (starts_with(p, "//")) {
            p += 2;
            if (starts_with(p, "localhost/")) p += 9;
            else if (*p != '/') return NULL;          /* a remote host */
        }
        return p;
    }
    /* a scheme is what comes before "://" in the first segment (a path may hold "://") */
    for (const char *q = p; *q && *q != '/'; q++)
        if (q[0] == ':' && q[1] == '/' && q[2] == '/') return NULL;   /* http:// and the like */
    return p;
}

int uri_local_path(const char *uri, char *out, size_t size)
{
    const char *p = uri_path_part(uri);
    size_t n = 0;
    if (!p || !*p || size == 0) return 0;
    for (; *p && n + 1 < size; p++) {
        int high = p[0] == '%' ? hex_digit(p[1]) : -1;
        int low = high >= 0 ? hex_digit(p[2]) : -1;
        if (high >= 0 && low >= 0) {
            out[n++] = (char)(high * 16 + low);       /* percent-encoded, as URIs are */
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
    return *p == '\0' && out[0] == '/';
}
