/* Resource locations (uri.h). Plain C99 with no system headers beyond the C library:
 * compiled into FMUs for every platform we build (zig), the launcher and the server. */
#include <stdio.h>
#include <string.h>
#include "uri.h"

static int starts_with(const char *s, const char *prefix)
{
    return strncmp(s, prefix, strlen(prefix)) == 0;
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
        unsigned hex;
        if (p[0] == '%' && p[1] && p[2] && sscanf(p + 1, "%2x", &hex) == 1) {
            out[n++] = (char)hex;                     /* percent-encoded, as URIs are */
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
    return *p == '\0' && out[0] == '/';
}
