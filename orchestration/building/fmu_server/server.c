/* The FMU server: one FMU instance in a process of its own. It loads the FMU's real
 * binary (an x86_64 Windows DLL under wine, or this machine's own library, isolated) and
 * answers the requests of its proxy (proxy.c) on stdin, replies on stdout (protocol.h);
 * the FMU's own prints go to stderr. Built for Linux and, with zig, for Windows.
 *
 *     heli_fmu_server 2|3 LIBRARY
 *
 * It exits when the proxy closes the pipe (after FreeInstance) or on a broken message;
 * a crash of the FMU ends it, and the proxy names the call it was in. */
#define _CRT_SECURE_NO_WARNINGS
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>

#ifdef _WIN32
#include <fcntl.h>
#include <io.h>
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(Library l, const char *name) { return (void *)GetProcAddress(l, name); }
#else
#include <dlfcn.h>
#include <unistd.h>
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(Library l, const char *name) { return dlsym(l, name); }
#endif
#include "protocol.h"
#include "process.h"               /* (fmus/common/forward) */
#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "fmi2_calls.h"             /* (fmus/common/forward) */
#include "fmi3_calls.h"

static Library library;
static void *instance;                  /* the FMU's fmi2Component / fmi3Instance */
static Wire logs;                       /* this call's log entries */
static uint32_t log_count;

/* The FMU's functions, resolved once (main), named by the lists of fmi2_calls.h and
 * fmi3_calls.h: F2_<name> and F3_<name> index them and their names. */
#define ID2(name, params, args) F2_##name,
#define ID3(name, params, args) F3_##name,
typedef enum { F_NONE, FMI2_ALL(ID2) FMI3_ALL(ID3) F_COUNT } Function;
#define NAME2(name, params, args) "fmi2" #name,
#define NAME3(name, params, args) "fmi3" #name,
static const char *const NAMES[F_COUNT] = {"", FMI2_ALL(NAME2) FMI3_ALL(NAME3)};
static void *resolved[F_COUNT];
#define fn(function) resolved[function]

#define CALL(type, function, ...) \
    do { type f_ = (type)fn(function); \
         status = f_ ? f_(__VA_ARGS__) : missing(NAMES[function]); } while (0)

static int missing(const char *name)
{
    put_i32(&logs, 3);
    put_str(&logs, "logStatusError");
    char text[200];
    snprintf(text, sizeof text, "the FMU's binary has no function %s", name);
    put_str(&logs, text);
    log_count++;
    return 3;                           /* fmi2Error, fmi3Error */
}

static void log_entry(int status, const char *category, const char *message)
{
    put_i32(&logs, status);
    put_str(&logs, category);
    put_str(&logs, message);
    log_count++;
}

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...)
{
    (void)env; (void)name;
    char text[4096];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message ? message : "", args);
    va_end(args);
    log_entry(status, category, text);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message)
{
    (void)env;
    log_entry(status, category, message);
}

/* -- paths as the FMU's platform writes them -------------------------------------------- */

#ifdef _WIN32
/* file:///tmp/x -> file:///Z:/tmp/x; /tmp/x/ -> Z:\tmp\x\ (wine's Z: is the root) */
static char *windows_location(const char *location, int uri)
{
    if (!location) return NULL;
    size_t n = strlen(location);
    char *out = malloc(n + 8);
    if (!out) return NULL;
    if (uri && strncmp(location, "file:///", 8) == 0 && location[8] != 0 && location[9] != ':') {
        strcpy(out, "file:///Z:");
        strcat(out, location + 7);
    } else if (!uri && location[0] == '/') {
        strcpy(out, "Z:");
        strcat(out, location);
        for (char *p = out; *p; p++) if (*p == '/') *p = '\\';
    } else {
        strcpy(out, location);
    }
    return out;
}
#else
static char *windows_location(const char *location, int uri)
{
    (void)uri;
    return location ? strdup(location) : NULL;
}
#endif

/* -- one standard: the names of its value functions, and how they are called ------------ */

typedef int (*Values2)(void *, const unsigned *, size_t, void *);
typedef int (*Values3)(void *, const unsigned *, size_t, void *, size_t);
typedef int (*Binaries3)(void *, const unsigned *, size_t, size_t *, void *, size_t);
typedef int Caller(Function function, const unsigned *vr, size_t nvr, void *values,
                   size_t n);

static int values2(Function function, const unsigned *vr, size_t nvr, void *values,
                   size_t n)
{
    int status;
    (void)n;                             /* (FMI 2.0: one value per reference) */
    CALL(Values2, function, instance, vr, nvr, values);
    return status;
}

static int values3(Function function, const unsigned *vr, size_t nvr, void *values,
                   size_t n)
{
    int status;
    CALL(Values3, function, instance, vr, nvr, values, n);
    return status;
}

