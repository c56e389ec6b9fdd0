/* The launcher's fast path into our Python slaves (bridge.c). */
#ifndef HELI_BRIDGE_H
#define HELI_BRIDGE_H
#include <stddef.h>
#include "fmi2Functions.h"

typedef struct Bridge Bridge;

/* Resolve the Python C API the bridge uses (lookup: dlsym on the process); 0 if absent. */
int bridge_resolve(void *(*lookup)(const char *));
/* After pythonfmu's fmi2Instantiate on this thread: the new slave of the FMU's entry
 * module, or NULL (then every call goes to pythonfmu). */
Bridge *bridge_attach(const char *module, fmi2String name, const fmi2CallbackFunctions *cb,
                      int logging);
/* After fmi2Reset, which makes a new slave; 0 if none could be taken. */
int bridge_reattach(Bridge *b);
void bridge_free(Bridge *b);
void bridge_set_logging(Bridge *b, int on);

fmi2Status bridge_do_step(Bridge *b, double t, double h);
/* 1 and *status when served here, 0 when the call is pythonfmu's. */
int bridge_get_real(Bridge *b, const fmi2ValueReference vr[], size_t n, fmi2Real value[],
                    fmi2Status *status);
int bridge_set_real(Bridge *b, const fmi2ValueReference vr[], size_t n, const fmi2Real value[],
                    fmi2Status *status);
double bridge_last_successful_time(const Bridge *b);
int bridge_terminated(const Bridge *b);
#endif
