/* FMI 2.0 co-simulation interface of the native HelicopterPlant: plumbing only, the math
 * is in model.c. Errors return fmi2Error and log a message naming the instance and the
 * variable; the instance can still be freed (and reset) after an error. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "model.h"

typedef enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED } Phase;

typedef struct {
    PlantModel model;
    Phase phase;
    double time;
    char *name;
    fmi2CallbackFunctions cb;
    int logging;
} Instance;

static void log_message(Instance *c, fmi2Status status, const char *category,
                        const char *fmt, ...)
{
    char text[512];
    va_list args;
    if (!c->cb.logger) return;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, "%s", text);
}

#define ERROR(c, ...) (log_message(c, fmi2Error, "logStatusError", __VA_ARGS__), fmi2Error)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    (void)n; (void)cats;
    ((Instance *)c)->logging = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging)
{
    (void)resources; (void)visible;
    Instance tmp = {0};
    tmp.name = (char *)(name ? name : "?");
    if (cb) tmp.cb = *cb;
    if (type != fmi2CoSimulation) {
        log_message(&tmp, fmi2Error, "logStatusError", "%s: only co-simulation is supported",
                    tmp.name);
        return NULL;
    }
    if (!guid || strcmp(guid, PLANT_GUID) != 0) {
        log_message(&tmp, fmi2Error, "logStatusError", "%s: GUID '%s' does not match this "
                    "binary's %s", tmp.name, guid ? guid : "(null)", PLANT_GUID);
        return NULL;
    }
    Instance *c = calloc(1, sizeof *c);
    if (!c || !(c->name = malloc(strlen(tmp.name) + 1))) {
        free(c);
        return NULL;
    }
    strcpy(c->name, tmp.name);
    c->cb = tmp.cb;
    c->logging = logging;
    c->phase = INSTANTIATED;
    plant_defaults(&c->model);
    return c;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (!c) return;
    free(((Instance *)c)->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    ((Instance *)c)->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Instance *)c)->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = comp;
    char buf[400];
    const char *problem = plant_validate(&c->model, buf, sizeof buf);
    if (problem) return ERROR(c, "%s (HelicopterPlant): %s", c->name, problem);
    plant_initialize(&c->model);
    c->phase = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ((Instance *)c)->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Instance *c = comp;
    plant_defaults(&c->model);
    c->phase = INSTANTIATED;
    c->time = 0.0;
    return fmi2OK;
}

/* -- values ----------------------------------------------------------------------------- */

static double *real_parameter(PlantModel *m, fmi2ValueReference vr)
{
    switch (vr) {
#define HELI_CASE(name, ref, start) case ref: return &m->p.name;
    PLANT_REAL_PARAMETERS(HELI_CASE)
#undef HELI_CASE
    default: return NULL;
    }
}

static int *integer_parameter(PlantModel *m, fmi2ValueReference vr)
{
    switch (vr) {
#define HELI_CASE(name, ref, start) case ref: return &m->p.name;
    PLANT_INTEGER_PARAMETERS(HELI_CASE)
#undef HELI_CASE
    default: return NULL;
    }
}

static const char *parameter_name(fmi2ValueReference vr)
{
    switch (vr) {
#define HELI_CASE(name, ref, start) case ref: return #name;
    PLANT_REAL_PARAMETERS(HELI_CASE)
    PLANT_INTEGER_PARAMETERS(HELI_CASE)
#undef HELI_CASE
    default: return "?";
    }
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Instance *c = comp;
    for (size_t i = 0; i < n; i++) {
        double *par;
        if (plant_output(&c->model, vr[i], &value[i])) continue;
        if (vr[i] == VR_Vf) value[i] = c->model.Vf;
        else if (vr[i] == VR_Vb) value[i] = c->model.Vb;
        else if ((par = real_parameter(&c->model, vr[i]))) value[i] = *par;
        else return ERROR(c, "%s: no Real variable with value reference %u", c->name, vr[i]);
    }
    return fmi2OK;
}