/* What a request's op runs: its handler, given the FMU function it calls. */
typedef int Handler(Function function, Wire *in, Wire *res);
typedef struct {
    Handler *run;
    Function function;
} Entry;
/* What differs between FMI 2.0 and FMI 3.0 here, chosen once (main). */
typedef struct {
    const Function *get, *set;                  /* by value type (protocol.h T_*) */
    Caller *values;
    const Entry *ops;                           /* by op (protocol.h OP_*) */
} Standard;
static const Standard *standard;

/* What OP_GET and OP_SET begin with: u32 type, u32 nvr, vr..., u64 nValues; the value
 * references (freed by the caller; NULL without memory). */
static unsigned *values_head(Wire *in, uint32_t *type, uint32_t *nvr, size_t *n)
{
    *type = get_u32(in);
    *nvr = get_u32(in);
    unsigned *vr = calloc(*nvr ? *nvr : 1, sizeof *vr);
    if (vr) get_into(in, vr, (size_t)*nvr * 4);
    *n = (size_t)get_u64(in);
    return vr;
}

/* OP_GET: u32 type, u32 nvr, vr..., u64 nValues -> the values */
static int get_values(Function unused, Wire *in, Wire *res)
{
    uint32_t type, nvr;
    size_t n;
    unsigned *vr = values_head(in, &type, &nvr, &n);
    Function function = type < T_COUNT ? standard->get[type] : F_NONE;
    int status;
    (void)unused;
    if (!function || in->failed || !vr) { free(vr); return missing("(a getter of that type)"); }
    if (type == T_STRING) {
        const char **s = calloc(n ? n : 1, sizeof *s);
        status = standard->values(function, vr, nvr, (void *)s, n);
        for (size_t i = 0; i < n; i++) put_str(res, status <= 1 ? s[i] : NULL);
        free(s);
    } else if (type == T_BINARY) {
        size_t *sizes = calloc(n ? n : 1, sizeof *sizes);
        const unsigned char **b = calloc(n ? n : 1, sizeof *b);
        CALL(Binaries3, function, instance, vr, nvr, sizes, (void *)b, n);
        for (size_t i = 0; i < n; i++) {
            size_t k = status <= 1 && b[i] ? sizes[i] : 0;
            put_u64(res, k);
            put(res, k ? b[i] : NULL, k);
        }
        free(sizes);
        free(b);
    } else {
        size_t bytes = n * TYPE_SIZE[type];
        void *values = calloc(bytes ? bytes : 1, 1);
        status = standard->values(function, vr, nvr, values, n);
        put(res, values, bytes);
        free(values);
    }
    free(vr);
    return status;
}

/* OP_SET: u32 type, u32 nvr, vr..., u64 nValues, the values */
static int set_values(Function unused, Wire *in, Wire *res)
{
    uint32_t type, nvr;
    size_t n;
    unsigned *vr = values_head(in, &type, &nvr, &n);
    Function function = type < T_COUNT ? standard->set[type] : F_NONE;
    int status;
    (void)unused; (void)res;
    if (!function || in->failed || !vr) { free(vr); return missing("(a setter of that type)"); }
    if (type == T_STRING || type == T_BINARY) {
        char **kept = calloc(n ? n : 1, sizeof *kept);
        const void **values = calloc(n ? n : 1, sizeof *values);
        size_t *sizes = calloc(n ? n : 1, sizeof *sizes);
        for (size_t i = 0; i < n && !in->failed; i++) {
            if (type == T_STRING) {
                values[i] = get_str(in, &kept[i]);
            } else {
                sizes[i] = (size_t)get_u64(in);
                const void *p = take(in, sizes[i]);
                kept[i] = malloc(sizes[i] ? sizes[i] : 1);
                if (p && kept[i]) memcpy(kept[i], p, sizes[i]);
                values[i] = kept[i];
            }
        }
        if (type == T_BINARY) CALL(Binaries3, function, instance, vr, nvr, sizes, (void *)values, n);
        else status = standard->values(function, vr, nvr, (void *)values, n);
        for (size_t i = 0; i < n; i++) free(kept[i]);
        free(kept);
        free(values);
        free(sizes);
    } else {
        size_t bytes = n * TYPE_SIZE[type];
        void *values = calloc(bytes ? bytes : 1, 1);
        get_into(in, values, bytes);
        status = standard->values(function, vr, nvr, values, n);
        free(values);
    }
    free(vr);
    return status;
}

/* A list of doubles the FMU fills (ME: derivatives, event indicators, states, nominals). */
typedef int (*Doubles)(void *, double *, size_t);

static int get_doubles(Function function, Wire *in, Wire *res)
{
    size_t n = (size_t)get_u64(in);
    double *x = calloc(n ? n : 1, sizeof *x);
    int status;
    CALL(Doubles, function, instance, x, n);
    put(res, x, n * sizeof *x);
    free(x);
    return status;
}

/* -- the ops: one handler each, standard-specific where the standards' calls differ ------ */

