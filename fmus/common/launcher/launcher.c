/* The FMU binary of our Python FMUs on Linux: a small launcher in front of pythonfmu's.
 *
 * pythonfmu 0.7's binary assumes a Python host: it does not link libpython (a C host
 * fails with "undefined symbol: _Py_NoneStruct"), it crashes on a resource URI other than
 * file:///... or a bare path, it creates and destroys a Python thread state on every call
 * from a thread Python does not know (~20 us a call), and the interpreter it starts is
 * torn down from a worker thread at unload. This launcher, built by `heli-cosim build`,
 * removes those defects without touching pythonfmu:
 *
 *  - libpython is loaded globally if the host has none (the one recorded at build time,
 *    or $HELI_COSIM_LIBPYTHON), and $PYTHONHOME defaults to that Python's prefix;
 *  - the interpreter is started here, so pythonfmu never starts nor finalises one (the
 *    process ends with the interpreter alive, as a Python host does);
 *  - the abort at exit ("free(): corrupted unsorted chunks"): pythonfmu's interpreter
 *    keeper is a static shared_ptr that is destroyed twice at exit, by the C++ static
 *    destructors and again by the library's destructor function (a use after free, seen
 *    with valgrind). Once the last instance is freed, and at exit before those
 *    destructors, the launcher releases it through pythonfmu's own
 *    finalizePythonInterpreter(), so that both exit paths find it empty;
 *  - every calling thread keeps one Python thread state for its lifetime, so each FMI
 *    call only takes the GIL. It is deleted when the thread ends, by a thread-specific-data
 *    destructor that does not rely on Python's own per-thread slot: glibc clears every
 *    slot of an ending thread, Python's included, before it calls the destructors, so
 *    PyGILState_Release there aborted the host ("PyGILState_Release: auto-releasing
 *    thread-state, but no thread-state for this thread", seen in Ecos);
 *  - hosts unload FMU libraries (dlclose) while threads that called them still run
 *    (libcosim does). When this library is unloaded it deletes its thread key first, so
 *    no ending thread jumps into unmapped code (a SIGSEGV in __nptl_deallocate_tsd); a
 *    thread state still attached then stays with its thread, which any other FMU of ours
 *    uses. pythonfmu's binary is unloaded with it once no instance is left, so a host
 *    that loads an FMU from a new folder each time does not keep every copy mapped;
 *  - the resource URI is decoded (file:/, file:///, file://localhost/, %XX) and checked
 *    before pythonfmu sees it; a bad one fails fmi2Instantiate with a message;
 *  - pythonfmu returns fmi2Fatal for every Python exception, which by FMI 2.0 means that
 *    every instance of the FMU is corrupted. Ours are not: the exception is one
 *    instance's bad input or parameter, and fmus/common/slave.py keeps that instance's
 *    objects alive through pythonfmu's releases (fmus/common/facade.py). So the launcher
 *    returns fmi2Error: the instance can be freed or reset (or set to a saved state), the
 *    others go on; the host's logger hears it as fmi2Error too, in the exception's words
 *    (pythonfmu's "Fatal py exception encountered: [..] PyObject_CallMethod" dropped).
 *
 *  - the calls of every communication point (fmi2DoStep, fmi2GetReal, fmi2SetReal) take
 *    a fast path into the Python slave (bridge.c) instead of pythonfmu's wrapper, which
 *    spent 4-7 us of each call; the component handed to the host is ours, wrapping
 *    pythonfmu's.
 *
 *  - model exchange, which pythonfmu 0.7 does not have (its binary exports no fmi2SetTime,
 *    fmi2GetDerivatives, ...): for a block that serves it (host_model_exchange: the
 *    plant), fmi2Instantiate(fmi2ModelExchange) makes pythonfmu's co-simulation instance
 *    of the same slave, and the model-exchange calls go through the fast path to the
 *    slave's exchange_* methods (fmus/common/facade.py), which the FMI 3.0 build's
 *    pythonfmu3 ModelExchange calls too.
 *
 * pythonfmu's own binary sits beside this one as <identifier>.pythonfmu.so and gets every
 * other FMI call unchanged; the Python C API is reached through dlsym, so no Python
 * headers are needed to build this file. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fmi2Functions.h"
#include "bridge.h"
#include "python_host.h"
#include "uri.h"               /* (../forward) */
#include "fmi2_calls.h"

/* -- pythonfmu's binary: the FMI functions we forward to (passthrough.h) ------------------ */

#define STANDARD fmi2
#define INNER_FUNCTIONS(X) FMI2_OWN(X) FMI2_PASS(X)
#include "passthrough.h"

static void report(const fmi2CallbackFunctions *cb, fmi2String instance, const char *fmt, ...)
{
    char text[1024];
    va_list args;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    if (cb && cb->logger)
        cb->logger(cb->componentEnvironment, instance, fmi2Error, "logStatusError", "%s", text);
    else
        fprintf(stderr, "%s: %s\n", instance ? instance : "FMU", text);
}

