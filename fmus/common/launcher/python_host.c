/* What the FMI 2.0 and FMI 3.0 launchers share (see launcher.c for why each part is
 * there): libpython loaded if the host has none, the interpreter started once, one Python
 * thread state per calling thread for its lifetime, deleted safely when the thread ends,
 * and pythonfmu's (or pythonfmu3's) binary loaded from beside ours and unloaded with it.
 * Compiled into each launcher binary, so each has its own copy of this state. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "process.h"
#include "python_host.h"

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

/* "key=value" from the build's record beside the binary. */
static int recorded(const char *key, char *out, size_t size)
{
    char path[PATH_MAX], line[PATH_MAX + 64];
    size_t n = strlen(key);
    if (!forward_sibling((void *)recorded, ".python.cfg", path, sizeof path)) return 0;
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

void *host_python_symbol(const char *name) { return dlsym(python_handle, name); }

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

/* Start Python if nobody has, load pythonfmu's binary and its FMI functions (load).
 * Returns NULL or an error message. */
static const char *prepare(int (*load)(void *, const char *, char *, size_t), char *error,
                           size_t size)
{
    char lib[PATH_MAX], home[PATH_MAX], inner_path[PATH_MAX];
    /* pythonfmu's binary lies beside ours (../forward/process.c) */
    if (!forward_sibling((void *)prepare, ".pythonfmu.so", inner_path, sizeof inner_path))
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
            if (recorded("libpython", lib, sizeof lib))
                handle = dlopen(lib, RTLD_NOW | RTLD_GLOBAL);
            if (!handle && recorded("soname", lib, sizeof lib))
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
        if (!getenv("PYTHONHOME") && recorded("home", home, sizeof home)
            && access(home, R_OK) == 0)
            setenv("PYTHONHOME", home, 0);
        py.InitializeEx(0);                    /* no signal handlers in a foreign host */
        if (!py.IsInitialized()) return "the Python interpreter did not start (PYTHONHOME?)";
        py.SaveThread();                       /* release the GIL; this thread keeps its state */
    }
    if (pthread_key_create(&thread_key, thread_ends) != 0) return "pthread_key_create failed";
    thread_key_made = 1;
    void *handle = inner_handle = dlopen(inner_path, RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
        snprintf(error, size, "cannot load pythonfmu's binary %s: %s", inner_path, dlerror());
        return error;
    }
    if (!load(handle, inner_path, error, size)) return error;
    *(void **)&release_keeper = dlsym(handle, "finalizePythonInterpreter");
    /* Registered after pythonfmu's binary was loaded, so it runs before that binary's
     * static destructors, also when the host exits without freeing its instances. */
    atexit(release_at_exit);
    return NULL;
}

void host_attach_thread(void)
{
    if (thread_attached) return;
    thread_attached = 1;
    if (py.GILStateThisThread()) return;       /* a Python thread, or the one that started it */
    py.GILStateEnsure();
    pthread_setspecific(thread_key, py.SaveThread());
}

void *host_prepare(int (*load)(void *, const char *, char *, size_t), char *error, size_t size)
{
    pthread_mutex_lock(&lock);
    const char *problem = ready ? NULL : prepare(load, error, size);
    if (!problem) ready = 1;
    else if (problem != error) snprintf(error, size, "%s", problem);
    pthread_mutex_unlock(&lock);
    return problem ? NULL : inner_handle;
}

void host_instance_made(void)
{
    pthread_mutex_lock(&lock);
    live_instances++;
    pthread_mutex_unlock(&lock);
}

void host_instance_freed(void)
{
    pthread_mutex_lock(&lock);
    /* The last instance gone: empty pythonfmu's interpreter keeper now (it holds no
     * interpreter, ours runs on), so that neither exit path can free it twice. A new
     * instance makes a new keeper. */
    if (--live_instances == 0 && release_keeper) release_keeper();
    pthread_mutex_unlock(&lock);
}

int host_entry_module(const char *resources, char *out, size_t size)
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

int host_file_contains(const char *path, const char *text)
{
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    size_t n = strlen(text), kept = 0, got;
    char buf[8192 + 256];
    int found = 0;
    /* blocks of the file, each after the last n - 1 bytes of the one before */
    while (!found && n < 256 && (got = fread(buf + kept, 1, 8192, f)) > 0) {
        buf[kept + got] = '\0';
        found = strstr(buf, text) != NULL;
        size_t total = kept + got;
        kept = total < n - 1 ? total : n - 1;
        memmove(buf, buf + total - kept, kept);
    }
    fclose(f);
    return found;
}

int host_model_exchange(const char *resources)
{
    char module[256], script[PATH_MAX + 300];
    if (!host_entry_module(resources, module, sizeof module)) return 0;
    snprintf(script, sizeof script, "%s/%s.py", resources, module);
    return host_file_contains(script, "\n_heli_model_exchange = True");
}

void host_clean_message(const char *message, char *out, size_t size)
{
    static const char prefix[] = "Fatal py exception encountered:";
    const char *p = message ? message : "";
    size_t n = 0;
    if (size == 0) return;
    if (strncmp(p, prefix, sizeof prefix - 1) == 0) {
        p += sizeof prefix - 1;
        while (*p == ' ') p++;
        if (*p == '[') p = strchr(p, ']') ? strchr(p, ']') + 1 : p;   /* [doStep] */
        while (*p == ' ') p++;
        while (*p && *p != ' ' && *p != '\n') p++;                   /* PyObject_CallMethod */
        while (*p == ' ' || *p == '\n') p++;
        const char *open = p;                                          /* Type('text') */
        while (*open && *open != '(' && *open != ' ') open++;
        size_t end = strlen(p);
        while (end && (p[end - 1] == '\n' || p[end - 1] == ' ')) end--;
        if (*open == '(' && end >= 2 && p[end - 1] == ')'
            && (open[1] == '\'' || open[1] == '"')) {
            char quote = open[1];
            const char *body = open + 2, *stop = p + end - 1;
            if (stop > body && stop[-1] == ',') stop--;                /* ('x',) */
            if (stop > body && stop[-1] == quote) stop--;
            if (strncmp(p, "ValueError(", 11) != 0) {
                for (const char *q = p; q < open && n + 1 < size; q++) out[n++] = *q;
                for (const char *q = ": "; *q && n + 1 < size; q++) out[n++] = *q;
            }
            for (const char *q = body; q < stop && n + 1 < size; q++) {
                if (q[0] == '\\' && (q[1] == quote || q[1] == '\\')) q++;
                out[n++] = *q;
            }
            out[n] = '\0';
            return;
        }
    }
    snprintf(out, size, "%s", p);
}
