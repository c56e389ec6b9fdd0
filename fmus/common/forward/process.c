/* The system side of a binary in front of another (process.h). POSIX, and for the
 * Windows build of the FMU server the pipes and the mapping in Win32 terms. */
#ifndef _WIN32
#define _GNU_SOURCE                         /* dladdr, pipe2 */
#endif
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "process.h"

#ifdef _WIN32
#include <io.h>
#include <windows.h>
#define read_fd(fd, p, n) _read(fd, p, (unsigned)(n))
#define write_fd(fd, p, n) _write(fd, p, (unsigned)(n))
#else
#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#define read_fd read
#define write_fd write
#endif

int forward_write_all(int fd, const void *data, size_t n)
{
    const char *at = data;
    while (n) {
        long put = (long)write_fd(fd, at, n);
        if (put < 0 && errno == EINTR) continue;     /* a signal, not the end */
        if (put <= 0) return 0;
        at += put;
        n -= (size_t)put;
    }
    return 1;
}

int forward_read_all(int fd, void *data, size_t n, double timeout)
{
    char *at = data;
    while (n) {
#ifndef _WIN32
        if (timeout > 0) {                   /* a server that hangs fails the call */
            struct pollfd ready = {fd, POLLIN, 0};
            int got = poll(&ready, 1, (int)(timeout * 1000));
            if (got < 0 && errno == EINTR) continue;
            if (got == 0) return -1;
        }
#else
        (void)timeout;
#endif
        long got = (long)read_fd(fd, at, n);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) return 0;
        at += got;
        n -= (size_t)got;
    }
    return 1;
}

void *forward_map_shared(const char *path, size_t bytes)
{
    if (!path || !*path) return NULL;
#ifdef _WIN32
    HANDLE file = CreateFileA(path, GENERIC_READ | GENERIC_WRITE,
                              FILE_SHARE_READ | FILE_SHARE_WRITE | FILE_SHARE_DELETE, NULL,
                              OPEN_EXISTING, 0, NULL);
    if (file == INVALID_HANDLE_VALUE) return NULL;
    HANDLE map = CreateFileMappingA(file, NULL, PAGE_READWRITE, 0, 0, NULL);
    if (!map) return NULL;
    return MapViewOfFile(map, FILE_MAP_ALL_ACCESS, 0, 0, bytes);
#else
    int fd = open(path, O_RDWR);
    if (fd < 0) return NULL;
    void *at = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    return at == MAP_FAILED ? NULL : at;
#endif
}

#ifndef _WIN32
int forward_sibling(const void *address, const char *suffix, char *out, size_t size)
{
    Dl_info info;
    if (!dladdr((void *)address, &info) || !info.dli_fname) return 0;
    const char *slash = strrchr(info.dli_fname, '/');
    const char *dot = strrchr(slash ? slash : info.dli_fname, '.');
    int stem = dot ? (int)(dot - info.dli_fname) : (int)strlen(info.dli_fname);
    snprintf(out, size, "%.*s%s", stem, info.dli_fname, suffix);
    return 1;
}

int forward_spawn(Child *child, char *const argv[], char *const env[], int search)
{
    int to[2], from[2];
    if (pipe2(to, O_CLOEXEC)) return errno;
    if (pipe2(from, O_CLOEXEC)) {
        int error = errno;
        close(to[0]);
        close(to[1]);
        return error;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, to[0], 0);
    posix_spawn_file_actions_adddup2(&actions, from[1], 1);
    posix_spawn_file_actions_addclose(&actions, to[1]);
    posix_spawn_file_actions_addclose(&actions, from[0]);
    int spawned = (search ? posix_spawnp : posix_spawn)(&child->pid, argv[0], &actions, NULL,
                                                         argv, env);
    posix_spawn_file_actions_destroy(&actions);
    close(to[0]);
    close(from[1]);
    if (spawned != 0) {
        close(to[1]);
        close(from[0]);
        return spawned;
    }
    child->to = to[1];
    child->from = from[0];
    return 0;
}

int forward_end(pid_t pid, double grace)
{
    int status = 0;
    struct timespec pause = {0, 1000000};
    for (long i = 0; i < (long)(grace * 1000) && waitpid(pid, &status, WNOHANG) == 0; i++)
        nanosleep(&pause, NULL);
    if (waitpid(pid, &status, WNOHANG) == 0) {     /* (0: still running) */
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
    }
    return status;
}

void *forward_create_shared(char *template, size_t bytes)
{
    int fd = mkstemp(template);
    if (fd < 0) return NULL;
    void *at = ftruncate(fd, (off_t)bytes) == 0
        ? mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0) : MAP_FAILED;
    close(fd);
    if (at == MAP_FAILED) {
        unlink(template);
        return NULL;
    }
    return at;
}
#endif