/* -- the FMI 2.0 functions ----------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* What the host holds: pythonfmu's instance and our fast path into its slave. */
typedef struct {
    fmi2Component inner;
    Bridge *bridge;          /* NULL: every call goes to pythonfmu */
    fmi2CallbackFunctions cb;        /* the host's */
    fmi2CallbackFunctions relabelled; /* what pythonfmu gets: relabel() as its logger */
    int logging;             /* the host's debug logging: messages below Warning pass */
    int exchange;            /* instantiated for model exchange */
    int event_mode;          /* model exchange: in event mode (else continuous-time) */
    char name[256];
} Instance;

/* pythonfmu logs an instance's error as fmi2Fatal with its handler's prefix; the host
 * hears fmi2Error, as the call returns it, in the words of the exception. */
static void relabel(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...)
{
    const Instance *instance = env;
    char raw[2048], text[2048];
    va_list args;
    va_start(args, message);
    vsnprintf(raw, sizeof raw, message, args);
    va_end(args);
    if (status == fmi2Fatal) {
        status = fmi2Error;
        category = "logStatusError";
    }
    if (status < fmi2Warning && !instance->logging) return;     /* debug output: off */
    host_clean_message(raw, text, sizeof text);
    instance->cb.logger(instance->cb.componentEnvironment, name, status, category, "%s", text);
}

/* The fast path's messages to the host's logger. */
static void log_to_host(void *context, int status, const char *category, const char *text)
{
    const Instance *instance = context;
    if (instance->cb.logger)
        instance->cb.logger(instance->cb.componentEnvironment, instance->name,
                            (fmi2Status)status, category, "%s", text);
}

#define INNER(c) (((Instance *)(c))->inner)

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String uri, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    char path[PATH_MAX], check[PATH_MAX + 32], error[PATH_MAX + 256], module[256];
    if (!uri_local_path(uri, path, sizeof path)) {
        report(cb, name, "fmi2Instantiate: resource location '%s' is not a local file URI "
               "or absolute path", uri ? uri : "(null)");
        return NULL;
    }
    snprintf(check, sizeof check, "%s/slavemodule.txt", path);
    if (access(check, R_OK) != 0 || !host_entry_module(path, module, sizeof module)) {
        report(cb, name, "fmi2Instantiate: resource location '%s' (%s) does not hold this "
               "FMU's resources (no slavemodule.txt)", uri, path);
        return NULL;
    }
    if (type == fmi2ModelExchange && !host_model_exchange(path)) {
        report(cb, name, "fmi2Instantiate: this FMU offers co-simulation only");
        return NULL;
    }
    if (!host_prepare(load_functions, error, sizeof error)) {
        report(cb, name, "fmi2Instantiate: %s", error);
        return NULL;
    }
    bridge_resolve(host_python_symbol);       /* without it, pythonfmu's path serves all */
    host_attach_thread();
    Instance *instance = calloc(1, sizeof *instance);
    if (!instance) {
        report(cb, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    if (cb) instance->cb = instance->relabelled = *cb;
    if (cb && cb->logger) {
        instance->relabelled.logger = relabel;
        instance->relabelled.componentEnvironment = instance;
    }
    /* pythonfmu's binary logs nothing, not even why a call failed, with logging off: it
     * gets logging on, and relabel() drops the debug messages the host did not ask for
     * (FMI 2.0 §2.1.5: loggingOn is debug logging; an error is reported whatever it is). */
    instance->logging = logging;
    /* (model exchange: pythonfmu's co-simulation instance of the same slave) */
    instance->inner = inner.Instantiate(name, fmi2CoSimulation, guid, path,
                                        cb ? &instance->relabelled : cb, visible, fmi2True);
    if (!instance->inner) {
        free(instance);
        return NULL;
    }
    snprintf(instance->name, sizeof instance->name, "%s", name ? name : "");
    instance->bridge = bridge_attach(module, log_to_host, instance, logging);
    instance->exchange = type == fmi2ModelExchange;
    host_instance_made();
    if (instance->exchange && !instance->bridge) {
        report(cb, name, "fmi2Instantiate: model exchange goes through the launcher's path "
               "into the Python slave, which could not be taken");
        fmi2FreeInstance(instance);
        return NULL;
    }
    return instance;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (!c) return;
    host_attach_thread();
    Instance *instance = c;
    bridge_free(instance->bridge);
    inner.FreeInstance(instance->inner);
    free(instance);
    host_instance_freed();
}

/* A failed call of one instance is fmi2Error, not pythonfmu's fmi2Fatal (see above). */
static fmi2Status instance_status(fmi2Status status)
{
    return status == fmi2Fatal ? fmi2Error : status;
}

/* -- the fast path: every communication point ------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean np)
{
    if (!c) return fmi2Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->exchange) {
        report(&instance->cb, instance->name, "fmi2DoStep is for co-simulation instances; "
               "this is a model-exchange instance (the importer integrates it)");
        return fmi2Error;
    }
    if (instance->bridge) return (fmi2Status)bridge_do_step(instance->bridge, t, h);
    return instance_status(inner.DoStep(instance->inner, t, h, np));
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    int status;
    if (!c) return fmi2Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge && bridge_get_real(instance->bridge, vr, n, v, &status))
        return (fmi2Status)status;
    return instance_status(inner.GetReal(instance->inner, vr, n, v));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[])
{
    int status;
    if (!c) return fmi2Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge && bridge_set_real(instance->bridge, vr, n, v, &status))
        return (fmi2Status)status;
    return instance_status(inner.SetReal(instance->inner, vr, n, v));
}

/* fmi2Reset makes a new slave (pythonfmu), which the fast path takes up. */
fmi2Status fmi2Reset(fmi2Component c)
{
    if (!c) return fmi2Error;
    host_attach_thread();
    Instance *instance = c;
    fmi2Status status = instance_status(inner.Reset(instance->inner));
    instance->bridge = bridge_reattach(instance->bridge);
    instance->event_mode = 0;
    return status;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[])
{
    if (!c) return fmi2Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge) bridge_set_logging(instance->bridge, on);
    instance->logging = on;        /* pythonfmu's stays on, for the errors (relabel) */
    return instance_status(inner.SetDebugLogging(instance->inner, fmi2True, on ? n : 0,
                                                 on ? categories : NULL));
}

