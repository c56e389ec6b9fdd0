/* What both launchers (launcher.c: FMI 2.0, launcher3.c: FMI 3.0) make from their
 * standard's tables (../forward/fmi2_calls.h, fmi3_calls.h): `inner`, the functions of
 * the Python binary behind, their loader, and the functions passed through unchanged.
 * The includer defines STANDARD (fmi2 or fmi3) and INNER_FUNCTIONS(X), the table of the
 * functions loaded; PASS and PASS_IF expand after its Instance, host_attach_thread and
 * instance_status. */
#define PASTE_(a, b) a##b
#define PASTE(a, b) PASTE_(a, b)
#define QUOTE_(x) #x
#define QUOTE(x) QUOTE_(x)
#define STD(name) PASTE(STANDARD, name)          /* Status -> fmi2Status */

static struct {
#define FIELD(name, params, args) STD(name##TYPE) *name;
    INNER_FUNCTIONS(FIELD)
#undef FIELD
} inner;

static int load_functions(void *handle, const char *path, char *error, size_t size)
{
#define LOAD(name, params, args) \
    if (!(*(void **)&inner.name = dlsym(handle, QUOTE(STD(name))))) { \
        snprintf(error, size, "%s has no %s", path, QUOTE(STD(name))); return 0; }
    INNER_FUNCTIONS(LOAD)
#undef LOAD
    return 1;
}

/* A function passed through to the inner instance, if `check` holds: the table's args
 * name the instance `c`, which inside is the inner one (the host's is `outer`). */
#define PASS_IF(check, name, params, args) \
    STD(Status) STD(name) params { \
        if (!c || !(check)) return STD(Error); \
        host_attach_thread(); \
        const Instance *outer = c; \
        { void *c = outer->inner; return instance_status(inner.name args); } \
    }
#define PASS(name, params, args) PASS_IF(1, name, params, args)
