/* The launchers' fast path into our Python slaves, for the calls a master makes at every
 * communication point: fmi2DoStep, fmi2GetReal, fmi2SetReal, and their FMI 3.0 namesakes
 * fmi3DoStep, fmi3GetFloat64, fmi3SetFloat64 (pythonfmu3 has pythonfmu's design).
 *
 * pythonfmu's binary spends 4-7 us a call between the host and the slave's Python method:
 * it builds Python lists of value references and values element by element, looks up the
 * method by name, takes the GIL through a std::function, and drains the log queue after
 * every call. Here, per instance:
 *  - the slave object is taken once, right after pythonfmu made it (instantiation,
 *    reset): our slave (common/facade.py) leaves itself in a per-thread slot that the entry module's
 *    _heli_take_new_instance() empties;
 *  - do_step is a bound method cached once and called with vectorcall;
 *  - for each array of value references a host passes to get or set Reals (a master
 *    passes the same few arrays at every step) the slave makes one Python callable once,
 *    an operator.attrgetter over the model for reads, one checked setter for the inputs;
 *    an array it has no fast callable for (parameters set, other types) goes to pythonfmu;
 *  - log messages are passed to the FMI logger only when the slave queued some, as
 *    pythonfmu does: only with debug logging on; an error is always reported.
 * A Python exception is an error status with the exception's message (the instance stays
 * usable, see fmus/common/facade.py); a do_step that returns False is a discard.
 *
 * Values pass unchanged (C double <-> Python float), so results are bit-identical to
 * pythonfmu's path.
 *
 * Model exchange, which pythonfmu 0.7 does not have, goes this way only: the FMI 2.0
 * launcher's fmi2SetTime, fmi2GetDerivatives, ... call the slave's exchange_* methods
 * (bridge_call_real and the others below). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "bridge.h"

typedef void PyObject;
typedef long Py_ssize_t;

static struct {
    int (*GILStateEnsure)(void);
    void (*GILStateRelease)(int);
    PyObject *(*ImportModule)(const char *);
    PyObject *(*GetAttrString)(PyObject *, const char *);
    PyObject *(*Vectorcall)(PyObject *, PyObject *const *, size_t, PyObject *);
    PyObject *(*FloatFromDouble)(double);
    double (*FloatAsDouble)(PyObject *);
    PyObject *(*LongFromLong)(long);
    PyObject *(*TupleNew)(Py_ssize_t);
    int (*TupleSetItem)(PyObject *, Py_ssize_t, PyObject *);
    PyObject *(*TupleGetItem)(PyObject *, Py_ssize_t);
    Py_ssize_t (*ListSize)(PyObject *);
    PyObject *(*ListGetItem)(PyObject *, Py_ssize_t);
    int (*ListSetSlice)(PyObject *, Py_ssize_t, Py_ssize_t, PyObject *);
    void (*IncRef)(PyObject *);
    void (*DecRef)(PyObject *);
    PyObject *(*ErrOccurred)(void);
    void (*ErrFetch)(PyObject **, PyObject **, PyObject **);
    void (*ErrNormalize)(PyObject **, PyObject **, PyObject **);
    void (*ErrClear)(void);
    PyObject *(*Str)(PyObject *);
    const char *(*UnicodeAsUTF8)(PyObject *);
    int (*IsTrue)(PyObject *);
    long (*LongAsLong)(PyObject *);
    PyObject *None;
} api;

static int api_ready;

int bridge_resolve(void *(*lookup)(const char *))
{
#define RESOLVE(field, symbol) if (!(*(void **)&api.field = lookup(symbol))) return 0;
    RESOLVE(GILStateEnsure, "PyGILState_Ensure")
    RESOLVE(GILStateRelease, "PyGILState_Release")
    RESOLVE(ImportModule, "PyImport_ImportModule")
    RESOLVE(GetAttrString, "PyObject_GetAttrString")
    RESOLVE(Vectorcall, "PyObject_Vectorcall")
    RESOLVE(FloatFromDouble, "PyFloat_FromDouble")
    RESOLVE(FloatAsDouble, "PyFloat_AsDouble")
    RESOLVE(LongFromLong, "PyLong_FromLong")
    RESOLVE(TupleNew, "PyTuple_New")
    RESOLVE(TupleSetItem, "PyTuple_SetItem")
    RESOLVE(TupleGetItem, "PyTuple_GetItem")
    RESOLVE(ListSize, "PyList_Size")
    RESOLVE(ListGetItem, "PyList_GetItem")
    RESOLVE(ListSetSlice, "PyList_SetSlice")
    RESOLVE(IncRef, "Py_IncRef")
    RESOLVE(DecRef, "Py_DecRef")
    RESOLVE(ErrOccurred, "PyErr_Occurred")
    RESOLVE(ErrFetch, "PyErr_Fetch")
    RESOLVE(ErrNormalize, "PyErr_NormalizeException")
    RESOLVE(ErrClear, "PyErr_Clear")
    RESOLVE(Str, "PyObject_Str")
    RESOLVE(UnicodeAsUTF8, "PyUnicode_AsUTF8")
    RESOLVE(IsTrue, "PyObject_IsTrue")
    RESOLVE(LongAsLong, "PyLong_AsLong")
    RESOLVE(None, "_Py_NoneStruct")
#undef RESOLVE
    api_ready = 1;
    return 1;
}

#define ACCESS_SLOTS 8

typedef struct {
    size_t n;
    unsigned int *vr;           /* the host's array, copied */
    PyObject *call;             /* the fast callable, or NULL: pythonfmu's path */
} Access;