/* The step's outcome is known here when the fast path stepped. */
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    if (!c) return fmi2Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge && k == fmi2LastSuccessfulTime) {
        *v = bridge_last_successful_time(instance->bridge);
        return fmi2OK;
    }
    return instance_status(inner.GetRealStatus(instance->inner, k, v));
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{
    if (!c) return fmi2Error;
    host_attach_thread();
    Instance *instance = c;
    if (instance->bridge && k == fmi2Terminated) {
        *v = bridge_terminated(instance->bridge) ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return instance_status(inner.GetBooleanStatus(instance->inner, k, v));
}

/* -- everything else: pythonfmu's binary (../forward/fmi2_calls.h) ------------------------ */

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    if (!c) return fmi2Error;
    host_attach_thread();
    fmi2Status status = instance_status(inner.ExitInitializationMode(INNER(c)));
    ((Instance *)c)->event_mode = status == fmi2OK;   /* (model exchange: event mode) */
    return status;
}

FMI2_PASS(PASS)

/* -- model exchange: the slave's exchange_* methods through the fast path ------------------ */

/* The instance, if it is a model-exchange one (else NULL, the error reported). */
static Instance *exchange_instance(fmi2Component c, const char *call)
{
    Instance *instance = c;
    if (!c) return NULL;
    host_attach_thread();
    if (instance->exchange) return instance;
    report(&instance->cb, instance->name, "%s is for model-exchange instances; this is a "
           "co-simulation instance", call);
    return NULL;
}

/* The modes are kept here (pythonfmu's instance stays in its step mode throughout, and
 * the slave checks the rest: exchange_update after initialisation, before terminate). */
fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    Instance *instance = exchange_instance(c, "fmi2EnterEventMode");
    if (instance) instance->event_mode = 1;
    return instance ? fmi2OK : fmi2Error;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    Instance *instance = exchange_instance(c, "fmi2EnterContinuousTimeMode");
    if (instance) instance->event_mode = 0;
    return instance ? fmi2OK : fmi2Error;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_prior,
                                       fmi2Boolean *enter_event_mode, fmi2Boolean *terminate)
{
    (void)no_prior;
    if (!exchange_instance(c, "fmi2CompletedIntegratorStep")) return fmi2Error;
    *enter_event_mode = *terminate = fmi2False;          /* no step events */
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Instance *instance = exchange_instance(c, "fmi2NewDiscreteStates");
    int changed = 0;
    if (!instance) return fmi2Error;
    if (!instance->event_mode) {
        report(&instance->cb, instance->name, "fmi2NewDiscreteStates is not allowed in "
               "continuous-time mode (enter event mode first)");
        return fmi2Error;
    }
    int status = bridge_call_flag(instance->bridge, "exchange_update", &changed);
    info->newDiscreteStatesNeeded = info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = info->nextEventTimeDefined = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTime = 0.0;
    return (fmi2Status)status;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    Instance *instance = exchange_instance(c, "fmi2SetTime");
    return instance ? (fmi2Status)bridge_call_real(instance->bridge, "exchange_set_time", time)
                    : fmi2Error;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n)
{
    Instance *instance = exchange_instance(c, "fmi2SetContinuousStates");
    return instance ? (fmi2Status)bridge_set_vector(instance->bridge, "exchange_set_states",
                                                    x, n)
                    : fmi2Error;
}

#define HELI_GET_VECTOR(call, method) \
    fmi2Status call(fmi2Component c, fmi2Real v[], size_t n) \
    { \
        Instance *instance = exchange_instance(c, #call); \
        return instance ? (fmi2Status)bridge_get_vector(instance->bridge, method, v, n) \
                        : fmi2Error; \
    }
HELI_GET_VECTOR(fmi2GetDerivatives, "exchange_derivatives")
HELI_GET_VECTOR(fmi2GetEventIndicators, "exchange_indicators")
HELI_GET_VECTOR(fmi2GetContinuousStates, "exchange_states")
HELI_GET_VECTOR(fmi2GetNominalsOfContinuousStates, "exchange_nominals")
