/* The FMU binary of our FMI 3.0 Python FMUs on Linux: a launcher in front of pythonfmu3's.
 *
 * pythonfmu3 0.3.4 has pythonfmu 0.7's design and its defects (see launcher.c): its binary
 * does not link libpython, so a C host cannot load it; it starts and finalises its own
 * interpreter and keeps it in a static shared_ptr; it takes a new Python thread state on
 * every call from a thread Python does not know; and it returns fmi3Fatal for every Python
 * exception, which by FMI 3.0 means the FMU can no longer be used at all. The remedies are
 * the FMI 2.0 launcher's, shared with it in python_host.c: libpython loaded if the host
 * has none, the interpreter started here, one thread state per calling thread, unloading
 * that neither runs code of an unmapped library nor frees the keeper twice. An exception
 * is one instance's bad input or parameter (fmus/common/slave3.py keeps that instance's
 * objects alive through pythonfmu3's releases), so it is returned as fmi3Error: the
 * instance can be reset, set to a saved state or freed, the others go on.
 *
 * The calls of every communication point (fmi3DoStep, fmi3GetFloat64, fmi3SetFloat64)
 * take the FMI 2.0 launcher's fast path into the Python slave (bridge.c); pythonfmu3's
 * binary beside this one (<identifier>.pythonfmu.so) gets every other call. Its fmi3DoStep
 * leaves eventHandlingNeeded and earlyReturn unwritten; they are written here (false).
 * Co-simulation is offered without event mode (the blocks have no events); model exchange
 * where the modelDescription declares it (a block with continuous states: the plant),
 * its calls forwarded to pythonfmu3's (fmus/common/slave3.py BlockExchange3 answers
 * them); scheduled execution is refused. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fmi3Functions.h"
#include "bridge.h"
#include "python_host.h"
#include "uri.h"               /* (../forward) */
#include "fmi3_calls.h"

/* -- pythonfmu3's binary: the FMI functions we forward to (passthrough.h) ----------------- */

#define STANDARD fmi3
#define INNER_FUNCTIONS(X) FMI3_ALL(X)
#include "passthrough.h"

static void report(fmi3InstanceEnvironment env, fmi3LogMessageCallback log, fmi3String name,
                   const char *fmt, ...)
{
    char text[1024];
    int n = snprintf(text, sizeof text, "%.200s: ", name ? name : "FMU");
    va_list args;
    va_start(args, fmt);
    vsnprintf(text + n, sizeof text - (size_t)n, fmt, args);
    va_end(args);
    if (log) log(env, fmi3Error, "logStatusError", text);
    else fprintf(stderr, "%s\n", text);
}

/* -- the FMI 3.0 functions ----------------------------------------------------------------- */

/* What the host holds: pythonfmu3's instance, and the host's logger, which hears the
 * instance's errors as fmi3Error (pythonfmu3 logs them as fmi3Fatal), in the words of
 * the exception (host_clean_message). */
typedef struct {
    fmi3Instance inner;
    Bridge *bridge;          /* NULL: every call goes to pythonfmu3 */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int exchange;            /* instantiated for model exchange */
    int event_mode;          /* model exchange: in event mode (else continuous-time) */
    char name[256];
} Instance;

#define INNER(c) (((Instance *)(c))->inner)

static void relabel(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message)
{
    const Instance *instance = env;
    char text[2048];
    if (status == fmi3Fatal) {
        status = fmi3Error;
        category = "logStatusError";
    }
    host_clean_message(message, text, sizeof text);
    instance->log(instance->env, status, category, text);
}

