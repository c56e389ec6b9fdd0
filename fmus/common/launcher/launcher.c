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
 *    objects alive through pythonfmu's releases. So the launcher returns fmi2Error: the
 *    instance can be freed or reset (or set to a saved state), the others go on.
 *
 *  - the calls of every communication point (fmi2DoStep, fmi2GetReal, fmi2SetReal) take
 *    a fast path into the Python slave (bridge.c) instead of pythonfmu's wrapper, which
 *    spent 4-7 us of each call; the component handed to the host is ours, wrapping
 *    pythonfmu's.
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

/* -- pythonfmu's binary: the FMI functions we forward to --------------------------------- */

#define FMI2_FUNCTIONS(X) \
    X(Instantiate) X(FreeInstance) X(SetDebugLogging) X(SetupExperiment) \
    X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset) \
    X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) \
    X(SetReal) X(SetInteger) X(SetBoolean) X(SetString) \
    X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize) \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative) \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) \
    X(GetStatus) X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

static struct {
#define FIELD(name) fmi2##name##TYPE *name;
    FMI2_FUNCTIONS(FIELD)
#undef FIELD
} inner;

/* -- the Python C API, resolved at run time ---------------------------------------------- */

static struct {
    int (*IsInitialized)(void);
    void (*InitializeEx)(int);
    void *(*SaveThread)(void);
    void (*RestoreThread)(void *);
    int (*GILStateEnsure)(void);
    void *(*GILStateThisThread)(void);
    void (*ThreadStateClear)(void *);
    void (*ThreadStateDeleteCurrent)(void);
} py;

static void (*release_keeper)(void);   /* pythonfmu's finalizePythonInterpreter */

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static int ready;                   /* Python up and pythonfmu's binary loaded */
static int live_instances;
static pthread_key_t thread_key;
static int thread_key_made;
static void *inner_handle;          /* pythonfmu's binary */
static __thread int thread_attached;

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

/* This binary's folder and file name without ".so" (dladdr on a function of ours). */
static int own_path(char *dir, size_t dir_size, char *stem, size_t stem_size)
{
    Dl_info info;
    if (!dladdr((void *)own_path, &info) || !info.dli_fname) return 0;
    const char *slash = strrchr(info.dli_fname, '/');
    const char *name = slash ? slash + 1 : info.dli_fname;
    snprintf(dir, dir_size, "%.*s", slash ? (int)(slash - info.dli_fname) : 1,
             slash ? info.dli_fname : ".");
    snprintf(stem, stem_size, "%s", name);
    char *dot = strstr(stem, ".so");
    if (dot) *dot = '\0';
    return 1;
}

/* "key=value" from the build's record beside the binary. */
static int recorded(const char *dir, const char *stem, const char *key, char *out, size_t size)
{
    char path[PATH_MAX], line[PATH_MAX + 64];
    size_t n = strlen(key);
    snprintf(path, sizeof path, "%s/%s.python.cfg", dir, stem);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    int found = 0;
    while (!found && fgets(line, sizeof line, f)) {
        if (strncmp(line, key, n) == 0 && line[n] == '=') {
            line[strcspn(line, "\r\n")] = '\0';
            snprintf(out, size, "%s", line + n + 1);
            found = 1;
        }
    }
    fclose(f);
    return found;
}

static void *python_handle = RTLD_DEFAULT;

static void *python_symbol(const char *name) { return dlsym(python_handle, name); }

static int resolve_python(void *handle)
{
    void *h = python_handle = handle ? handle : RTLD_DEFAULT;
#define RESOLVE(field, symbol) if (!(*(void **)&py.field = dlsym(h, symbol))) return 0;
    RESOLVE(IsInitialized, "Py_IsInitialized")
    RESOLVE(InitializeEx, "Py_InitializeEx")
    RESOLVE(SaveThread, "PyEval_SaveThread")
    RESOLVE(RestoreThread, "PyEval_RestoreThread")
    RESOLVE(GILStateEnsure, "PyGILState_Ensure")
    RESOLVE(GILStateThisThread, "PyGILState_GetThisThreadState")
    RESOLVE(ThreadStateClear, "PyThreadState_Clear")
    RESOLVE(ThreadStateDeleteCurrent, "PyThreadState_DeleteCurrent")
#undef RESOLVE
    bridge_resolve(python_symbol);            /* without it, pythonfmu's path serves all */
    return 1;
}