struct Bridge {
    char module[256];           /* the FMU's entry module */
    BridgeLogger *logger;       /* the launcher's adapter to the host's logger */
    void *context;
    int logging;
    PyObject *slave, *do_step, *log_queue;
    Access get[ACCESS_SLOTS], set[ACCESS_SLOTS];
    double last_successful_time;
    int terminated;             /* a do_step returned False */
};

static void clear(PyObject **object)
{
    if (*object) api.DecRef(*object);
    *object = NULL;
}

static void forget_accesses(Bridge *b)
{
    for (int i = 0; i < ACCESS_SLOTS; i++) {
        clear(&b->get[i].call);
        clear(&b->set[i].call);
        free(b->get[i].vr);
        free(b->set[i].vr);
        b->get[i] = (Access){0};
        b->set[i] = (Access){0};
    }
}

static void release_slave(Bridge *b)
{
    forget_accesses(b);
    clear(&b->do_step);
    clear(&b->log_queue);
    clear(&b->slave);
}

/* The slave pythonfmu has just made on this thread (GIL held); 0 if there is none. */
static int take_slave(Bridge *b)
{
    release_slave(b);
    PyObject *module = api.ImportModule(b->module);
    PyObject *take = module ? api.GetAttrString(module, "_heli_take_new_instance") : NULL;
    PyObject *slave = take ? api.Vectorcall(take, NULL, 0, NULL) : NULL;
    if (module) api.DecRef(module);
    if (take) api.DecRef(take);
    if (!slave || slave == api.None) {
        if (slave) api.DecRef(slave);
        api.ErrClear();
        return 0;
    }
    b->slave = slave;
    b->do_step = api.GetAttrString(slave, "do_step");
    b->log_queue = api.GetAttrString(slave, "log_queue");
    if (!b->do_step || !b->log_queue) {
        api.ErrClear();
        release_slave(b);
        return 0;
    }
    return 1;
}

Bridge *bridge_attach(const char *module, BridgeLogger *logger, void *context, int logging)
{
    if (!api_ready) return NULL;
    Bridge *b = calloc(1, sizeof *b);
    if (!b) return NULL;
    snprintf(b->module, sizeof b->module, "%s", module);
    b->logger = logger;
    b->context = context;
    b->logging = logging;
    int g = api.GILStateEnsure();
    int ok = take_slave(b);
    api.GILStateRelease(g);
    if (!ok) {
        free(b);
        return NULL;
    }
    return b;
}

Bridge *bridge_reattach(Bridge *b)
{
    if (!b) return NULL;
    int g = api.GILStateEnsure();
    int ok = take_slave(b);
    api.GILStateRelease(g);
    b->terminated = 0;
    if (!ok) bridge_free(b);
    return ok ? b : NULL;
}

void bridge_free(Bridge *b)
{
    if (!b) return;
    int g = api.GILStateEnsure();
    release_slave(b);
    api.GILStateRelease(g);
    free(b);
}

void bridge_set_logging(Bridge *b, int on) { b->logging = on; }

/* -- messages -------------------------------------------------------------------------------- */

static void log_text(Bridge *b, int status, const char *category, const char *text)
{
    if (b->logger) b->logger(b->context, status, category, text);
}

/* What the slave queued (pythonfmu's LogMsg: status, category, msg), as pythonfmu's
 * binary passes it: to the logger with debug logging on, dropped otherwise. */
