/* FMI 2.0 co-simulation plumbing, written once for every native block: the phases, the
 * checks of every value that comes in, the messages, the FMU state. The math is the
 * block's model.c behind model_interface.h.
 *
 * The rules and the wording are those of the Python FMUs (fmus/common/slave.py): an input
 * must be finite; a parameter must be finite and is fixed at the end of initialisation;
 * the parameters are validated there (the model's message); doStep needs an initialised
 * instance and a positive step. Every error is logged through the FMI logger, naming the
 * instance, the block and the variable, and returns fmi2Error (NULL for fmi2Instantiate);
 * the instance stays usable: it can be reset and freed.
 *
 * No C library beyond math.h: memory comes from the host's allocateMemory/freeMemory, at
 * fmi2Instantiate (and when the host asks for an FMU state), none while stepping; text is
 * written by text.c. */
#include <math.h>
#include "fmi2Functions.h"
#include "model.h"

typedef struct {
    Model model;
    int initialized;       /* Python: BlockSlave.initialized */
    double time;           /* end of the last communication step */
} State;

typedef struct {
    State s;
    char *name;
    fmi2CallbackFunctions cb;
    int logging;
} Instance;

#define WHERE_SIZE 600

/* An error message about instance c, begun with "<instance> (<block>): " as slave.py's
 * _where begins it. */
typedef struct {
    char buf[WHERE_SIZE];
    Text text;
} Message;

static Text *begin(Message *message, const Instance *c)
{
    text_start(&message->text, message->buf, sizeof message->buf);
    text_add(&message->text, c->name);
    text_add(&message->text, " (" BLOCK_NAME "): ");
    return &message->text;
}

static fmi2Status report(const Instance *c, const char *message)
{
    if (c->cb.logger)
        c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", "%s",
                     message);
    return fmi2Error;
}

static fmi2Status report_vr(const Instance *c, const char *what, fmi2ValueReference vr)
{
    Message message;
    Text *t = begin(&message, c);
    text_add(t, what);
    text_unsigned(t, vr);
    return report(c, message.buf);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    (void)n; (void)cats;
    ((Instance *)c)->logging = on;
    return fmi2OK;
}

/* -- life cycle ----------------------------------------------------------------------------- */

/* Parameters at their defaults, then the model's own start (Python: the model's __init__). */
static void defaults(Model *m)
{
#define HELI_DEFAULT(name, vr, start) m->p.name = start;
    REAL_PARAMETERS(HELI_DEFAULT)
    INTEGER_PARAMETERS(HELI_DEFAULT)
    BOOLEAN_PARAMETERS(HELI_DEFAULT)
#undef HELI_DEFAULT
    model_construct(m);
}

/* A resource location the FMU accepts (it reads no resources, so none is opened): a local
 * file URI (file:/p, file:///p, file://localhost/p), an absolute path, or none at all.
 * A remote host or another scheme (http:) is refused, as the Python FMUs refuse it. */
static int local_location(const char *uri)
{
    const char *p = uri;
    if (!uri || !*uri) return 1;
    if (text_starts_with(p, "file:")) {
        p += 5;
        if (text_starts_with(p, "//")) {
            p += 2;
            if (text_starts_with(p, "localhost/")) p += 9;
            else if (*p != '/') return 0;        /* a remote host */
        }
        return *p == '/';
    }
    for (const char *q = p; *q && *q != '/'; q++)
        if (q[0] == ':' && q[1] == '/' && q[2] == '/') return 0;   /* http:// and the like */
    return *p == '/';
}

