/* What the test hosts (host.c, threads.c) share: the FMI logger they give every instance,
 * the loading of an FMU binary (dlopen; LoadLibrary on Windows) and the lookup of an FMI
 * function in it. */
#ifndef HELI_HARNESS_H
#define HELI_HARNESS_H
#ifdef _WIN32
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <dlfcn.h>
#endif
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

/* Every message on stderr: [category] instance (status N): text */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s (status %d): ", category ? category : "", instance ? instance : "?",
            (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

/* The binary at `path`, loaded (its symbols for this caller only), or NULL: then
 * library_error() says why. */
static inline void *library_open(const char *path)
{
#ifdef _WIN32
    return (void *)LoadLibraryA(path);
#else
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
#endif
}

/* Why the last library_open failed. */
static inline const char *library_error(void)
{
#ifdef _WIN32
    static char text[512];
    DWORD code = GetLastError();
    if (!FormatMessageA(FORMAT_MESSAGE_FROM_SYSTEM | FORMAT_MESSAGE_IGNORE_INSERTS, NULL, code,
                        0, text, sizeof text, NULL))
        snprintf(text, sizeof text, "error %lu", (unsigned long)code);
    text[strcspn(text, "\r\n")] = '\0';
    return text;
#else
    return dlerror();
#endif
}

static inline void *library_symbol(void *lib, const char *name)
{
#ifdef _WIN32
    return (void *)GetProcAddress((HMODULE)lib, name);
#else
    return dlsym(lib, name);
#endif
}

/* The function `name` of the binary `lib` (named `what` in the message); exit 1 if absent. */
static void *fmi_function(void *lib, const char *what, const char *name)
{
    void *function = library_symbol(lib, name);
    if (!function) {
        fprintf(stderr, "host: %s: the binary has no %s\n", what, name);
        exit(1);
    }
    return function;
}
#endif