/* OP_INSTANTIATE: u32 kind (2: fmi2Type; 3: 0 ME, 1 CS), str name, str token, str
 * location, u32 visible, u32 logging, u32 event mode, u32 early return */
typedef struct {
    uint32_t kind, visible, logging, event_mode, early_return;
    char *name, *token, *location, *where;
} Instantiation;

static void read_instantiation(Wire *in, Instantiation *a, int uri)
{
    a->kind = get_u32(in);
    get_str(in, &a->name);
    get_str(in, &a->token);
    get_str(in, &a->location);
    a->visible = get_u32(in);
    a->logging = get_u32(in);
    a->event_mode = get_u32(in);
    a->early_return = get_u32(in);
    a->where = windows_location(a->location, uri);
}

static int instantiated(Instantiation *a)
{
    free(a->name); free(a->token); free(a->location); free(a->where);
    return instance ? 0 : 3;
}

static int instantiate2(Function function, Wire *in, Wire *res)
{
    static fmi2CallbackFunctions callbacks = {logger2, calloc, free, NULL, NULL};
    Instantiation a;
    (void)res;
    read_instantiation(in, &a, 1);               /* (FMI 2.0's location is a URI) */
    fmi2InstantiateTYPE *f = (fmi2InstantiateTYPE *)fn(function);
    instance = f ? f(a.name, (fmi2Type)a.kind, a.token, a.where, &callbacks, a.visible,
                     a.logging) : NULL;
    return instantiated(&a);
}

static int instantiate3(Function function, Wire *in, Wire *res)
{
    Instantiation a;
    (void)function; (void)res;
    read_instantiation(in, &a, 0);               /* (FMI 3.0's is a path) */
    if (a.kind == 0) {
        fmi3InstantiateModelExchangeTYPE *f =
            (fmi3InstantiateModelExchangeTYPE *)fn(F3_InstantiateModelExchange);
        instance = f ? f(a.name, a.token, a.where, a.visible, a.logging, NULL, logger3) : NULL;
    } else {
        fmi3InstantiateCoSimulationTYPE *f =
            (fmi3InstantiateCoSimulationTYPE *)fn(F3_InstantiateCoSimulation);
        instance = f ? f(a.name, a.token, a.where, a.visible, a.logging, a.event_mode,
                         a.early_return, NULL, 0, NULL, logger3, NULL) : NULL;
    }
    return instantiated(&a);
}

static int nothing(Function function, Wire *in, Wire *res)
{
    (void)function; (void)in; (void)res;
    return 0;
}

static int free_instance(Function function, Wire *in, Wire *res)
{
    void (*f)(void *) = (void (*)(void *))fn(function);
    (void)in; (void)res;
    if (f && instance) f(instance);
    instance = NULL;
    return 0;
}

typedef int (*Plain)(void *);

static int plain(Function function, Wire *in, Wire *res)
{
    int status;
    (void)in; (void)res;
    CALL(Plain, function, instance);
    return status;
}

/* OP_SET_DEBUG_LOGGING: u32 on, u32 n, str categories... (each standard's own types) */
#define DEBUG_LOGGING(handler, TYPE, Boolean) \
    static int handler(Function function, Wire *in, Wire *res) \
    { \
        uint32_t on = get_u32(in), n = get_u32(in); \
        char **kept = calloc(n ? n : 1, sizeof *kept); \
        int status; \
        (void)res; \
        for (uint32_t i = 0; i < n; i++) get_str(in, &kept[i]); \
        CALL(TYPE *, function, instance, (Boolean)on, n, (const char **)kept); \
        for (uint32_t i = 0; i < n; i++) free(kept[i]); \
        free(kept); \
        return status; \
    }
DEBUG_LOGGING(debug_logging2, fmi2SetDebugLoggingTYPE, fmi2Boolean)
DEBUG_LOGGING(debug_logging3, fmi3SetDebugLoggingTYPE, fmi3Boolean)

/* FMI 2.0's fmi2SetupExperiment and FMI 3.0's fmi3EnterInitializationMode: u32 tolerance
 * defined, f64 tolerance, f64 start, u32 stop defined, f64 stop */
static int setup_experiment(Function function, Wire *in, Wire *res)
{
    uint32_t tol_defined = get_u32(in);
    double tol = get_f64(in), start = get_f64(in);
    uint32_t stop_defined = get_u32(in);
    double stop = get_f64(in);
    int status;
    (void)res;
    CALL(fmi2SetupExperimentTYPE *, function, instance, tol_defined, tol, start,
         stop_defined, stop);
    return status;
}

static int enter_initialization3(Function function, Wire *in, Wire *res)
{
    uint32_t tol_defined = get_u32(in);
    double tol = get_f64(in), start = get_f64(in);
    uint32_t stop_defined = get_u32(in);
    double stop = get_f64(in);
    int status;
    (void)res;
    CALL(fmi3EnterInitializationModeTYPE *, function, instance, tol_defined != 0, tol, start,
         stop_defined != 0, stop);
    return status;
}