static void drain_log(Bridge *b)
{
    Py_ssize_t n = api.ListSize(b->log_queue);
    if (n <= 0) return;
    for (Py_ssize_t i = 0; b->logging && i < n; i++) {
        PyObject *item = api.ListGetItem(b->log_queue, i);
        PyObject *msg = api.GetAttrString(item, "msg");
        PyObject *category = api.GetAttrString(item, "category");
        PyObject *status = api.GetAttrString(item, "status");
        const char *text = msg ? api.UnicodeAsUTF8(msg) : NULL;
        const char *cat = category && category != api.None ? api.UnicodeAsUTF8(category) : "";
        long level = status ? api.LongAsLong(status) : 0;
        if (text) log_text(b, (int)level, cat ? cat : "", text);
        if (msg) api.DecRef(msg);
        if (category) api.DecRef(category);
        if (status) api.DecRef(status);
        api.ErrClear();
    }
    api.ListSetSlice(b->log_queue, 0, n, NULL);
}

/* The pending Python exception as an error, its message to the logger: a ValueError's
 * text as it is (ours name instance, block and variable), others with their type. */
static int python_error(Bridge *b, const char *call)
{
    PyObject *type = NULL, *value = NULL, *traceback = NULL;
    char text[2048];
    api.ErrFetch(&type, &value, &traceback);
    api.ErrNormalize(&type, &value, &traceback);
    PyObject *type_name = type ? api.GetAttrString(type, "__name__") : NULL;
    PyObject *str = value ? api.Str(value) : NULL;
    const char *kind = type_name ? api.UnicodeAsUTF8(type_name) : "exception";
    const char *message = str ? api.UnicodeAsUTF8(str) : "(no message)";
    if (kind && strcmp(kind, "ValueError") == 0)
        snprintf(text, sizeof text, "%s", message ? message : "");
    else
        snprintf(text, sizeof text, "%s: %s", kind ? kind : "exception", message ? message : "");
    if (type_name) api.DecRef(type_name);
    if (str) api.DecRef(str);
    if (type) api.DecRef(type);
    if (value) api.DecRef(value);
    if (traceback) api.DecRef(traceback);
    api.ErrClear();
    drain_log(b);
    log_text(b, BRIDGE_ERROR, "logStatusError", text);
    (void)call;
    return BRIDGE_ERROR;
}

/* -- the calls -------------------------------------------------------------------------------- */

int bridge_do_step(Bridge *b, double t, double h)
{
    int g = api.GILStateEnsure();
    PyObject *args[2] = {api.FloatFromDouble(t), api.FloatFromDouble(h)};
    PyObject *result = api.Vectorcall(b->do_step, args, 2, NULL);
    api.DecRef(args[0]);
    api.DecRef(args[1]);
    int status;
    if (!result) {
        status = python_error(b, "doStep");
    } else {
        status = api.IsTrue(result) ? BRIDGE_OK : BRIDGE_DISCARD;
        api.DecRef(result);
        drain_log(b);
    }
    api.GILStateRelease(g);
    if (status == BRIDGE_OK) b->last_successful_time = t + h;
    else if (status == BRIDGE_DISCARD) { b->last_successful_time = t; b->terminated = 1; }
    return status;
}

/* The fast callable of a value-reference array, made once by the slave's
 * _bridge_reader/_bridge_writer (GIL held); NULL where pythonfmu's path serves it. */
static Access *access_for(Bridge *b, Access *slots, const char *maker,
                          const unsigned int vr[], size_t n)
{
    for (int i = 0; i < ACCESS_SLOTS; i++) {
        Access *a = &slots[i];
        if (a->vr && a->n == n && memcmp(a->vr, vr, n * sizeof *vr) == 0) return a;
    }
    int free_slot = -1;
    for (int i = 0; i < ACCESS_SLOTS && free_slot < 0; i++)
        if (!slots[i].vr) free_slot = i;
    if (free_slot < 0 || n == 0) return NULL;       /* too many patterns: pythonfmu's path */
    Access *a = &slots[free_slot];
    a->vr = malloc(n * sizeof *vr);
    if (!a->vr) return NULL;
    memcpy(a->vr, vr, n * sizeof *vr);
    a->n = n;
    PyObject *refs = api.TupleNew((Py_ssize_t)n);
    for (size_t i = 0; refs && i < n; i++)
        api.TupleSetItem(refs, (Py_ssize_t)i, api.LongFromLong((long)vr[i]));
    PyObject *make = api.GetAttrString(b->slave, maker);
    PyObject *call = make && refs ? api.Vectorcall(make, &refs, 1, NULL) : NULL;
    if (make) api.DecRef(make);
    if (refs) api.DecRef(refs);
    if (call == api.None) {
        api.DecRef(call);
        call = NULL;
    }
    api.ErrClear();
    a->call = call;
    return a;
}