static void instantiate_error(const fmi2CallbackFunctions *cb, fmi2String name,
                              const char *what, const char *value, const char *rest)
{
    char buf[WHERE_SIZE];
    Text t;
    if (!cb || !cb->logger) return;
    text_start(&t, buf, sizeof buf);
    text_add(&t, "fmi2Instantiate: ");
    text_add(&t, what);
    text_add(&t, value ? value : "(null)");
    text_add(&t, rest);
    cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", "%s", buf);
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    (void)visible;
    if (!name) name = "?";
    if (!cb || !cb->allocateMemory || !cb->freeMemory) {
        instantiate_error(cb, name, "no allocateMemory/freeMemory callbacks", "", "");
        return NULL;
    }
    if (type != fmi2CoSimulation) {
        instantiate_error(cb, name, "only co-simulation is supported", "", "");
        return NULL;
    }
    if (!guid || !text_equal(guid, MODEL_GUID)) {
        instantiate_error(cb, name, "GUID '", guid, "' does not match this binary's "
                          MODEL_GUID);
        return NULL;
    }
    if (!local_location(resources)) {
        instantiate_error(cb, name, "resource location '", resources, "' is not a local "
                          "file URI or absolute path");
        return NULL;
    }
    Instance *c = cb->allocateMemory(1, sizeof *c);
    size_t length = text_length(name);
    char *copy = c ? cb->allocateMemory(length + 1, 1) : NULL;
    if (!copy) {
        if (c) cb->freeMemory(c);
        instantiate_error(cb, name, "out of memory", "", "");
        return NULL;
    }
    copy_bytes(copy, name, length + 1);
    c->name = copy;
    c->cb.logger = cb->logger;
    c->cb.allocateMemory = cb->allocateMemory;
    c->cb.freeMemory = cb->freeMemory;
    c->cb.stepFinished = cb->stepFinished;
    c->cb.componentEnvironment = cb->componentEnvironment;
    c->logging = logging;
    c->s.initialized = 0;
    c->s.time = 0.0;
    defaults(&c->s.model);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Instance *c = comp;
    if (!c) return;
    fmi2CallbackFreeMemory release = c->cb.freeMemory;
    release(c->name);
    release(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    ((Instance *)c)->s.time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = comp;
    Message message;
    Text *t = begin(&message, c);
    if (model_validate(&c->s.model, t)) return report(c, message.buf);
    model_initialize(&c->s.model);
    c->s.initialized = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Instance *c = comp;
    defaults(&c->s.model);
    c->s.initialized = 0;
    c->s.time = 0.0;
    return fmi2OK;
}

/* -- values: parameters and inputs through the generated lists, outputs from the model ---- */

static fmi2Status report_what(const Instance *c, const char *what)
{
    Message message;
    Text *t = begin(&message, c);
    text_add(t, what);
    return report(c, message.buf);
}

static const char *parameter_name(fmi2ValueReference vr)
{
    switch (vr) {
#define HELI_CASE(name, ref, start) case ref: return #name;
    REAL_PARAMETERS(HELI_CASE)
    INTEGER_PARAMETERS(HELI_CASE)
    BOOLEAN_PARAMETERS(HELI_CASE)
#undef HELI_CASE
    default: return "?";
    }
}

/* "parameter 'k_t1' is fixed", as slave.py's parameter setter says it. */
static fmi2Status parameter_fixed(const Instance *c, fmi2ValueReference vr)
{
    Message message;
    Text *t = begin(&message, c);
    text_add(t, "parameter '");
    text_add(t, parameter_name(vr));
    text_add(t, "' is fixed; set it before the end of initialisation");
    return report(c, message.buf);
}

static fmi2Status not_finite(const Instance *c, const char *kind, const char *name,
                             double value)
{
    Message message;
    Text *t = begin(&message, c);
    text_add(t, kind);
    text_add(t, " '");
    text_add(t, name);
    text_add(t, "' = ");
    text_real(t, value);
    text_add(t, " is not finite");
    return report(c, message.buf);
}

/* The parameter with value reference vr (NULL if there is none), from the lists. */
#define HELI_FIELD_CASE(name, ref, start) case ref: return &m->p.name;
#define HELI_PARAMETER_LOOKUP(function, type, LIST) \
    static type *function(Model *m, fmi2ValueReference vr) \
    { \
        (void)m;                   /* unused in a block without such parameters */ \
        switch (vr) { LIST(HELI_FIELD_CASE) default: return NULL; } \
    }
HELI_PARAMETER_LOOKUP(real_parameter, double, REAL_PARAMETERS)
HELI_PARAMETER_LOOKUP(integer_parameter, int, INTEGER_PARAMETERS)
HELI_PARAMETER_LOOKUP(boolean_parameter, int, BOOLEAN_PARAMETERS)

static double *real_input(Model *m, fmi2ValueReference vr, const char **name)
{
    (void)m; (void)name;       /* unused in a block without inputs */
    switch (vr) {
#define HELI_CASE(input, ref, start) case ref: *name = #input; return &m->input;
    REAL_INPUTS(HELI_CASE)
#undef HELI_CASE
    default: return NULL;
    }
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Instance *c = comp;
    Model *m = &c->s.model;
    for (size_t i = 0; i < n; i++) {
        const char *name;
        double *var;
        if (model_output(m, vr[i], &value[i])) continue;
        if ((var = real_input(m, vr[i], &name)) || (var = real_parameter(m, vr[i])))
            value[i] = *var;
        else
            return report_vr(c, "no Real variable with value reference ", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    Instance *c = comp;
    Model *m = &c->s.model;
    for (size_t i = 0; i < n; i++) {
        const char *name;
        double *var;
        if ((var = real_input(m, vr[i], &name))) {
            if (!isfinite(value[i])) return not_finite(c, "input", name, value[i]);
            *var = value[i];
            model_input_changed(m);
        } else if ((var = real_parameter(m, vr[i]))) {
            if (c->s.initialized) return parameter_fixed(c, vr[i]);
            if (!isfinite(value[i])) return not_finite(c, "parameter", parameter_name(vr[i]),
                                                       value[i]);
            *var = value[i];
            model_initialize(m);   /* outputs reflect the parameters in initialisation */
        } else {
            return report_vr(c, "no settable Real variable with value reference ", vr[i]);
        }
    }
    return fmi2OK;
}

/* Integer and Boolean variables are parameters only (SPEC §7). */
static fmi2Status set_int_parameters(Instance *c, int *(*find)(Model *, fmi2ValueReference),
                                     const char *kind, const fmi2ValueReference vr[],
                                     size_t n, const fmi2Integer value[], int as_boolean)
{
    for (size_t i = 0; i < n; i++) {
        int *par = find(&c->s.model, vr[i]);
        if (!par) return report_vr(c, kind, vr[i]);
        if (c->s.initialized) return parameter_fixed(c, vr[i]);
        *par = as_boolean ? value[i] != 0 : value[i];
        model_initialize(&c->s.model);
    }
    return fmi2OK;
}

static fmi2Status get_int_parameters(Instance *c, int *(*find)(Model *, fmi2ValueReference),
                                     const char *kind, const fmi2ValueReference vr[],
                                     size_t n, fmi2Integer value[])
{
    for (size_t i = 0; i < n; i++) {
        int *par = find(&c->s.model, vr[i]);
        if (!par) return report_vr(c, kind, vr[i]);
        value[i] = *par;
    }
    return fmi2OK;
}

#define NO_INTEGER "no Integer variable with value reference "
#define NO_BOOLEAN "no Boolean variable with value reference "

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    return get_int_parameters(c, integer_parameter, NO_INTEGER, vr, n, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    return set_int_parameters(c, integer_parameter, NO_INTEGER, vr, n, value, 0);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    return get_int_parameters(c, boolean_parameter, NO_BOOLEAN, vr, n, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[])
{
    return set_int_parameters(c, boolean_parameter, NO_BOOLEAN, vr, n, value, 1);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    (void)v;
    return n ? report_vr(c, "no String variable with value reference ", vr[0]) : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{
    (void)v;
    return n ? report_vr(c, "no String variable with value reference ", vr[0]) : fmi2OK;
}

/* -- FMU state: the whole instance state is one plain struct (State) -------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = comp;
    State *s = *state ? *state : c->cb.allocateMemory(1, sizeof *s);
    if (!s) return report_what(c, "out of memory saving the FMU state");
    copy_bytes(s, &c->s, sizeof *s);
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    Instance *c = comp;
    if (!state) return report_what(c, "no FMU state given");
    copy_bytes(&c->s, state, sizeof c->s);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = comp;
    if (*state) c->cb.freeMemory(*state);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    (void)c; (void)state;
    *size = sizeof(State);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Instance *c = comp;
    if (size != sizeof(State))
        return report_vr(c, "a serialized FMU state takes bytes: ", sizeof(State));
    copy_bytes(bytes, state, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    Instance *c = comp;
    if (size != sizeof(State))
        return report_vr(c, "a serialized FMU state takes bytes: ", sizeof(State));
    if (!*state && !(*state = c->cb.allocateMemory(1, sizeof(State))))
        return report_what(c, "out of memory restoring the FMU state");
    copy_bytes(*state, bytes, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return report_what(c, "directional derivatives are not provided");
}

/* -- co-simulation ------------------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)n; (void)order; (void)value;
    return report_vr(c, "input derivatives are not supported (canInterpolateInputs is "
                     "false); value reference ", n ? vr[0] : 0);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)n; (void)order; (void)value;
    return report_vr(c, "output derivatives are not provided; value reference ",
                     n ? vr[0] : 0);
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)
{
    Instance *c = comp;
    Message message;
    (void)no_prior;
    if (!c->s.initialized) {
        text_add(begin(&message, c), "doStep called before the end of initialisation");
        return report(c, message.buf);
    }
    if (!(isfinite(h) && h > 0)) {
        Text *text = begin(&message, c);
        text_add(text, "communication step ");
        text_real(text, h);
        text_add(text, " at t = ");
        text_real(text, t);
        text_add(text, " must be positive");
        return report(c, message.buf);
    }
    model_step(&c->s.model, t, h);
    c->s.time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return report_what(c, "doStep always completes; nothing to cancel");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)value;
    return report_vr(c, "fmi2GetStatus: doStep is never asynchronous; status kind ", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *c = comp;
    if (s == fmi2LastSuccessfulTime) { *value = c->s.time; return fmi2OK; }
    return report_vr(c, "fmi2GetRealStatus: unsupported status kind ", s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)value;
    return report_vr(c, "fmi2GetIntegerStatus: unsupported status kind ", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return report_vr(c, "fmi2GetBooleanStatus: unsupported status kind ", s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)value;
    return report_vr(c, "fmi2GetStringStatus: unsupported status kind ", s);
}