/* OP_DO_STEP: f64 t, f64 h, u32 no set prior, u32 prefetch, then the values of the
 * prefetch getter (as OP_GET) after the step's own results */
static int prefetched(int status, uint32_t prefetch, Wire *in, Wire *res)
{
    if (prefetch) {
        int got = status <= 1 ? get_values(F_NONE, in, res) : 3;
        put_i32(res, got);
    }
    return status;
}

static int do_step2(Function function, Wire *in, Wire *res)
{
    double t = get_f64(in), h = get_f64(in);
    uint32_t no_set_prior = get_u32(in), prefetch = get_u32(in);
    int status;
    CALL(fmi2DoStepTYPE *, function, instance, t, h, no_set_prior);
    return prefetched(status, prefetch, in, res);
}

static int do_step3(Function function, Wire *in, Wire *res)
{
    double t = get_f64(in), h = get_f64(in);
    uint32_t no_set_prior = get_u32(in), prefetch = get_u32(in);
    fmi3Boolean event = 0, terminate = 0, early = 0;
    fmi3Float64 last = t + h;
    int status;
    CALL(fmi3DoStepTYPE *, function, instance, t, h, no_set_prior != 0, &event, &terminate,
         &early, &last);
    put_u32(res, event); put_u32(res, terminate); put_u32(res, early);
    put_f64(res, last);
    return prefetched(status, prefetch, in, res);
}

/* FMU states travel as the server's pointers (u64); both standards' calls have one shape */
static int get_state(Function function, Wire *in, Wire *res)
{
    void *state = NULL;
    int status;
    (void)in;
    CALL(fmi2GetFMUstateTYPE *, function, instance, &state);
    put_u64(res, (uint64_t)(uintptr_t)state);
    return status;
}

static int set_state(Function function, Wire *in, Wire *res)
{
    void *state = (void *)(uintptr_t)get_u64(in);
    int status;
    (void)res;
    CALL(fmi2SetFMUstateTYPE *, function, instance, state);
    return status;
}

static int free_state(Function function, Wire *in, Wire *res)
{
    void *state = (void *)(uintptr_t)get_u64(in);
    int status;
    (void)res;
    CALL(fmi2FreeFMUstateTYPE *, function, instance, &state);
    return status;
}

static int serialized_size(Function function, Wire *in, Wire *res)
{
    void *state = (void *)(uintptr_t)get_u64(in);
    size_t size = 0;
    int status;
    CALL(fmi2SerializedFMUstateSizeTYPE *, function, instance, state, &size);
    put_u64(res, size);
    return status;
}

static int serialize(Function function, Wire *in, Wire *res)
{
    void *state = (void *)(uintptr_t)get_u64(in);
    size_t size = (size_t)get_u64(in);
    char *bytes = calloc(size ? size : 1, 1);
    int status;
    CALL(fmi2SerializeFMUstateTYPE *, function, instance, state, bytes, size);
    put(res, bytes, size);
    free(bytes);
    return status;
}

static int deserialize(Function function, Wire *in, Wire *res)
{
    size_t size = (size_t)get_u64(in);
    const void *bytes = take(in, size);
    void *state = NULL;
    int status;
    CALL(fmi2DeSerializeFMUstateTYPE *, function, instance, bytes, size, &state);
    put_u64(res, (uint64_t)(uintptr_t)state);
    return status;
}

/* OP_DIRECTIONAL_DERIVATIVE: u32 nu, vr..., u32 nk, vr..., u64 nseed, seeds..., u64 nsens */
typedef struct {
    uint32_t nu, nk;
    unsigned *u, *k;
    size_t nseed, nsens;
    double *seed, *sens;
} Derivative;

static void read_derivative(Wire *in, Derivative *d)
{
    d->nu = get_u32(in);
    d->u = calloc(d->nu ? d->nu : 1, sizeof *d->u);
    get_into(in, d->u, (size_t)d->nu * 4);
    d->nk = get_u32(in);
    d->k = calloc(d->nk ? d->nk : 1, sizeof *d->k);
    get_into(in, d->k, (size_t)d->nk * 4);
    d->nseed = (size_t)get_u64(in);
    d->seed = calloc(d->nseed ? d->nseed : 1, sizeof *d->seed);
    get_into(in, d->seed, d->nseed * 8);
    d->nsens = (size_t)get_u64(in);
    d->sens = calloc(d->nsens ? d->nsens : 1, sizeof *d->sens);
}

static int derivative_done(Derivative *d, int status, Wire *res)
{
    put(res, d->sens, d->nsens * 8);
    free(d->u); free(d->k); free(d->seed); free(d->sens);
    return status;
}

