/* FMI 2.0 co-simulation (and, for a block with continuous states, model exchange)
 * plumbing, written once for every native block: FMI 2.0's calls
 * mapped onto instance.c (the state, the checks, the phases, the messages, shared with
 * any other FMI version), the math in the block's model.c behind model_interface.h.
 *
 * Every error is logged through the FMI logger, naming the instance, the block and the
 * variable, and returns fmi2Error (NULL for fmi2Instantiate); the instance stays usable:
 * it can be reset and freed.
 *
 * No C library beyond math.h: memory comes from the host's allocateMemory/freeMemory, at
 * fmi2Instantiate (and when the host asks for an FMU state), none while stepping; text is
 * written by text.c.
 *
 * Model exchange (HELI_MODEL_EXCHANGE in the generated variables.h: the plant) is the
 * same instance on the model's derivatives, event indicators and event update
 * (model_interface.h), as the Reference FMUs serve both interfaces from one model.c. */
#include "fmi2Functions.h"
#include "instance.h"

typedef struct {
    BlockState s;
    char *name;
    fmi2CallbackFunctions cb;
    int logging;
} Instance;

static fmi2Status report(const Instance *c, const char *message)
{
    if (c->cb.logger)
        c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", "%s",
                     message);
    return fmi2Error;
}

/* The outcome of an instance.c call: fmi2OK, or its message logged and fmi2Error. */
static fmi2Status outcome(const Instance *c, int failed, const Message *message)
{
    return failed ? report(c, message->buf) : fmi2OK;
}

static fmi2Status report_what(const Instance *c, const char *what)
{
    Message message;
    return report(c, message_what(&message, c->name, what));
}

static fmi2Status report_vr(const Instance *c, const char *what, fmi2ValueReference vr)
{
    Message message;
    return report(c, message_number(&message, c->name, what, vr));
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

static void instantiate_error(const fmi2CallbackFunctions *cb, fmi2String name,
                              const char *what, const char *value, const char *rest)
{
    Message message;
    Text *t;
    if (!cb || !cb->logger) return;
    t = &message.text;
    text_start(t, message.buf, sizeof message.buf);
    text_add(t, "fmi2Instantiate: ");
    text_add(t, what);
    text_add(t, value ? value : "(null)");
    text_add(t, rest);
    cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", "%s", message.buf);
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
#ifdef HELI_MODEL_EXCHANGE
    if (type != fmi2CoSimulation && type != fmi2ModelExchange) {
        instantiate_error(cb, name, "unknown FMU type (neither model exchange nor "
                          "co-simulation)", "", "");
        return NULL;
    }
#else
    if (type != fmi2CoSimulation) {
        instantiate_error(cb, name, "only co-simulation is supported", "", "");
        return NULL;
    }
#endif
    if (!guid || !text_equal(guid, MODEL_GUID)) {
        instantiate_error(cb, name, "GUID '", guid, "' does not match this binary's "
                          MODEL_GUID);
        return NULL;
    }
    if (!location_is_local(resources)) {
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
    state_reset(&c->s);
    c->s.exchange = type == fmi2ModelExchange;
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

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol,
                               fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop)
{
    Instance *c = comp;
    Message message;
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    return outcome(c, state_setup(&c->s, c->name, "fmi2SetupExperiment", start, &message),
                   &message);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_enter_initialization(&c->s, c->name,
                                                 "fmi2EnterInitializationMode", &message),
                   &message);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_exit_initialization(&c->s, c->name, &message), &message);
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_terminate(&c->s, c->name, "fmi2Terminate", &message), &message);
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    state_reset(&((Instance *)comp)->s);     /* (its interface stays) */
    return fmi2OK;
}