/* The fast path's messages to the host's logger. */
static void log_to_host(void *context, int status, const char *category, const char *text)
{
    const Instance *instance = context;
    if (instance->log) instance->log(instance->env, (fmi3Status)status, category, text);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

/* What instantiating either interface takes: the resource path checked, the Python host
 * prepared, pythonfmu3's instance made by `make` (given the checked path and our
 * instance, whose relabel() is the logger it gets), the fast path attached. */
typedef fmi3Instance Make(const char *path, Instance *instance, const void *args);
static Make make_model_exchange;

static fmi3Instance instantiate(const char *call, fmi3String name, fmi3String resourcePath,
                                fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                fmi3Boolean loggingOn, Make *make, const void *args)
{
    char path[PATH_MAX], check[PATH_MAX + 32], error[PATH_MAX + 256], module[256];
    if (!uri_local_path(resourcePath, path, sizeof path)) {
        report(env, log, name, "%s: resource path '%s' is not an absolute path (or a local "
               "file URI)", call, resourcePath ? resourcePath : "(null)");
        return NULL;
    }
    snprintf(check, sizeof check, "%s/slavemodule.txt", path);
    if (access(check, R_OK) != 0 || !host_entry_module(path, module, sizeof module)) {
        report(env, log, name, "%s: resource path '%s' does not hold this FMU's resources "
               "(no slavemodule.txt)", call, resourcePath);
        return NULL;
    }
    if (!host_prepare(load_functions, error, sizeof error)) {
        report(env, log, name, "%s: %s", call, error);
        return NULL;
    }
    host_attach_thread();
    Instance *instance = calloc(1, sizeof *instance);
    if (!instance) {
        report(env, log, name, "%s: out of memory", call);
        return NULL;
    }
    instance->env = env;
    instance->log = log;
    instance->exchange = make == make_model_exchange;
    snprintf(instance->name, sizeof instance->name, "%s", name ? name : "");
    instance->inner = make(path, instance, args);
    if (!instance->inner) {
        free(instance);
        return NULL;
    }
    bridge_resolve(host_python_symbol);       /* without it, pythonfmu3's path serves all */
    instance->bridge = bridge_attach(module, log_to_host, instance, loggingOn);
    host_instance_made();
    return instance;
}

typedef struct {
    fmi3String name, token;
    fmi3Boolean visible, loggingOn, earlyReturnAllowed;
    const fmi3ValueReference *required;
    size_t nRequired;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    fmi3IntermediateUpdateCallback update;
} Arguments;

static fmi3Instance make_co_simulation(const char *path, Instance *instance, const void *args)
{
    const Arguments *a = args;
    return inner.InstantiateCoSimulation(
        a->name, a->token, path, a->visible, a->loggingOn, fmi3False, a->earlyReturnAllowed,
        a->required, a->nRequired, a->log ? instance : a->env, a->log ? relabel : NULL,
        a->update);
}

static fmi3Instance make_model_exchange(const char *path, Instance *instance,
                                        const void *args)
{
    const Arguments *a = args;
    return inner.InstantiateModelExchange(a->name, a->token, path, a->visible, a->loggingOn,
                                          a->log ? instance : a->env,
                                          a->log ? relabel : NULL);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback update)
{
    if (eventModeUsed) {
        report(env, log, name, "fmi3InstantiateCoSimulation: this FMU has no event mode "
               "(hasEventMode is false); instantiate it with eventModeUsed = false");
        return NULL;
    }
    Arguments args = {name, token, visible, loggingOn, earlyReturnAllowed, required,
                      nRequired, env, log, update};
    return instantiate("fmi3InstantiateCoSimulation", name, resourcePath, env, log,
                       loggingOn, make_co_simulation, &args);
}

/* Model exchange, where the FMU has it (host_model_exchange: its entry class is a
 * pythonfmu3 ModelExchange). For the others pythonfmu3 would make an instance with no
 * states: refused. */
fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log)
{
    Arguments args = {name, token, visible, loggingOn, fmi3False, NULL, 0, env, log, NULL};
    char path[PATH_MAX];
    if (uri_local_path(resourcePath, path, sizeof path) && !host_model_exchange(path)) {
        report(env, log, name, "fmi3InstantiateModelExchange: this FMU offers co-simulation "
               "only");
        return NULL;
    }
    return instantiate("fmi3InstantiateModelExchange", name, resourcePath, env, log,
                       loggingOn, make_model_exchange, &args);
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
    fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lock,
    fmi3UnlockPreemptionCallback unlock)
{
    report(env, log, name, "fmi3InstantiateScheduledExecution: this FMU offers "
           "co-simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c)
{
    if (!c) return;
    host_attach_thread();
    bridge_free(((Instance *)c)->bridge);
    inner.FreeInstance(INNER(c));
    free(c);
    host_instance_freed();
}

/* A failed call of one instance is fmi3Error, not pythonfmu3's fmi3Fatal (see above). */
static fmi3Status instance_status(fmi3Status status)
{
    return status == fmi3Fatal ? fmi3Error : status;
}

/* pythonfmu3 does not tell its slave which interface it was made for, and would serve a
 * model-exchange call on a co-simulation instance (and the other way round): refused
 * here, with a message. */
static int of_interface(fmi3Instance c, const char *call, int exchange)
{
    const Instance *instance = c;
    if (instance->exchange == exchange) return 1;
    report(instance->env, instance->log, instance->name, "%s is for %s instances; this is "
           "a %s instance", call, exchange ? "model-exchange" : "co-simulation",
           exchange ? "co-simulation" : "model-exchange");
    return 0;
}

#define PASS_EXCHANGE(name, params, args) \
    PASS_IF(of_interface(c, QUOTE(STD(name)), 1), name, params, args)

/* -- every other function: pythonfmu3's binary (the tables of ../forward/fmi3_calls.h) ---- */

/* Model exchange's modes, which pythonfmu3 does not pass on to its slave, are kept here:
 * the event update is refused outside event mode. */
fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    if (!c) return fmi3Error;
    host_attach_thread();
    fmi3Status status = instance_status(inner.ExitInitializationMode(INNER(c)));
    ((Instance *)c)->event_mode = status == fmi3OK;   /* (model exchange: event mode) */
    return status;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c)
{
    if (!c || !of_interface(c, "fmi3EnterEventMode", 1)) return fmi3Error;
    ((Instance *)c)->event_mode = 1;
    host_attach_thread();
    return instance_status(inner.EnterEventMode(INNER(c)));
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c)
{
    if (!c || !of_interface(c, "fmi3EnterContinuousTimeMode", 1)) return fmi3Error;
    ((Instance *)c)->event_mode = 0;
    host_attach_thread();
    return instance_status(inner.EnterContinuousTimeMode(INNER(c)));
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    Instance *instance = c;
    if (!c || !of_interface(c, "fmi3UpdateDiscreteStates", 1)) return fmi3Error;
    if (!instance->event_mode) {
        report(instance->env, instance->log, instance->name, "fmi3UpdateDiscreteStates is "
               "not allowed in continuous-time mode (enter event mode first)");
        return fmi3Error;
    }
    host_attach_thread();
    return instance_status(inner.UpdateDiscreteStates(INNER(c), needUpdate,
                                                      terminateSimulation, nominalsChanged,
                                                      valuesChanged, nextEventTimeDefined,
                                                      nextEventTime));
}

FMI3_PASS(PASS)
FMI3_PASS_EXCHANGE(PASS_EXCHANGE)

/* -- the fast path: every communication point ------------------------------------------------ */

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    if (!c) return fmi3Error;
    host_attach_thread();
    Instance *instance = c;
    *eventHandlingNeeded = *terminateSimulation = *earlyReturn = fmi3False;
    if (!of_interface(c, "fmi3DoStep", 0)) return fmi3Error;
    if (instance->bridge) {
        fmi3Status status = (fmi3Status)bridge_do_step(instance->bridge, t, h);
        *lastSuccessfulTime = bridge_last_successful_time(instance->bridge);
        if (status == fmi3Discard) *terminateSimulation = fmi3True;
        return status;
    }
    return instance_status(inner.DoStep(INNER(c), t, h, noSetPrior, eventHandlingNeeded,
                                        terminateSimulation, earlyReturn, lastSuccessfulTime));
}

/* Scalars only (our connectors are): nValues is the number of value references. */
fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    int status;
    if (!c) return fmi3Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge && nValues == nvr
        && bridge_get_real(instance->bridge, vr, nvr, values, &status))
        return (fmi3Status)status;
    return instance_status(inner.GetFloat64(INNER(c), vr, nvr, values, nValues));
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    int status;
    if (!c) return fmi3Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge && nValues == nvr
        && bridge_set_real(instance->bridge, vr, nvr, values, &status))
        return (fmi3Status)status;
    return instance_status(inner.SetFloat64(INNER(c), vr, nvr, values, nValues));
}

/* fmi3Reset makes a new slave (pythonfmu3), which the fast path takes up. */
fmi3Status fmi3Reset(fmi3Instance c)
{
    if (!c) return fmi3Error;
    host_attach_thread();
    Instance *instance = c;
    fmi3Status status = instance_status(inner.Reset(INNER(c)));
    instance->bridge = bridge_reattach(instance->bridge);
    instance->event_mode = 0;
    return status;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n,
                               const fmi3String categories[])
{
    if (!c) return fmi3Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge) bridge_set_logging(instance->bridge, on);
    return instance_status(inner.SetDebugLogging(INNER(c), on, n, categories));
}