static int directional2(Function function, Wire *in, Wire *res)
{
    Derivative d;
    int status;
    read_derivative(in, &d);
    CALL(fmi2GetDirectionalDerivativeTYPE *, function, instance, d.u, d.nu, d.k, d.nk, d.seed,
         d.sens);
    return derivative_done(&d, status, res);
}

static int directional3(Function function, Wire *in, Wire *res)
{
    Derivative d;
    int status;
    read_derivative(in, &d);
    CALL(fmi3GetDirectionalDerivativeTYPE *, function, instance, d.u, d.nu, d.k, d.nk, d.seed,
         d.nseed, d.sens, d.nsens);
    return derivative_done(&d, status, res);
}

/* OP_UPDATE_DISCRETE_STATES -> u32 needed, terminate, nominals changed, values changed,
 * next time defined, f64 next time (FMI 2.0's fmi2EventInfo, FMI 3.0's arguments) */
static int new_discrete_states2(Function function, Wire *in, Wire *res)
{
    fmi2EventInfo info = {0};
    int status;
    (void)in;
    CALL(fmi2NewDiscreteStatesTYPE *, function, instance, &info);
    put_u32(res, info.newDiscreteStatesNeeded);
    put_u32(res, info.terminateSimulation);
    put_u32(res, info.nominalsOfContinuousStatesChanged);
    put_u32(res, info.valuesOfContinuousStatesChanged);
    put_u32(res, info.nextEventTimeDefined);
    put_f64(res, info.nextEventTime);
    return status;
}

static int update_discrete_states3(Function function, Wire *in, Wire *res)
{
    fmi3Boolean needed = 0, terminate = 0, nominals = 0, values = 0, defined = 0;
    fmi3Float64 next = 0;
    int status;
    (void)in;
    CALL(fmi3UpdateDiscreteStatesTYPE *, function, instance, &needed, &terminate, &nominals,
         &values, &defined, &next);
    put_u32(res, needed); put_u32(res, terminate); put_u32(res, nominals);
    put_u32(res, values); put_u32(res, defined); put_f64(res, next);
    return status;
}

/* OP_COMPLETED_INTEGRATOR_STEP: u32 no set prior -> u32 enter event mode, u32 terminate */
#define COMPLETED_STEP(handler, TYPE, Boolean) \
    static int handler(Function function, Wire *in, Wire *res) \
    { \
        uint32_t no_set_prior = get_u32(in); \
        Boolean event = 0, terminate = 0; \
        int status; \
        CALL(TYPE *, function, instance, (Boolean)no_set_prior, &event, &terminate); \
        put_u32(res, event); put_u32(res, terminate); \
        return status; \
    }
COMPLETED_STEP(completed_step2, fmi2CompletedIntegratorStepTYPE, fmi2Boolean)
COMPLETED_STEP(completed_step3, fmi3CompletedIntegratorStepTYPE, fmi3Boolean)

static int set_time(Function function, Wire *in, Wire *res)
{
    double t = get_f64(in);
    int status;
    (void)res;
    CALL(fmi2SetTimeTYPE *, function, instance, t);
    return status;
}

static int set_states(Function function, Wire *in, Wire *res)
{
    size_t n = (size_t)get_u64(in);
    double *x = calloc(n ? n : 1, sizeof *x);
    int status;
    (void)res;
    get_into(in, x, n * 8);
    CALL(Doubles, function, instance, x, n);
    free(x);
    return status;
}

/* OP_COUNT_OF (FMI 3.0's fmi3GetNumberOf...): u32 what [, u32 vr] -> u64 count */
static int count_of(Function function, Wire *in, Wire *res)
{
    uint32_t what = get_u32(in);
    size_t n = 0;
    int status;
    (void)function;
    if (what == COUNT_EVENT_INDICATORS)
        CALL(fmi3GetNumberOfEventIndicatorsTYPE *, F3_GetNumberOfEventIndicators,
             instance, &n);
    else if (what == COUNT_CONTINUOUS_STATES)
        CALL(fmi3GetNumberOfContinuousStatesTYPE *, F3_GetNumberOfContinuousStates,
             instance, &n);
    else {
        unsigned vr = get_u32(in);
        CALL(fmi3GetNumberOfVariableDependenciesTYPE *,
             F3_GetNumberOfVariableDependencies, instance, vr, &n);
    }
    put_u64(res, n);
    return status;
}

/* OP_GET_STATUS (FMI 2.0 co-simulation): u32 which (0 status, 1 real, 2 integer,
 * 3 boolean, 4 string), u32 kind */
