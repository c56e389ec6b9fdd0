/* What a binary in front of another needs of the system, written once: where this
 * library lies (its sibling files name the binary behind it), pipes read and written
 * whole, a child process started on two pipes and ended, and a file mapped by both ends
 * of a shared-memory channel. The launcher (python_host.c), the out-of-process proxy
 * (proxy.c) and its server (server.c, also built for Windows: pipes and mapping only)
 * use it. */
#ifndef HELI_FORWARD_PROCESS_H
#define HELI_FORWARD_PROCESS_H
#include <stddef.h>
#ifndef _WIN32
#include <sys/types.h>
#endif

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)        /* (the binaries export their FMI functions only) */
#endif

/* Write n bytes: 1, or 0 if the other end is gone. */
int forward_write_all(int fd, const void *data, size_t n);
/* Read n bytes: 1, 0 if the other end is gone, -1 if none came within timeout seconds
 * (timeout <= 0: wait for ever; Windows always waits). */
int forward_read_all(int fd, void *data, size_t n, double timeout);
/* Map `bytes` of an existing file shared with another process; NULL if it cannot be. */
void *forward_map_shared(const char *path, size_t bytes);

#ifndef _WIN32
/* The file next to the library that holds `address` (a function of ours): its path with
 * the extension (.so) replaced by `suffix`; 0 if the library cannot be found (dladdr). */
int forward_sibling(const void *address, const char *suffix, char *out, size_t size);

/* A child process whose stdin and stdout are pipes to us (close-on-exec here, so another
 * thread's child does not hold them open). */
typedef struct {
    pid_t pid;
    int to, from;                      /* its stdin, its stdout */
} Child;
/* Start argv[0] (looked up on the PATH if `search`) with env: 0, or the errno. */
int forward_spawn(Child *child, char *const argv[], char *const env[], int search);
/* Wait for the child to exit, `grace` seconds at most, then kill it; its wait status. */
int forward_end(pid_t pid, double grace);
/* A new file of `bytes` from `template` (mkstemp's XXXXXX, rewritten), mapped shared;
 * NULL (and no file left) if it cannot be made. */
void *forward_create_shared(char *template, size_t bytes);
#endif

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif
#endif
