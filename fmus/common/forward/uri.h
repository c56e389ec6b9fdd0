/* Resource locations, read once for every binary of ours that is handed one: the
 * launchers in front of pythonfmu (python_host.c), the native blocks (instance.c) and the
 * FMU server that passes it on to a Windows binary (server.c). FMI 2.0 gives a URI,
 * FMI 3.0 a path; hosts give either, so both are taken everywhere. */
#ifndef HELI_FORWARD_URI_H
#define HELI_FORWARD_URI_H
#include <stddef.h>

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)        /* (a native FMU exports its FMI functions only) */
#endif

/* The path part of a location: after "file:" and an empty or "localhost" authority
 * (file:/p, file:///p, file://localhost/p -> /p), the location itself if it names no
 * scheme; NULL for another host (file://h/p) or another scheme (http://...). Not decoded. */
const char *uri_path_part(const char *uri);
/* 1 if the location starts with "file:" (a URI, not a bare path). */
int uri_is_file_uri(const char *uri);
/* The local absolute path of a location, %XX decoded, into out; 0 if it is none (or does
 * not fit). */
int uri_local_path(const char *uri, char *out, size_t size);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif
#endif