static void thread_ends(void *tstate)
{
    /* The thread state kept by attach_thread: take the GIL with it, clear and delete it
     * (which releases the GIL). Unlike PyGILState_Release this does not look the state up
     * in Python's per-thread slot, which glibc may already have emptied. */
    py.RestoreThread(tstate);
    py.ThreadStateClear(tstate);
    py.ThreadStateDeleteCurrent();
}

static void release_at_exit(void)
{
    if (release_keeper) release_keeper();
}

/* Runs when the host unloads this library (dlclose), and at exit. */
__attribute__((destructor)) static void unloading(void)
{
    pthread_mutex_lock(&lock);
    if (thread_key_made) pthread_key_delete(thread_key);   /* no destructor into unmapped code */
    thread_key_made = 0;
    if (inner_handle && live_instances == 0) {
        release_at_exit();
        dlclose(inner_handle);              /* (a no-op at exit: glibc keeps it mapped) */
        inner_handle = NULL;
    }
    ready = 0;
    pthread_mutex_unlock(&lock);
}

/* Start Python if nobody has, load pythonfmu's binary. Returns NULL or an error message. */
static const char *prepare(char *error, size_t size)
{
    char dir[PATH_MAX], stem[256], lib[PATH_MAX], home[PATH_MAX], inner_path[PATH_MAX];
    if (!own_path(dir, sizeof dir, stem, sizeof stem))
        return "cannot find the FMU binary's own folder (dladdr)";
    if (!resolve_python(NULL)) {               /* the host has no libpython: load one */
        /* $HELI_COSIM_LIBPYTHON, else the build's libpython, else its soname on the
         * library path (the same Python version installed elsewhere) */
        const char *env = getenv("HELI_COSIM_LIBPYTHON");
        void *handle = NULL;
        if (env && *env) {
            snprintf(lib, sizeof lib, "%s", env);
            handle = dlopen(lib, RTLD_NOW | RTLD_GLOBAL);
        } else {
            if (recorded(dir, stem, "libpython", lib, sizeof lib))
                handle = dlopen(lib, RTLD_NOW | RTLD_GLOBAL);
            if (!handle && recorded(dir, stem, "soname", lib, sizeof lib))
                handle = dlopen(lib, RTLD_NOW | RTLD_GLOBAL);
        }
        if (!handle) {
            snprintf(error, size, "cannot load libpython (%s; set HELI_COSIM_LIBPYTHON to the "
                     "Python 3 shared library to use): %s", lib, dlerror());
            return error;
        }
        if (!resolve_python(handle)) {
            snprintf(error, size, "%s is not a Python 3 library", lib);
            return error;
        }
    }
    if (!py.IsInitialized()) {
        if (!getenv("PYTHONHOME") && recorded(dir, stem, "home", home, sizeof home)
            && access(home, R_OK) == 0)
            setenv("PYTHONHOME", home, 0);
        py.InitializeEx(0);                    /* no signal handlers in a foreign host */
        if (!py.IsInitialized()) return "the Python interpreter did not start (PYTHONHOME?)";
        py.SaveThread();                       /* release the GIL; this thread keeps its state */
    }
    if (pthread_key_create(&thread_key, thread_ends) != 0) return "pthread_key_create failed";
    thread_key_made = 1;
    snprintf(inner_path, sizeof inner_path, "%s/%s.pythonfmu.so", dir, stem);
    void *handle = inner_handle = dlopen(inner_path, RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        snprintf(error, size, "cannot load pythonfmu's binary %s: %s", inner_path, dlerror());
        return error;
    }
#define LOAD(name) \
    if (!(*(void **)&inner.name = dlsym(handle, "fmi2" #name))) { \
        snprintf(error, size, "%s has no fmi2" #name, inner_path); return error; }
    FMI2_FUNCTIONS(LOAD)
#undef LOAD
    *(void **)&release_keeper = dlsym(handle, "finalizePythonInterpreter");
    /* Registered after pythonfmu's binary was loaded, so it runs before that binary's
     * static destructors, also when the host exits without freeing its instances. */
    atexit(release_at_exit);
    return NULL;
}

/* Give the calling thread one Python thread state for its lifetime. */
static void attach_thread(void)
{
    if (thread_attached) return;
    thread_attached = 1;
    if (py.GILStateThisThread()) return;       /* a Python thread, or the one that started it */
    py.GILStateEnsure();
    pthread_setspecific(thread_key, py.SaveThread());
}

/* file:///a/b, file:/a/b, file://localhost/a/b, percent-encoded, or a bare path -> /a/b */
static int resource_path(const char *uri, char *out, size_t size)
{
    const char *p = uri;
    if (!uri || !*uri) return 0;
    if (strncmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//", 2) == 0) {
            p += 2;
            if (strncmp(p, "localhost/", 10) == 0) p += 9;
            else if (*p != '/') return 0;      /* a remote host */
        }
    } else if (strstr(p, "://")) {
        return 0;                              /* http:// and the like */
    }
    size_t n = 0;
    for (; *p && n + 1 < size; p++) {
        unsigned hex;
        if (p[0] == '%' && p[1] && p[2] && sscanf(p + 1, "%2x", &hex) == 1) {
            out[n++] = (char)hex;
            p += 2;
        } else {
            out[n++] = *p;
        }
    }
    out[n] = '\0';
    return *p == '\0' && out[0] == '/';
}

/* -- the FMI 2.0 functions ----------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* What the host holds: pythonfmu's instance and our fast path into its slave. */
typedef struct {
    fmi2Component inner;
    Bridge *bridge;          /* NULL: every call goes to pythonfmu */
} Instance;

#define INNER(c) (((Instance *)(c))->inner)

/* The FMU's entry module, named in resources/slavemodule.txt. */
static int entry_module(const char *resources, char *out, size_t size)
{
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/slavemodule.txt", resources);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    int ok = fgets(out, (int)size, f) != NULL;
    fclose(f);
    out[strcspn(out, "\r\n")] = '\0';
    return ok && *out;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String uri, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    char path[PATH_MAX], check[PATH_MAX + 32], error[PATH_MAX + 256], module[256];
    if (!resource_path(uri, path, sizeof path)) {
        report(cb, name, "fmi2Instantiate: resource location '%s' is not a local file URI "
               "or absolute path", uri ? uri : "(null)");
        return NULL;
    }
    snprintf(check, sizeof check, "%s/slavemodule.txt", path);
    if (access(check, R_OK) != 0 || !entry_module(path, module, sizeof module)) {
        report(cb, name, "fmi2Instantiate: resource location '%s' (%s) does not hold this "
               "FMU's resources (no slavemodule.txt)", uri, path);
        return NULL;
    }
    pthread_mutex_lock(&lock);
    const char *problem = ready ? NULL : prepare(error, sizeof error);
    if (!problem) ready = 1;
    pthread_mutex_unlock(&lock);
    if (problem) {
        report(cb, name, "fmi2Instantiate: %s", problem);
        return NULL;
    }
    attach_thread();
    Instance *instance = calloc(1, sizeof *instance);
    if (!instance) {
        report(cb, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    instance->inner = inner.Instantiate(name, type, guid, path, cb, visible, logging);
    if (!instance->inner) {
        free(instance);
        return NULL;
    }
    instance->bridge = bridge_attach(module, name, cb, logging);
    pthread_mutex_lock(&lock);
    live_instances++;
    pthread_mutex_unlock(&lock);
    return instance;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (!c) return;
    attach_thread();
    Instance *instance = c;
    bridge_free(instance->bridge);
    inner.FreeInstance(instance->inner);
    free(instance);
    pthread_mutex_lock(&lock);
    /* The last instance gone: empty pythonfmu's interpreter keeper now (it holds no
     * interpreter, ours runs on), so that neither exit path can free it twice. A new
     * instance makes a new keeper. */
    if (--live_instances == 0 && release_keeper) release_keeper();
    pthread_mutex_unlock(&lock);
}

/* A failed call of one instance is fmi2Error, not pythonfmu's fmi2Fatal (see above). */
static fmi2Status instance_status(fmi2Status status)
{
    return status == fmi2Fatal ? fmi2Error : status;
}

#define FORWARD(name, params, args) \
    fmi2Status fmi2##name params { \
        if (!c) return fmi2Error; \
        attach_thread(); \
        return instance_status(inner.name args); \
    }

/* -- the fast path: every communication point ------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean np)
{
    if (!c) return fmi2Error;
    attach_thread();
    Instance *instance = c;
    if (instance->bridge) return bridge_do_step(instance->bridge, t, h);
    return instance_status(inner.DoStep(instance->inner, t, h, np));
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    fmi2Status status;
    if (!c) return fmi2Error;
    attach_thread();
    Instance *instance = c;
    if (instance->bridge && bridge_get_real(instance->bridge, vr, n, v, &status)) return status;
    return instance_status(inner.GetReal(instance->inner, vr, n, v));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real v[])
{
    fmi2Status status;
    if (!c) return fmi2Error;
    attach_thread();
    Instance *instance = c;
    if (instance->bridge && bridge_set_real(instance->bridge, vr, n, v, &status)) return status;
    return instance_status(inner.SetReal(instance->inner, vr, n, v));
}

/* fmi2Reset makes a new slave (pythonfmu), which the fast path takes up. */
fmi2Status fmi2Reset(fmi2Component c)
{
    if (!c) return fmi2Error;
    attach_thread();
    Instance *instance = c;
    fmi2Status status = instance_status(inner.Reset(instance->inner));
    if (instance->bridge && !bridge_reattach(instance->bridge)) {
        bridge_free(instance->bridge);
        instance->bridge = NULL;
    }
    return status;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[])
{
    if (!c) return fmi2Error;
    attach_thread();
    Instance *instance = c;
    if (instance->bridge) bridge_set_logging(instance->bridge, on);
    return instance_status(inner.SetDebugLogging(instance->inner, on, n, categories));
}

/* The step's outcome is known here when the fast path stepped. */
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    if (!c) return fmi2Error;
    attach_thread();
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
    attach_thread();
    Instance *instance = c;
    if (instance->bridge && k == fmi2Terminated) {
        *v = bridge_terminated(instance->bridge) ? fmi2True : fmi2False;
        return fmi2OK;
    }
    return instance_status(inner.GetBooleanStatus(instance->inner, k, v));
}

/* -- everything else: pythonfmu's binary --------------------------------------------------- */

FORWARD(SetupExperiment, (fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start,
                          fmi2Boolean sd, fmi2Real stop), (INNER(c), td, tol, start, sd, stop))
FORWARD(EnterInitializationMode, (fmi2Component c), (INNER(c)))
FORWARD(ExitInitializationMode, (fmi2Component c), (INNER(c)))
FORWARD(Terminate, (fmi2Component c), (INNER(c)))
FORWARD(GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]),
        (INNER(c), vr, n, v))
FORWARD(GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]),
        (INNER(c), vr, n, v))
