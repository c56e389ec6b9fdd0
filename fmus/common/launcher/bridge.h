/* The launchers' fast path into our Python slaves (bridge.c), for FMI 2.0 and 3.0 alike:
 * value references are unsigned int (fmi2ValueReference, fmi3ValueReference), values
 * double, and a status is the number both standards give it (0 OK, 2 Discard, 3 Error). */
#ifndef HELI_BRIDGE_H
#define HELI_BRIDGE_H
#include <stddef.h>

enum { BRIDGE_OK = 0, BRIDGE_DISCARD = 2, BRIDGE_ERROR = 3 };

typedef struct Bridge Bridge;
/* How the bridge hands a message to the host's FMI logger (the launcher's adapter). */
typedef void BridgeLogger(void *context, int status, const char *category, const char *text);

/* Resolve the Python C API the bridge uses (lookup: dlsym on the process); 0 if absent. */
int bridge_resolve(void *(*lookup)(const char *));
/* After pythonfmu's instantiate on this thread: the new slave of the FMU's entry module,
 * or NULL (then every call goes to pythonfmu). */
Bridge *bridge_attach(const char *module, BridgeLogger *logger, void *context, int logging);
/* After a reset, which makes a new slave: b on that slave, or NULL (b freed: every call
 * goes to pythonfmu) if none could be taken; NULL for NULL. */
Bridge *bridge_reattach(Bridge *b);
void bridge_free(Bridge *b);
void bridge_set_logging(Bridge *b, int on);

int bridge_do_step(Bridge *b, double t, double h);
/* 1 and *status when served here, 0 when the call is pythonfmu's. */
int bridge_get_real(Bridge *b, const unsigned int vr[], size_t n, double value[], int *status);
int bridge_set_real(Bridge *b, const unsigned int vr[], size_t n, const double value[],
                    int *status);
/* Model exchange (the FMI 2.0 launcher; pythonfmu 0.7 has none): the slave's exchange_*
 * methods (fmus/common/facade.py), each returning a status: a time or flag in or out, a
 * vector of n values in or out (a vector of another length is an error). */
int bridge_call_real(Bridge *b, const char *method, double value);
int bridge_call_flag(Bridge *b, const char *method, int *flag);
int bridge_set_vector(Bridge *b, const char *method, const double value[], size_t n);
int bridge_get_vector(Bridge *b, const char *method, double value[], size_t n);
double bridge_last_successful_time(const Bridge *b);
int bridge_terminated(const Bridge *b);
#endif