static fmi2Status check_parameter_phase(Instance *c, fmi2ValueReference vr)
{
    if (c->phase == INSTANTIATED || c->phase == INITIALIZATION) return fmi2OK;
    return ERROR(c, "%s (HelicopterPlant): parameter '%s' is fixed; set it before the end "
                 "of initialisation", c->name, parameter_name(vr));
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    Instance *c = comp;
    for (size_t i = 0; i < n; i++) {
        double *par;
        const char *input = vr[i] == VR_Vf ? "Vf" : vr[i] == VR_Vb ? "Vb" : NULL;
        if (input) {
            if (!isfinite(value[i]))
                return ERROR(c, "%s (HelicopterPlant): input '%s' = %g is not finite", c->name,
                             input, value[i]);
            if (vr[i] == VR_Vf) c->model.Vf = value[i]; else c->model.Vb = value[i];
        } else if ((par = real_parameter(&c->model, vr[i]))) {
            if (check_parameter_phase(c, vr[i]) != fmi2OK) return fmi2Error;
            if (!isfinite(value[i]))
                return ERROR(c, "%s (HelicopterPlant): parameter '%s' = %g is not finite",
                             c->name, parameter_name(vr[i]), value[i]);
            *par = value[i];
            plant_initialize(&c->model);   /* outputs reflect the parameters in initialisation */
        } else {
            return ERROR(c, "%s: no settable Real variable with value reference %u", c->name,
                         vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    Instance *c = comp;
    for (size_t i = 0; i < n; i++) {
        int *par = integer_parameter(&c->model, vr[i]);
        if (!par) return ERROR(c, "%s: no Integer variable with value reference %u", c->name, vr[i]);
        value[i] = *par;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    Instance *c = comp;
    for (size_t i = 0; i < n; i++) {
        int *par = integer_parameter(&c->model, vr[i]);
        if (!par) return ERROR(c, "%s: no Integer variable with value reference %u", c->name, vr[i]);
        if (check_parameter_phase(c, vr[i]) != fmi2OK) return fmi2Error;
        *par = value[i];
        plant_initialize(&c->model);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    (void)vr; (void)v;
    return n ? ERROR((Instance *)c, "%s: the plant has no Boolean variables", ((Instance *)c)->name) : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{
    (void)vr; (void)v;
    return n ? ERROR((Instance *)c, "%s: the plant has no Boolean variables", ((Instance *)c)->name) : fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    (void)vr; (void)v;
    return n ? ERROR((Instance *)c, "%s: the plant has no String variables", ((Instance *)c)->name) : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{
    (void)vr; (void)v;
    return n ? ERROR((Instance *)c, "%s: the plant has no String variables", ((Instance *)c)->name) : fmi2OK;
}

/* -- FMU state: the whole instance state is one plain struct -------------------------- */

typedef struct { PlantModel model; Phase phase; double time; } State;

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = comp;
    State *s = *state ? *state : malloc(sizeof *s);
    if (!s) return ERROR(c, "%s: out of memory saving the FMU state", c->name);
    s->model = c->model; s->phase = c->phase; s->time = c->time;
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    Instance *c = comp;
    const State *s = state;
    if (!s) return ERROR(c, "%s: no FMU state given", c->name);
    c->model = s->model; c->phase = s->phase; c->time = s->time;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    (void)c;
    free(*state);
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
    if (size != sizeof(State)) return ERROR(c, "%s: serialized state needs %zu bytes, got %zu",
                                            c->name, sizeof(State), size);
    memcpy(bytes, state, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    Instance *c = comp;
    if (size != sizeof(State)) return ERROR(c, "%s: serialized state of %zu bytes, expected %zu",
                                            c->name, size, sizeof(State));
    if (!*state && !(*state = malloc(sizeof(State))))
        return ERROR(c, "%s: out of memory restoring the FMU state", c->name);
    memcpy(*state, bytes, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz,
                                        const fmi2Real dv[], fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz;
    return ERROR((Instance *)c, "%s: directional derivatives are not provided", ((Instance *)c)->name);
}

/* -- co-simulation ------------------------------------------------------------------------ */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr; (void)n; (void)order; (void)value;
    return ERROR((Instance *)c, "%s: input derivatives are not supported (canInterpolateInputs "
                 "is false)", ((Instance *)c)->name);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr; (void)n; (void)order; (void)value;
    return ERROR((Instance *)c, "%s: output derivatives are not provided", ((Instance *)c)->name);
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)
{
    Instance *c = comp;
    (void)no_prior;
    if (c->phase != STEPPING)
        return ERROR(c, "%s (HelicopterPlant): doStep called before the end of initialisation",
                     c->name);
    if (!(isfinite(h) && h > 0))
        return ERROR(c, "%s (HelicopterPlant): communication step %g at t = %g must be positive",
                     c->name, h, t);
    plant_step(&c->model, t, h);
    c->time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return ERROR((Instance *)c, "%s: doStep always completes; nothing to cancel", ((Instance *)c)->name);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s; (void)value;
    return ERROR((Instance *)c, "%s: fmi2GetStatus: doStep is never asynchronous", ((Instance *)c)->name);
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *c = comp;
    if (s == fmi2LastSuccessfulTime) { *value = c->time; return fmi2OK; }
    return ERROR(c, "%s: fmi2GetRealStatus: unsupported status kind %d", c->name, (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s; (void)value;
    return ERROR((Instance *)c, "%s: fmi2GetIntegerStatus: no such status", ((Instance *)c)->name);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *comp = c;
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    (void)value;
    return ERROR(comp, "%s: fmi2GetBooleanStatus: unsupported status kind %d", comp->name, (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s; (void)value;
    return ERROR((Instance *)c, "%s: fmi2GetStringStatus: no such status", ((Instance *)c)->name);
}