static int get_status(Function function, Wire *in, Wire *res)
{
    uint32_t which = get_u32(in), kind = get_u32(in);
    static const Function functions[] = {F2_GetStatus, F2_GetRealStatus,
                                        F2_GetIntegerStatus, F2_GetBooleanStatus,
                                        F2_GetStringStatus};
    int status;
    (void)function;
    if (which > 4) return missing("(a status of that kind)");
    if (which == 1) {
        double v = 0;
        CALL(fmi2GetRealStatusTYPE *, functions[1], instance, (fmi2StatusKind)kind, &v);
        put_f64(res, v);
    } else if (which == 4) {
        const char *v = NULL;
        CALL(fmi2GetStringStatusTYPE *, functions[4], instance, (fmi2StatusKind)kind, &v);
        put_str(res, v);
    } else {
        int v = 0;
        CALL(fmi2GetIntegerStatusTYPE *, functions[which], instance, (fmi2StatusKind)kind, &v);
        put_i32(res, v);
    }
    return status;
}

/* -- the tables: each op's handler and the function it calls, per standard ---------------- */

static const Function GET2[T_COUNT] = {
    [T_FLOAT64] = F2_GetReal, [T_INT32] = F2_GetInteger, [T_BOOL32] = F2_GetBoolean,
    [T_STRING] = F2_GetString};
static const Function SET2[T_COUNT] = {
    [T_FLOAT64] = F2_SetReal, [T_INT32] = F2_SetInteger, [T_BOOL32] = F2_SetBoolean,
    [T_STRING] = F2_SetString};
#define VALUE_IDS3(verb) { \
    [T_FLOAT64] = F3_##verb##Float64, [T_FLOAT32] = F3_##verb##Float32, \
    [T_INT8] = F3_##verb##Int8, [T_UINT8] = F3_##verb##UInt8, \
    [T_INT16] = F3_##verb##Int16, [T_UINT16] = F3_##verb##UInt16, \
    [T_INT32] = F3_##verb##Int32, [T_UINT32] = F3_##verb##UInt32, \
    [T_INT64] = F3_##verb##Int64, [T_UINT64] = F3_##verb##UInt64, \
    [T_BOOL8] = F3_##verb##Boolean, [T_STRING] = F3_##verb##String, \
    [T_BINARY] = F3_##verb##Binary}
static const Function GET3[T_COUNT] = VALUE_IDS3(Get);
static const Function SET3[T_COUNT] = VALUE_IDS3(Set);

#define OP_LIMIT (OP_NOTHING + 1)

static const Entry OPS2[OP_LIMIT] = {
    [OP_INSTANTIATE] = {instantiate2, F2_Instantiate},
    [OP_FREE] = {free_instance, F2_FreeInstance},
    [OP_SET_DEBUG_LOGGING] = {debug_logging2, F2_SetDebugLogging},
    [OP_SETUP_EXPERIMENT] = {setup_experiment, F2_SetupExperiment},
    [OP_ENTER_INITIALIZATION] = {plain, F2_EnterInitializationMode},
    [OP_EXIT_INITIALIZATION] = {plain, F2_ExitInitializationMode},
    [OP_TERMINATE] = {plain, F2_Terminate},
    [OP_RESET] = {plain, F2_Reset},
    [OP_GET] = {get_values, F_NONE},
    [OP_SET] = {set_values, F_NONE},
    [OP_DO_STEP] = {do_step2, F2_DoStep},
    [OP_CANCEL_STEP] = {plain, F2_CancelStep},
    [OP_GET_STATE] = {get_state, F2_GetFMUstate},
    [OP_SET_STATE] = {set_state, F2_SetFMUstate},
    [OP_FREE_STATE] = {free_state, F2_FreeFMUstate},
    [OP_SERIALIZED_SIZE] = {serialized_size, F2_SerializedFMUstateSize},
    [OP_SERIALIZE] = {serialize, F2_SerializeFMUstate},
    [OP_DESERIALIZE] = {deserialize, F2_DeSerializeFMUstate},
    [OP_DIRECTIONAL_DERIVATIVE] = {directional2, F2_GetDirectionalDerivative},
    [OP_ENTER_EVENT_MODE] = {plain, F2_EnterEventMode},
    [OP_UPDATE_DISCRETE_STATES] = {new_discrete_states2, F2_NewDiscreteStates},
    [OP_ENTER_CONTINUOUS_TIME_MODE] = {plain, F2_EnterContinuousTimeMode},
    [OP_COMPLETED_INTEGRATOR_STEP] = {completed_step2, F2_CompletedIntegratorStep},
    [OP_SET_TIME] = {set_time, F2_SetTime},
    [OP_SET_CONTINUOUS_STATES] = {set_states, F2_SetContinuousStates},
    [OP_GET_DERIVATIVES] = {get_doubles, F2_GetDerivatives},
    [OP_GET_EVENT_INDICATORS] = {get_doubles, F2_GetEventIndicators},
    [OP_GET_CONTINUOUS_STATES] = {get_doubles, F2_GetContinuousStates},
    [OP_GET_NOMINALS] = {get_doubles, F2_GetNominalsOfContinuousStates},
    [OP_GET_STATUS] = {get_status, F_NONE},
    [OP_COUNT_OF] = {count_of, F_NONE},          /* (as it always was: fmi3 names) */
    [OP_NOTHING] = {nothing, F_NONE},
};