int bridge_get_real(Bridge *b, const unsigned int vr[], size_t n, double value[], int *status)
{
    int g = api.GILStateEnsure();
    Access *a = access_for(b, b->get, "_bridge_reader", vr, n);
    if (!a || !a->call) {
        api.GILStateRelease(g);
        return 0;
    }
    PyObject *result = api.Vectorcall(a->call, NULL, 0, NULL);
    *status = BRIDGE_OK;
    if (!result) {
        *status = python_error(b, "getReal");
    } else if (n == 1) {                   /* attrgetter of one name: the value itself */
        value[0] = api.FloatAsDouble(result);
    } else {
        for (size_t i = 0; i < n; i++)
            value[i] = api.FloatAsDouble(api.TupleGetItem(result, (Py_ssize_t)i));
    }
    if (result) {
        api.DecRef(result);
        *status = api.ErrOccurred() ? python_error(b, "getReal") : BRIDGE_OK;
    }
    api.GILStateRelease(g);
    return 1;
}

int bridge_set_real(Bridge *b, const unsigned int vr[], size_t n, const double value[],
                    int *status)
{
    int g = api.GILStateEnsure();
    Access *a = access_for(b, b->set, "_bridge_writer", vr, n);
    if (!a || !a->call) {
        api.GILStateRelease(g);
        return 0;
    }
    PyObject *values = api.TupleNew((Py_ssize_t)n);
    for (size_t i = 0; i < n; i++)
        api.TupleSetItem(values, (Py_ssize_t)i, api.FloatFromDouble(value[i]));
    PyObject *result = api.Vectorcall(a->call, &values, 1, NULL);
    api.DecRef(values);
    if (!result) {
        *status = python_error(b, "setReal");
    } else {
        api.DecRef(result);
        drain_log(b);
        *status = BRIDGE_OK;
    }
    api.GILStateRelease(g);
    return 1;
}

/* -- model exchange: the slave's exchange_* methods ------------------------------------------ */

/* Call slave.<method>(*args) (GIL held): its result, or NULL with the error reported. */
static PyObject *call_method(Bridge *b, const char *method, PyObject *const *args, size_t n)
{
    PyObject *bound = api.GetAttrString(b->slave, method);
    PyObject *result = bound ? api.Vectorcall(bound, args, n, NULL) : NULL;
    if (bound) api.DecRef(bound);
    if (!result) python_error(b, method);
    return result;
}

/* The status of a call whose result is not needed (GIL held; the result released). */
static int done(Bridge *b, PyObject *result)
{
    if (!result) return BRIDGE_ERROR;
    api.DecRef(result);
    drain_log(b);
    return BRIDGE_OK;
}

int bridge_call_real(Bridge *b, const char *method, double value)
{
    int g = api.GILStateEnsure();
    PyObject *arg = api.FloatFromDouble(value);
    int status = done(b, call_method(b, method, &arg, 1));
    api.DecRef(arg);
    api.GILStateRelease(g);
    return status;
}

int bridge_call_flag(Bridge *b, const char *method, int *flag)
{
    int g = api.GILStateEnsure();
    PyObject *result = call_method(b, method, NULL, 0);
    if (result) *flag = api.IsTrue(result) == 1;
    int status = done(b, result);
    api.GILStateRelease(g);
    return status;
}

int bridge_set_vector(Bridge *b, const char *method, const double value[], size_t n)
{
    int g = api.GILStateEnsure();
    PyObject *values = api.TupleNew((Py_ssize_t)n);
    for (size_t i = 0; values && i < n; i++)
        api.TupleSetItem(values, (Py_ssize_t)i, api.FloatFromDouble(value[i]));
    int status = values ? done(b, call_method(b, method, &values, 1)) : BRIDGE_ERROR;
    if (values) api.DecRef(values);
    api.GILStateRelease(g);
    return status;
}

int bridge_get_vector(Bridge *b, const char *method, double value[], size_t n)
{
    int g = api.GILStateEnsure();
    PyObject *result = call_method(b, method, NULL, 0);
    int status = result ? BRIDGE_OK : BRIDGE_ERROR;
    if (result && api.ListSize(result) != (Py_ssize_t)n) {
        char text[256];
        snprintf(text, sizeof text, "%s: asked for %zu values; the FMU has %ld", method, n,
                 (long)api.ListSize(result));
        api.ErrClear();
        log_text(b, BRIDGE_ERROR, "logStatusError", text);
        status = BRIDGE_ERROR;
    } else if (result) {
        for (size_t i = 0; i < n; i++)
            value[i] = api.FloatAsDouble(api.ListGetItem(result, (Py_ssize_t)i));
        status = api.ErrOccurred() ? python_error(b, method) : BRIDGE_OK;
        drain_log(b);
    }
    if (result) api.DecRef(result);
    api.GILStateRelease(g);
    return status;
}

double bridge_last_successful_time(const Bridge *b) { return b->last_successful_time; }
int bridge_terminated(const Bridge *b) { return b->terminated; }