/* -- values ---------------------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    Instance *c = comp;
    for (size_t i = 0; i < n; i++)
        if (!state_get_real(&c->s, vr[i], &value[i]))
            return report_vr(c, "no Real variable with value reference ", vr[i]);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    Instance *c = comp;
    Message message;
    for (size_t i = 0; i < n; i++) {
        int failed = state_set_real(&c->s, c->name, vr[i], value[i], &message);
        if (failed == 2)
            return report_vr(c, "no settable Real variable with value reference ", vr[i]);
        if (failed) return report(c, message.buf);
    }
    return fmi2OK;
}

static const char *const NO_VARIABLE[2] = {"no Integer variable with value reference ",
                                           "no Boolean variable with value reference "};

static fmi2Status get_ints(Instance *c, const fmi2ValueReference vr[], size_t n,
                           fmi2Integer value[], int boolean)
{
    for (size_t i = 0; i < n; i++)
        if (!state_get_int(&c->s, vr[i], boolean, &value[i]))
            return report_vr(c, NO_VARIABLE[boolean], vr[i]);
    return fmi2OK;
}

static fmi2Status set_ints(Instance *c, const fmi2ValueReference vr[], size_t n,
                           const fmi2Integer value[], int boolean)
{
    Message message;
    for (size_t i = 0; i < n; i++) {
        int failed = state_set_int(&c->s, c->name, vr[i], boolean, value[i], &message);
        if (failed == 2) return report_vr(c, NO_VARIABLE[boolean], vr[i]);
        if (failed) return report(c, message.buf);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    return get_ints(c, vr, n, value, 0);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    return set_ints(c, vr, n, value, 0);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    return get_ints(c, vr, n, value, 1);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[])
{
    return set_ints(c, vr, n, value, 1);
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

/* -- FMU state: the whole instance state is one plain struct (BlockState) ----------------- */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = comp;
    BlockState *s = *state ? *state : c->cb.allocateMemory(1, sizeof *s);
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
    *size = sizeof(BlockState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    Instance *c = comp;
    if (size != sizeof(BlockState))
        return report_vr(c, "a serialized FMU state takes bytes: ", sizeof(BlockState));
    copy_bytes(bytes, state, sizeof(BlockState));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    Instance *c = comp;
    if (size != sizeof(BlockState))
        return report_vr(c, "a serialized FMU state takes bytes: ", sizeof(BlockState));
    if (!*state && !(*state = c->cb.allocateMemory(1, sizeof(BlockState))))
        return report_what(c, "out of memory restoring the FMU state");
    copy_bytes(*state, bytes, sizeof(BlockState));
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
    return outcome(c, state_do_step(&c->s, c->name, t, h, &message), &message);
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

/* -- model exchange ------------------------------------------------------------------------ */

#ifdef HELI_MODEL_EXCHANGE
fmi2Status fmi2EnterEventMode(fmi2Component comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_enter_event_mode(&c->s, c->name, "fmi2EnterEventMode", &message),
                   &message);
}

/* The event iteration: the stops' resets (model_event_update); no time events. */
fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info)
{
    Instance *c = comp;
    Message message;
    int changed = 0;
    if (state_event_update(&c->s, c->name, "fmi2NewDiscreteStates", &changed, &message))
        return report(c, message.buf);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_enter_continuous(&c->s, c->name, "fmi2EnterContinuousTimeMode",
                                             &message), &message);
}

/* No step events: the stops are state events (completedIntegratorStepNotNeeded). */
fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean no_prior,
                                       fmi2Boolean *enter_event_mode, fmi2Boolean *terminate)
{
    Instance *c = comp;
    Message message;
    (void)no_prior;
    if (!state_allowed(&c->s, c->name, "fmi2CompletedIntegratorStep",
                       PHASE_BIT(PHASE_CONTINUOUS), NULL, &message))
        return report(c, message.buf);
    *enter_event_mode = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_set_time(&c->s, c->name, "fmi2SetTime", time, &message),
                   &message);
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t n)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_set_states(&c->s, c->name, "fmi2SetContinuousStates", x, n,
                                       &message), &message);
}

/* The vectors: states, derivatives, nominals (N_CONTINUOUS_STATES), event indicators. */
HELI_GET_VECTOR(fmi2Status, fmi2OK, fmi2GetDerivatives,
                N_CONTINUOUS_STATES, model_derivatives)
HELI_GET_VECTOR(fmi2Status, fmi2OK, fmi2GetEventIndicators,
                N_EVENT_INDICATORS, model_event_indicators)
HELI_GET_VECTOR(fmi2Status, fmi2OK, fmi2GetContinuousStates,
                N_CONTINUOUS_STATES, model_get_states)
HELI_GET_VECTOR(fmi2Status, fmi2OK, fmi2GetNominalsOfContinuousStates,
                N_CONTINUOUS_STATES, model_nominals)
#endif