static const Entry OPS3[OP_LIMIT] = {
    [OP_INSTANTIATE] = {instantiate3, F_NONE},
    [OP_FREE] = {free_instance, F3_FreeInstance},
    [OP_SET_DEBUG_LOGGING] = {debug_logging3, F3_SetDebugLogging},
    [OP_SETUP_EXPERIMENT] = {setup_experiment, F2_SetupExperiment},   /* (never sent) */
    [OP_ENTER_INITIALIZATION] = {enter_initialization3, F3_EnterInitializationMode},
    [OP_EXIT_INITIALIZATION] = {plain, F3_ExitInitializationMode},
    [OP_TERMINATE] = {plain, F3_Terminate},
    [OP_RESET] = {plain, F3_Reset},
    [OP_GET] = {get_values, F_NONE},
    [OP_SET] = {set_values, F_NONE},
    [OP_DO_STEP] = {do_step3, F3_DoStep},
    [OP_GET_STATE] = {get_state, F3_GetFMUState},
    [OP_SET_STATE] = {set_state, F3_SetFMUState},
    [OP_FREE_STATE] = {free_state, F3_FreeFMUState},
    [OP_SERIALIZED_SIZE] = {serialized_size, F3_SerializedFMUStateSize},
    [OP_SERIALIZE] = {serialize, F3_SerializeFMUState},
    [OP_DESERIALIZE] = {deserialize, F3_DeserializeFMUState},
    [OP_DIRECTIONAL_DERIVATIVE] = {directional3, F3_GetDirectionalDerivative},
    [OP_ENTER_EVENT_MODE] = {plain, F3_EnterEventMode},
    [OP_UPDATE_DISCRETE_STATES] = {update_discrete_states3, F3_UpdateDiscreteStates},
    [OP_ENTER_CONTINUOUS_TIME_MODE] = {plain, F3_EnterContinuousTimeMode},
    [OP_COMPLETED_INTEGRATOR_STEP] = {completed_step3, F3_CompletedIntegratorStep},
    [OP_SET_TIME] = {set_time, F3_SetTime},
    [OP_SET_CONTINUOUS_STATES] = {set_states, F3_SetContinuousStates},
    [OP_GET_DERIVATIVES] = {get_doubles, F3_GetContinuousStateDerivatives},
    [OP_GET_EVENT_INDICATORS] = {get_doubles, F3_GetEventIndicators},
    [OP_GET_CONTINUOUS_STATES] = {get_doubles, F3_GetContinuousStates},
    [OP_GET_NOMINALS] = {get_doubles, F3_GetNominalsOfContinuousStates},
    [OP_GET_STATUS] = {get_status, F_NONE},      /* (as it always was: fmi2 names) */
    [OP_ENTER_STEP_MODE] = {plain, F3_EnterStepMode},
    [OP_COUNT_OF] = {count_of, F_NONE},
    [OP_NOTHING] = {nothing, F_NONE},
};

static const Standard FMI2 = {GET2, SET2, values2, OPS2};
static const Standard FMI3 = {GET3, SET3, values3, OPS3};

/* A request's op through the standard's table: no op tests a version. */
static int dispatch(uint32_t op, Wire *in, Wire *res)
{
    const Entry *entry = op < OP_LIMIT ? &standard->ops[op] : NULL;
    if (!entry || op == 0) return missing("(an op this server does not know)");
    if (!entry->run) return missing("(a function of the other FMI version)");
    return entry->run(entry->function, in, res);
}

static ChannelHead *channel;            /* the shared channel (protocol.h), or NULL */

static int map_channel(void)
{
    channel = (ChannelHead *)forward_map_shared(getenv("HELI_COSIM_SERVER_CHANNEL"),
                                                CHANNEL_BYTES);   /* (../forward/process.c) */
    return channel != NULL;
}

/* Wait for the next request batch: spin, then sleep on the pipe until woken. 0: the
 * proxy is gone. */
static int wait_request(int in_fd, uint32_t *seen)
{
    static int budget = CHANNEL_SPIN;
    uint32_t seq;
    int polls = 0, slept = 0;
    while ((seq = load_acquire(&channel->request_seq)) == *seen) {
        if (keep_polling(&polls, budget)) continue;
        store_seq(&channel->server_sleeps, 1);
        if (load_seq(&channel->request_seq) == *seen) {
            char wake;
            if (!forward_read_all(in_fd, &wake, 1, 0)) return 0;
        }
        store_seq(&channel->server_sleeps, 0);
        polls = 0;
        slept = 1;
    }
    adapt(&budget, slept);
    *seen = seq;
    return 1;
}

