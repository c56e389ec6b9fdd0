/* What the test hosts (host.c, threads.c) share: the FMI logger they give every instance,
 * and the lookup of an FMI function in a loaded FMU binary. */
#ifndef HELI_HARNESS_H
#define HELI_HARNESS_H
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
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

/* The function `name` of the binary `lib` (named `what` in the message); exit 1 if absent. */
static void *fmi_function(void *lib, const char *what, const char *name)
{
    void *function = dlsym(lib, name);
    if (!function) {
        fprintf(stderr, "host: %s: the binary has no %s\n", what, name);
        exit(1);
    }
    return function;
}
#endif