FORWARD(GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]),
        (INNER(c), vr, n, v))
FORWARD(SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                     const fmi2Integer v[]), (INNER(c), vr, n, v))
FORWARD(SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                     const fmi2Boolean v[]), (INNER(c), vr, n, v))
FORWARD(SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                    const fmi2String v[]), (INNER(c), vr, n, v))
FORWARD(GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (INNER(c), s))
FORWARD(SetFMUstate, (fmi2Component c, fmi2FMUstate s), (INNER(c), s))
FORWARD(FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (INNER(c), s))
FORWARD(SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *size),
        (INNER(c), s, size))
FORWARD(SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size),
        (INNER(c), s, b, size))
FORWARD(DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s),
        (INNER(c), b, size, s))
FORWARD(GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                   const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                   fmi2Real dz[]), (INNER(c), u, nu, z, nz, dv, dz))
FORWARD(SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                  const fmi2Integer o[], const fmi2Real v[]),
        (INNER(c), vr, n, o, v))
FORWARD(GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Integer o[], fmi2Real v[]), (INNER(c), vr, n, o, v))
FORWARD(CancelStep, (fmi2Component c), (INNER(c)))
FORWARD(GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (INNER(c), k, v))
FORWARD(GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v),
        (INNER(c), k, v))
FORWARD(GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v),
        (INNER(c), k, v))