#ifdef _WIN32
static LONG WINAPI crashed(EXCEPTION_POINTERS *e)
{
    fprintf(stderr, "heli_fmu_server: exception 0x%08lx in the FMU\n",
            (unsigned long)e->ExceptionRecord->ExceptionCode);
    fflush(stderr);
    ExitProcess(70);
    return EXCEPTION_EXECUTE_HANDLER;
}
#endif

int main(int argc, char **argv)
{
    if (argc != 3 || (argv[1][0] != '2' && argv[1][0] != '3')) {
        fprintf(stderr, "usage: heli_fmu_server 2|3 LIBRARY\n");
        return 2;
    }
    standard = argv[1][0] == '2' ? &FMI2 : &FMI3;    /* the one place the version is chosen */
#ifdef _WIN32
    SetErrorMode(SEM_FAILCRITICALERRORS | SEM_NOGPFAULTERRORBOX);
    SetUnhandledExceptionFilter(crashed);
    _setmode(0, _O_BINARY);
    _setmode(1, _O_BINARY);
    int in_fd = _dup(0), out_fd = _dup(1);
    _setmode(in_fd, _O_BINARY);
    _setmode(out_fd, _O_BINARY);
    _dup2(2, 1);                          /* the FMU's prints: to stderr */
#else
    int in_fd = dup(0), out_fd = dup(1);
    dup2(2, 1);
#endif
#ifndef _WIN32
    /* An FMU that needs its importer's Python (a plain pythonfmu binary): the master names
     * its libpython and its paths, applied here only (build/out_of_process.py). */
    const char *home = getenv("HELI_COSIM_SERVER_PYTHONHOME");
    const char *path = getenv("HELI_COSIM_SERVER_PYTHONPATH");
    const char *preload = getenv("HELI_COSIM_SERVER_PRELOAD");
    if (home && *home) setenv("PYTHONHOME", home, 1);
    if (path && *path) setenv("PYTHONPATH", path, 1);
    if (preload && *preload && !dlopen(preload, RTLD_NOW | RTLD_GLOBAL))
        fprintf(stderr, "heli_fmu_server: cannot load %s: %s\n", preload, dlerror());
#endif
    library = open_library(argv[2]);
    if (!library) {
#ifdef _WIN32
        fprintf(stderr, "heli_fmu_server: cannot load %s (error %lu)\n", argv[2],
                (unsigned long)GetLastError());
#else
        fprintf(stderr, "heli_fmu_server: cannot load %s: %s\n", argv[2], dlerror());
#endif
        return 3;
    }
    for (int f = 1; f < F_COUNT; f++) resolved[f] = symbol(library, NAMES[f]);
    int shared = map_channel();
    char hello = shared ? 'C' : 'P';          /* tells the proxy which way frames go */
    if (!forward_write_all(out_fd, &hello, 1)) return 0;
    Wire in = {0}, res = {0}, out = {0};
    uint32_t seen = 0;
    for (;;) {
        size_t batch;
        if (shared) {                          /* a batch of frames in the channel */
            if (!wait_request(in_fd, &seen)) break;
            batch = channel->request_size;
            in.size = in.at = 0;
            in.failed = 0;
            put(&in, CHANNEL_REQUEST(channel), batch);
        } else {                               /* one frame from the pipe */
            uint32_t n;
            if (!forward_read_all(in_fd, &n, 4, 0)) break;
            in.size = in.at = 0;
            in.failed = 0;
            wire_reserve(&in, n + 4);
            if (in.failed) break;
            memcpy(in.data, &n, 4);
            if (!forward_read_all(in_fd, in.data + 4, n, 0)) break;
            in.size = n + 4;
        }
        out.size = 0;
        int freed = 0;
        while (in.at + 4 <= in.size && !in.failed) {
            uint32_t n = get_u32(&in);
            size_t end = in.at + n;
            if (end > in.size) break;
            Wire frame = {in.data + in.at, n, n, 0, 0};
            uint32_t op = get_u32(&frame);
            logs.size = 0;
            log_count = 0;
            res.size = 0;
            int status = dispatch(op, &frame, &res);
            fflush(stdout);
            size_t start = out.size;
            put_u32(&out, 0);
            put_i32(&out, status);
            put_u32(&out, log_count);
            put(&out, logs.data, logs.size);
            put(&out, res.data, res.size);
            frame_end(&out, start);
            in.at = end;
            freed = freed || op == OP_FREE;
        }
        if (out.failed) break;
        if (shared) {
            if (out.size > CHANNEL_AREA) break;       /* (the proxy sees the end) */
            memcpy(CHANNEL_REPLY(channel), out.data, out.size);
            channel->reply_size = (uint32_t)out.size;
            store_seq(&channel->reply_seq, channel->reply_seq + 1);
            if (load_seq(&channel->proxy_sleeps)) {
                char wake = 1;
                if (!forward_write_all(out_fd, &wake, 1)) break;
            }
        } else if (!forward_write_all(out_fd, out.data, out.size)) {
            break;
        }
        if (freed) break;
    }
    return 0;
}
