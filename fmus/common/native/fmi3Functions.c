/* FMI 3.0 co-simulation plumbing for the same native blocks: FMI 3.0's calls mapped onto
 * instance.c (state, checks, phases, messages) and through it onto each block's model.c,
 * which fmi2Functions.c serves for FMI 2.0. Float64, Int32 and Boolean variables; no
 * event mode, no intermediate update, no clocks; model exchange and scheduled execution
 * are refused.
 *
 * The clocked build (HELI_CLOCKED, defined by the generated variables.h of
 * `heli-cosim build --native --fmi-version 3 --clocked`) is the same file and the same
 * model.c with one input clock, SAMPLE_NAME, whose every activation is one sample of the
 * block; every input and output is clocked by it. All three interfaces: co-simulation
 * with event mode (fmi3SetClock, then fmi3UpdateDiscreteStates in event mode), model
 * exchange (the same in event mode; no continuous states, no event indicators) and
 * scheduled execution (fmi3ActivateModelPartition). See the block READMEs, "Clocked".
 *
 * A block with continuous states (HELI_MODEL_EXCHANGE in its variables.h: the plant)
 * offers model exchange beside co-simulation from the same model.c: its states,
 * derivatives, event indicators and event update (model_interface.h), the modes through
 * instance.c as fmi2Functions.c has them.
 *
 * FMI 3.0 gives an FMU no memory callbacks, and these sources use no C library beyond
 * math.h: instances and FMU states come from fixed pools in this file (HELI_MAX_INSTANCES
 * and HELI_MAX_STATES, 16 each unless defined otherwise at compile time), taken and given
 * back with atomic operations (GCC/Clang builtins) so that instances may be made on
 * several threads at once. Nothing is allocated, so a real-time target knows its memory
 * at link time. */
#include <math.h>
#include "fmi3Functions.h"
#include "instance.h"

#if defined(HELI_CLOCKED) && defined(HELI_MODEL_EXCHANGE)
#error "a clocked block with continuous states is not built (the clocked blocks have none)"
#endif

#ifndef HELI_MAX_INSTANCES
#define HELI_MAX_INSTANCES 16
#endif
#ifndef HELI_MAX_STATES
#define HELI_MAX_STATES 16
#endif

enum { INTERFACE_CS, INTERFACE_ME, INTERFACE_SE };

typedef struct {
    BlockState s;
    char name[256];
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    int interface;         /* INTERFACE_*: how it was instantiated */
} Instance;

static Instance instances[HELI_MAX_INSTANCES];
static BlockState states[HELI_MAX_STATES];
static volatile int instance_taken[HELI_MAX_INSTANCES], state_taken[HELI_MAX_STATES];

/* The index of a free slot, now taken; -1 if all are taken. */
static int take_slot(volatile int *taken, int n)
{
    for (int i = 0; i < n; i++) {
#if defined(__GNUC__)
        if (__sync_lock_test_and_set(&taken[i], 1) == 0) return i;
#else
        if (!taken[i]) { taken[i] = 1; return i; }
#endif
    }
    return -1;
}

static void give_slot(volatile int *taken, int i)
{
#if defined(__GNUC__)
    __sync_lock_release(&taken[i]);
#else
    taken[i] = 0;
#endif
}

static fmi3Status report(const Instance *c, const char *message)
{
    if (c->log) c->log(c->environment, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static fmi3Status outcome(const Instance *c, int failed, const Message *message)
{
    return failed ? report(c, message->buf) : fmi3OK;
}

static fmi3Status report_what(const Instance *c, const char *what)
{
    Message message;
    return report(c, message_what(&message, c->name, what));
}

static fmi3Status report_vr(const Instance *c, const char *what, fmi3ValueReference vr)
{
    Message message;
    return report(c, message_number(&message, c->name, what, vr));
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[])
{
    (void)c; (void)on; (void)n; (void)cats;
    return fmi3OK;
}

/* -- life cycle ----------------------------------------------------------------------------- */

static fmi3Instance refuse(fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
                           const char *what, const char *value, const char *rest)
{
    Message message;
    Text *t = &message.text;
    text_start(t, message.buf, sizeof message.buf);
    text_add(t, "fmi3Instantiate: ");
    text_add(t, what);
    text_add(t, value ? value : "(null)");
    text_add(t, rest);
    if (log) log(environment, fmi3Error, "logStatusError", message.buf);
    return NULL;
}

static fmi3Instance instantiate(fmi3String name, fmi3String token, fmi3String resources,
                                fmi3InstanceEnvironment environment,
                                fmi3LogMessageCallback log, int interface)
{
    if (!name) name = "?";
    if (!token || !text_equal(token, MODEL_GUID))
        return refuse(environment, log, "instantiation token '", token,
                      "' does not match this binary's " MODEL_GUID);
    if (!location_is_local(resources))
        return refuse(environment, log, "resource path '", resources,
                      "' is not a local file URI or absolute path");
    int slot = take_slot(instance_taken, HELI_MAX_INSTANCES);
    if (slot < 0)
        return refuse(environment, log, "all instances of this binary are in use ", "",
                      "(compile with -DHELI_MAX_INSTANCES=N for more)");
    Instance *c = &instances[slot];
    Text t;
    text_start(&t, c->name, sizeof c->name);
    text_add(&t, name);
    c->environment = environment;
    c->log = log;
    c->interface = interface;
    state_reset(&c->s);
    c->s.exchange = interface == INTERFACE_ME;
    return c;
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean event_mode_used, fmi3Boolean early_return_allowed,
    const fmi3ValueReference required[], size_t n_required,
    fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
    fmi3IntermediateUpdateCallback intermediate_update)
{
    (void)visible; (void)logging; (void)event_mode_used; (void)early_return_allowed;
    (void)required; (void)n_required; (void)intermediate_update;
#ifdef HELI_CLOCKED
    if (!event_mode_used) {
        if (log)
            log(environment, fmi3Error, "logStatusError",
                "fmi3InstantiateCoSimulation: eventModeUsed is false, but this FMU has the "
                "input clock '" SAMPLE_NAME "' and an FMU with clocks needs event mode "
                "(FMI 3.0 §4.2.1): instantiate it with eventModeUsed = true");
        return NULL;
    }
#endif
    return instantiate(name, token, resources, environment, log, INTERFACE_CS);
}

fmi3Instance fmi3InstantiateModelExchange(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log)
{
    (void)visible; (void)logging;
#if defined(HELI_CLOCKED) || defined(HELI_MODEL_EXCHANGE)
    return instantiate(name, token, resources, environment, log, INTERFACE_ME);
#else
    (void)name; (void)token; (void)resources;
    return refuse(environment, log, "only co-simulation is supported", "", "");
#endif
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
    fmi3ClockUpdateCallback clock_update, fmi3LockPreemptionCallback lock,
    fmi3UnlockPreemptionCallback unlock)
{
    (void)visible; (void)logging;
    (void)clock_update; (void)lock; (void)unlock;   /* (no output clocks, no preemption) */
#ifdef HELI_CLOCKED
    return instantiate(name, token, resources, environment, log, INTERFACE_SE);
#else
    (void)name; (void)token; (void)resources;
    return refuse(environment, log, "only co-simulation is supported", "", "");
#endif
}

void fmi3FreeInstance(fmi3Instance c)
{
    if (c) give_slot(instance_taken, (int)((Instance *)c - instances));
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance comp, fmi3Boolean tolerance_defined,
                                       fmi3Float64 tolerance, fmi3Float64 start,
                                       fmi3Boolean stop_defined, fmi3Float64 stop)
{
    Instance *c = comp;
    Message message;
    const char *call = "fmi3EnterInitializationMode";
    (void)tolerance_defined; (void)tolerance; (void)stop_defined; (void)stop;
    return outcome(c, state_setup(&c->s, c->name, call, start, &message) ||
                      state_enter_initialization(&c->s, c->name, call, &message), &message);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance comp)
{
    Instance *c = comp;
    Message message;
    fmi3Status status = outcome(c, state_exit_initialization(&c->s, c->name, &message),
                                &message);
#ifdef HELI_CLOCKED
    /* FMI 3.0: co-simulation with event mode and model exchange go on in event mode,
     * scheduled execution in clock activation mode */
    if (status == fmi3OK)
        c->s.phase = c->interface == INTERFACE_SE ? PHASE_CLOCK_ACTIVATION : PHASE_EVENT;
#endif
    return status;
}

fmi3Status fmi3Terminate(fmi3Instance comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_terminate(&c->s, c->name, "fmi3Terminate", &message), &message);
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    state_reset(&((Instance *)c)->s);
    return fmi3OK;
}

/* -- values: Float64 (FMI 2.0's Real), Int32 (Integer), Boolean --------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance comp, const fmi3ValueReference vr[], size_t n,
                          fmi3Float64 values[], size_t n_values)
{
    Instance *c = comp;
    if (n_values < n) return report_what(c, "fewer values than value references");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_TIME) values[i] = c->s.time;      /* the independent variable */
        else if (!state_get_real(&c->s, vr[i], &values[i]))
            return report_vr(c, "no Float64 variable with value reference ", vr[i]);
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance comp, const fmi3ValueReference vr[], size_t n,
                          const fmi3Float64 values[], size_t n_values)
{
    Instance *c = comp;
    Message message;
    if (n_values < n) return report_what(c, "fewer values than value references");
    for (size_t i = 0; i < n; i++) {
        int failed = state_set_real(&c->s, c->name, vr[i], values[i], &message);
        if (failed == 2)
            return report_vr(c, "no settable Float64 variable with value reference ", vr[i]);
        if (failed) return report(c, message.buf);
    }
    return fmi3OK;
}

static const char *const NO_VARIABLE[2] = {"no Int32 variable with value reference ",
                                           "no Boolean variable with value reference "};

/* Int32 and Boolean differ only in their C type: one getter and one setter each, by
 * macro (the value crosses as an int). */
#define HELI_INT_ACCESS(Kind, Type, boolean) \
    fmi3Status fmi3Get##Kind(fmi3Instance comp, const fmi3ValueReference vr[], size_t n, \
                             Type values[], size_t n_values) \
    { \
        Instance *c = comp; \
        int value; \
        if (n_values < n) return report_what(c, "fewer values than value references"); \
        for (size_t i = 0; i < n; i++) { \
            if (!state_get_int(&c->s, vr[i], boolean, &value)) \
                return report_vr(c, NO_VARIABLE[boolean], vr[i]); \
            values[i] = (Type)value; \
        } \
        return fmi3OK; \
    } \
    fmi3Status fmi3Set##Kind(fmi3Instance comp, const fmi3ValueReference vr[], size_t n, \
                             const Type values[], size_t n_values) \
    { \
        Instance *c = comp; \
        Message message; \
        if (n_values < n) return report_what(c, "fewer values than value references"); \
        for (size_t i = 0; i < n; i++) { \
            int failed = state_set_int(&c->s, c->name, vr[i], boolean, (int)values[i], \
                                       &message); \
            if (failed == 2) return report_vr(c, NO_VARIABLE[boolean], vr[i]); \
            if (failed) return report(c, message.buf); \
        } \
        return fmi3OK; \
    }

HELI_INT_ACCESS(Int32, fmi3Int32, 0)
HELI_INT_ACCESS(Boolean, fmi3Boolean, 1)

/* The types the blocks have no variable of: any value reference is unknown. */
#define HELI_NO_ACCESS(Kind, Type) \
    fmi3Status fmi3Get##Kind(fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                             Type values[], size_t n_values) \
    { \
        (void)values; (void)n_values; \
        return n ? report_vr(c, "no " #Kind " variable with value reference ", vr[0]) \
                 : fmi3OK; \
    } \
    fmi3Status fmi3Set##Kind(fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                             const Type values[], size_t n_values) \
    { \
        (void)values; (void)n_values; \
        return n ? report_vr(c, "no " #Kind " variable with value reference ", vr[0]) \
                 : fmi3OK; \
    }

HELI_NO_ACCESS(Float32, fmi3Float32)
HELI_NO_ACCESS(Int8, fmi3Int8)
HELI_NO_ACCESS(UInt8, fmi3UInt8)
HELI_NO_ACCESS(Int16, fmi3Int16)
HELI_NO_ACCESS(UInt16, fmi3UInt16)
HELI_NO_ACCESS(UInt32, fmi3UInt32)
HELI_NO_ACCESS(Int64, fmi3Int64)
HELI_NO_ACCESS(UInt64, fmi3UInt64)
HELI_NO_ACCESS(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         size_t sizes[], fmi3Binary values[], size_t n_values)
{
    (void)sizes; (void)values; (void)n_values;
    return n ? report_vr(c, "no Binary variable with value reference ", vr[0]) : fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                         const size_t sizes[], const fmi3Binary values[], size_t n_values)
{
    (void)sizes; (void)values; (void)n_values;
    return n ? report_vr(c, "no Binary variable with value reference ", vr[0]) : fmi3OK;
}

#ifndef HELI_CLOCKED
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                        fmi3Clock values[])
{
    (void)values;
    return n ? report_vr(c, "no Clock variable with value reference ", vr[0]) : fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                        const fmi3Clock values[])
{
    (void)values;
    return n ? report_vr(c, "no Clock variable with value reference ", vr[0]) : fmi3OK;
}
#endif

/* -- FMU state: a BlockState from the pool ------------------------------------------------ */

fmi3Status fmi3GetFMUState(fmi3Instance comp, fmi3FMUState *state)
{
    Instance *c = comp;
    if (!*state) {
        int slot = take_slot(state_taken, HELI_MAX_STATES);
        if (slot < 0)
            return report_what(c, "all FMU states of this binary are in use (compile with "
                               "-DHELI_MAX_STATES=N for more)");
        *state = &states[slot];
    }
    copy_bytes(*state, &c->s, sizeof c->s);
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance comp, fmi3FMUState state)
{
    Instance *c = comp;
    if (!state) return report_what(c, "no FMU state given");
    copy_bytes(&c->s, state, sizeof c->s);
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state)
{
    (void)c;
    if (*state) give_slot(state_taken, (int)((BlockState *)*state - states));
    *state = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size)
{
    (void)c; (void)state;
    *size = sizeof(BlockState);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[],
                                 size_t size)
{
    if (size != sizeof(BlockState))
        return report_vr(c, "a serialized FMU state takes bytes: ", sizeof(BlockState));
    copy_bytes(bytes, state, sizeof(BlockState));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state)
{
    if (size != sizeof(BlockState))
        return report_vr(c, "a serialized FMU state takes bytes: ", sizeof(BlockState));
    if (!*state) {
        fmi3Status status = fmi3GetFMUState(c, state);    /* a slot, overwritten below */
        if (status != fmi3OK) return status;
    }
    copy_bytes(*state, bytes, sizeof(BlockState));
    return fmi3OK;
}

/* -- co-simulation ---------------------------------------------------------------------------- */

#ifndef HELI_CLOCKED
fmi3Status fmi3EnterStepMode(fmi3Instance c)
{
    (void)c;
    return fmi3OK;
}
#endif

fmi3Status fmi3DoStep(fmi3Instance comp, fmi3Float64 t, fmi3Float64 h, fmi3Boolean no_prior,
                      fmi3Boolean *event_handling_needed, fmi3Boolean *terminate,
                      fmi3Boolean *early_return, fmi3Float64 *last_successful_time)
{
    Instance *c = comp;
    Message message;
    (void)no_prior;
    *event_handling_needed = fmi3False;
    *terminate = fmi3False;
    *early_return = fmi3False;
    fmi3Status status = outcome(c, state_do_step(&c->s, c->name, t, h, &message), &message);
    *last_successful_time = c->s.time;
    return status;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t n,
                                    const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t n_values)
{
    (void)orders; (void)values; (void)n_values;
    return report_vr(c, "output derivatives are not provided; value reference ",
                     n ? vr[0] : 0);
}

/* -- what these FMUs never do: refused with a message -------------------------------- */

#ifdef HELI_CLOCKED
#define HELI_NOT_PROVIDED "is not supported by this clocked FMU"
#else
#define HELI_NOT_PROVIDED "is not supported (co-simulation without events)"
#endif
#define HELI_REFUSED(call, ...) \
    fmi3Status call(fmi3Instance c, __VA_ARGS__) \
    { \
        return report_what(c, #call " " HELI_NOT_PROVIDED); \
    }
#define HELI_REFUSED0(call) \
    fmi3Status call(fmi3Instance c) \
    { \
        return report_what(c, #call " " HELI_NOT_PROVIDED); \
    }

HELI_REFUSED0(fmi3EnterConfigurationMode)
HELI_REFUSED0(fmi3ExitConfigurationMode)
HELI_REFUSED0(fmi3EvaluateDiscreteStates)
HELI_REFUSED(fmi3GetNumberOfVariableDependencies, fmi3ValueReference vr, size_t *n)
HELI_REFUSED(fmi3GetVariableDependencies, fmi3ValueReference dependent, size_t a[],
             fmi3ValueReference b[], size_t d[], fmi3DependencyKind e[], size_t n)
HELI_REFUSED(fmi3GetDirectionalDerivative, const fmi3ValueReference u[], size_t nu,
             const fmi3ValueReference k[], size_t nk, const fmi3Float64 seed[], size_t ns,
             fmi3Float64 out[], size_t no)
HELI_REFUSED(fmi3GetAdjointDerivative, const fmi3ValueReference u[], size_t nu,
             const fmi3ValueReference k[], size_t nk, const fmi3Float64 seed[], size_t ns,
             fmi3Float64 out[], size_t no)
HELI_REFUSED(fmi3GetIntervalFraction, const fmi3ValueReference vr[], size_t n,
             fmi3UInt64 counters[], fmi3UInt64 resolutions[],
             fmi3IntervalQualifier qualifiers[])
HELI_REFUSED(fmi3GetShiftFraction, const fmi3ValueReference vr[], size_t n,
             fmi3UInt64 counters[], fmi3UInt64 resolutions[])
HELI_REFUSED(fmi3SetIntervalFraction, const fmi3ValueReference vr[], size_t n,
             const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
HELI_REFUSED(fmi3SetShiftDecimal, const fmi3ValueReference vr[], size_t n,
             const fmi3Float64 shifts[])
HELI_REFUSED(fmi3SetShiftFraction, const fmi3ValueReference vr[], size_t n,
             const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])

#ifndef HELI_CLOCKED
HELI_REFUSED(fmi3GetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
             fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
HELI_REFUSED(fmi3GetShiftDecimal, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[])
HELI_REFUSED(fmi3SetIntervalDecimal, const fmi3ValueReference vr[], size_t n,
             const fmi3Float64 intervals[])
HELI_REFUSED(fmi3ActivateModelPartition, fmi3ValueReference clock, fmi3Float64 time)
#endif

#if !defined(HELI_CLOCKED) && !defined(HELI_MODEL_EXCHANGE)
HELI_REFUSED0(fmi3EnterEventMode)
HELI_REFUSED0(fmi3EnterContinuousTimeMode)
HELI_REFUSED(fmi3UpdateDiscreteStates, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *d,
             fmi3Boolean *e, fmi3Boolean *f, fmi3Float64 *g)
HELI_REFUSED(fmi3CompletedIntegratorStep, fmi3Boolean no_prior, fmi3Boolean *a,
             fmi3Boolean *b)
HELI_REFUSED(fmi3SetTime, fmi3Float64 time)
HELI_REFUSED(fmi3SetContinuousStates, const fmi3Float64 x[], size_t n)
HELI_REFUSED(fmi3GetContinuousStateDerivatives, fmi3Float64 dx[], size_t n)
HELI_REFUSED(fmi3GetEventIndicators, fmi3Float64 z[], size_t n)
HELI_REFUSED(fmi3GetContinuousStates, fmi3Float64 x[], size_t n)
HELI_REFUSED(fmi3GetNominalsOfContinuousStates, fmi3Float64 x[], size_t n)
HELI_REFUSED(fmi3GetNumberOfEventIndicators, size_t *n)
HELI_REFUSED(fmi3GetNumberOfContinuousStates, size_t *n)
#endif

#if defined(HELI_CLOCKED) || defined(HELI_MODEL_EXCHANGE)
/* The numbers model exchange asks for: the clocked build has no states, no indicators. */
#ifndef N_CONTINUOUS_STATES
#define N_CONTINUOUS_STATES 0u
#define N_EVENT_INDICATORS 0u
#endif

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n)
{
    (void)c;
    *n = N_CONTINUOUS_STATES;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n)
{
    (void)c;
    *n = N_EVENT_INDICATORS;
    return fmi3OK;
}
#endif

#ifdef HELI_MODEL_EXCHANGE

/* -- model exchange: the model's continuous states and the stops' events --------------- */

fmi3Status fmi3EnterEventMode(fmi3Instance comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_enter_event_mode(&c->s, c->name, "fmi3EnterEventMode", &message),
                   &message);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance comp)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_enter_continuous(&c->s, c->name, "fmi3EnterContinuousTimeMode",
                                             &message), &message);
}

/* The event iteration: the stops' resets (model_event_update); no time events. */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance comp, fmi3Boolean *needs_update,
                                    fmi3Boolean *terminate, fmi3Boolean *nominals_changed,
                                    fmi3Boolean *values_changed,
                                    fmi3Boolean *next_event_time_defined,
                                    fmi3Float64 *next_event_time)
{
    Instance *c = comp;
    Message message;
    int changed = 0;
    if (state_event_update(&c->s, c->name, "fmi3UpdateDiscreteStates", &changed, &message))
        return report(c, message.buf);
    *needs_update = fmi3False;
    *terminate = fmi3False;
    *nominals_changed = fmi3False;
    *values_changed = changed ? fmi3True : fmi3False;
    *next_event_time_defined = fmi3False;
    *next_event_time = 0.0;
    return fmi3OK;
}

/* No step events: the stops are state events (needsCompletedIntegratorStep false). */
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance comp, fmi3Boolean no_prior,
                                       fmi3Boolean *enter_event_mode, fmi3Boolean *terminate)
{
    Instance *c = comp;
    Message message;
    (void)no_prior;
    if (!state_allowed(&c->s, c->name, "fmi3CompletedIntegratorStep",
                       PHASE_BIT(PHASE_CONTINUOUS), NULL, &message))
        return report(c, message.buf);
    *enter_event_mode = fmi3False;
    *terminate = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance comp, fmi3Float64 time)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_set_time(&c->s, c->name, "fmi3SetTime", time, &message),
                   &message);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance comp, const fmi3Float64 x[], size_t n)
{
    Instance *c = comp;
    Message message;
    return outcome(c, state_set_states(&c->s, c->name, "fmi3SetContinuousStates", x, n,
                                       &message), &message);
}

/* The vectors: states, derivatives, nominals (N_CONTINUOUS_STATES), event indicators. */
HELI_GET_VECTOR(fmi3Status, fmi3OK, fmi3GetContinuousStateDerivatives,
                N_CONTINUOUS_STATES, model_derivatives)
HELI_GET_VECTOR(fmi3Status, fmi3OK, fmi3GetEventIndicators,
                N_EVENT_INDICATORS, model_event_indicators)
HELI_GET_VECTOR(fmi3Status, fmi3OK, fmi3GetContinuousStates,
                N_CONTINUOUS_STATES, model_get_states)
HELI_GET_VECTOR(fmi3Status, fmi3OK, fmi3GetNominalsOfContinuousStates,
                N_CONTINUOUS_STATES, model_nominals)
#endif

#ifdef HELI_CLOCKED

/* -- the clocked build: the input clock SAMPLE_NAME and the modes around it ------------- */

static const char *const INTERFACE_NAMES[] = {"co-simulation", "model-exchange",
                                              "scheduled-execution"};

/* 1 if the instance is of that interface, else 0 after reporting that call is not. */
static int of_interface(const Instance *c, const char *call, int interface)
{
    Message message;
    if (c->interface == interface) return 1;
    Text *t = message_begin(&message, c->name);
    text_add(t, call);
    text_add(t, " is for ");
    text_add(t, INTERFACE_NAMES[interface]);
    text_add(t, " instances; this is a ");
    text_add(t, INTERFACE_NAMES[c->interface]);
    text_add(t, " instance");
    report(c, message.buf);
    return 0;
}

/* 1 if the instance is in one of `phases`, else 0 after reporting the call and the mode. */
static int in_phase(Instance *c, const char *call, unsigned phases, const char *why)
{
    Message message;
    if (state_allowed(&c->s, c->name, call, phases, why, &message)) return 1;
    report(c, message.buf);
    return 0;
}

/* 1 if every value reference is the clock's, else 0 after naming the first that is not. */
static int clock_references(const Instance *c, const char *call,
                            const fmi3ValueReference vr[], size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (vr[i] != VR_SAMPLE) {
            Message message;
            Text *t = message_begin(&message, c->name);
            text_add(t, call);
            text_add(t, ": no Clock variable with value reference ");
            text_unsigned(t, vr[i]);
            text_add(t, " (the input clock '" SAMPLE_NAME "' is ");
            text_unsigned(t, VR_SAMPLE);
            text_add(t, ")");
            report(c, message.buf);
            return 0;
        }
    return 1;
}

#define EVENT PHASE_BIT(PHASE_EVENT)

fmi3Status fmi3GetClock(fmi3Instance comp, const fmi3ValueReference vr[], size_t n,
                        fmi3Clock values[])
{
    Instance *c = comp;
    (void)values;
    if (!clock_references(c, "fmi3GetClock", vr, n)) return fmi3Error;
    return n ? report_what(c, "fmi3GetClock: '" SAMPLE_NAME "' is an input clock, and FMI "
                           "3.0 lets an importer get output clocks only (it is set with "
                           "fmi3SetClock)")
             : fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance comp, const fmi3ValueReference vr[], size_t n,
                        const fmi3Clock values[])
{
    Instance *c = comp;
    if (!clock_references(c, "fmi3SetClock", vr, n)) return fmi3Error;
    if (!in_phase(c, "fmi3SetClock", EVENT, c->interface == INTERFACE_SE ?
                  " (scheduled execution activates '" SAMPLE_NAME "' by "
                  "fmi3ActivateModelPartition)" : " (clocks are set in event mode)"))
        return fmi3Error;
    for (size_t i = 0; i < n; i++) c->s.clock_active = values[i] ? 1 : 0;
    return fmi3OK;
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance comp, const fmi3ValueReference vr[],
                                  size_t n, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    Instance *c = comp;
    if (!clock_references(c, "fmi3GetIntervalDecimal", vr, n)) return fmi3Error;
    for (size_t i = 0; i < n; i++) {
        intervals[i] = c->s.interval;
        qualifiers[i] = c->s.interval_reported ? fmi3IntervalUnchanged : fmi3IntervalChanged;
    }
    if (n) c->s.interval_reported = 1;
    return fmi3OK;
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance comp, const fmi3ValueReference vr[],
                                  size_t n, const fmi3Float64 intervals[])
{
    Instance *c = comp;
    Message message;
    if (!clock_references(c, "fmi3SetIntervalDecimal", vr, n)) return fmi3Error;
    for (size_t i = 0; i < n; i++)
        if (state_set_interval(&c->s, c->name, intervals[i], &message))
            return report(c, message.buf);
    return fmi3OK;
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance comp, const fmi3ValueReference vr[], size_t n,
                               fmi3Float64 shifts[])
{
    Instance *c = comp;
    if (!clock_references(c, "fmi3GetShiftDecimal", vr, n)) return fmi3Error;
    for (size_t i = 0; i < n; i++) shifts[i] = 0.0;
    return fmi3OK;
}

/* Event mode, from step mode (co-simulation) or continuous-time mode (model exchange). */
fmi3Status fmi3EnterEventMode(fmi3Instance comp)
{
    Instance *c = comp;
    const char *call = "fmi3EnterEventMode";
    if (c->interface == INTERFACE_SE) return of_interface(c, call, INTERFACE_CS), fmi3Error;
    if (!in_phase(c, call, EVENT | PHASE_BIT(c->interface == INTERFACE_CS ? PHASE_STEPPING
                                                                          : PHASE_CONTINUOUS),
                  NULL))
        return fmi3Error;
    c->s.phase = PHASE_EVENT;
    return fmi3OK;
}

/* The activation of SAMPLE_NAME, if it was set: the outputs held, the model advanced.
 * The time of a co-simulation's activation is the clock's tick nearest to the instance's
 * time (state_tick_time: a doStep's t + h may be off the tick in its last bit); model
 * exchange's is the time fmi3SetTime gave. No time events: the importer schedules the
 * ticks from the clock's interval. */
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance comp, fmi3Boolean *needs_update,
                                    fmi3Boolean *terminate, fmi3Boolean *nominals_changed,
                                    fmi3Boolean *values_changed,
                                    fmi3Boolean *next_event_time_defined,
                                    fmi3Float64 *next_event_time)
{
    Instance *c = comp;
    const char *call = "fmi3UpdateDiscreteStates";
    if (c->interface == INTERFACE_SE) return of_interface(c, call, INTERFACE_CS), fmi3Error;
    if (!in_phase(c, call, EVENT, NULL)) return fmi3Error;
    if (c->s.clock_active)
        state_activate(&c->s, c->interface == INTERFACE_CS ? state_tick_time(&c->s)
                                                           : c->s.time);
    *needs_update = fmi3False;
    *terminate = fmi3False;
    *nominals_changed = fmi3False;
    *values_changed = fmi3False;
    *next_event_time_defined = fmi3False;
    *next_event_time = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance comp)
{
    Instance *c = comp;
    const char *call = "fmi3EnterStepMode";
    if (!of_interface(c, call, INTERFACE_CS) || !in_phase(c, call, EVENT, NULL))
        return fmi3Error;
    c->s.phase = PHASE_STEPPING;
    return fmi3OK;
}

/* -- model exchange: no continuous states, no event indicators ---------------------------- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance comp)
{
    Instance *c = comp;
    const char *call = "fmi3EnterContinuousTimeMode";
    if (!of_interface(c, call, INTERFACE_ME) || !in_phase(c, call, EVENT, NULL))
        return fmi3Error;
    c->s.phase = PHASE_CONTINUOUS;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance comp, fmi3Float64 time)
{
    Instance *c = comp;
    const char *call = "fmi3SetTime";
    if (!of_interface(c, call, INTERFACE_ME) ||
        !in_phase(c, call, EVENT | PHASE_BIT(PHASE_CONTINUOUS), NULL))
        return fmi3Error;
    if (!isfinite(time)) return report_what(c, "fmi3SetTime: the time is not finite");
    c->s.time = time;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance comp, fmi3Boolean no_prior,
                                       fmi3Boolean *enter_event_mode, fmi3Boolean *terminate)
{
    Instance *c = comp;
    const char *call = "fmi3CompletedIntegratorStep";
    (void)no_prior;
    if (!of_interface(c, call, INTERFACE_ME) ||
        !in_phase(c, call, PHASE_BIT(PHASE_CONTINUOUS), NULL))
        return fmi3Error;
    *enter_event_mode = fmi3False;
    *terminate = fmi3False;
    return fmi3OK;
}

/* The vectors of continuous states and event indicators have no element. */
#define HELI_EMPTY_VECTOR(call, Type, what) \
    fmi3Status call(fmi3Instance c, Type x[], size_t n) \
    { \
        (void)x; \
        return n ? report_vr(c, #call ": the FMU has no " what "; n = ", n) : fmi3OK; \
    }
HELI_EMPTY_VECTOR(fmi3SetContinuousStates, const fmi3Float64, "continuous states")
HELI_EMPTY_VECTOR(fmi3GetContinuousStates, fmi3Float64, "continuous states")
HELI_EMPTY_VECTOR(fmi3GetContinuousStateDerivatives, fmi3Float64, "continuous states")
HELI_EMPTY_VECTOR(fmi3GetNominalsOfContinuousStates, fmi3Float64, "continuous states")
HELI_EMPTY_VECTOR(fmi3GetEventIndicators, fmi3Float64, "event indicators")

/* -- scheduled execution ---------------------------------------------------------------------- */

fmi3Status fmi3ActivateModelPartition(fmi3Instance comp, fmi3ValueReference clock,
                                      fmi3Float64 time)
{
    Instance *c = comp;
    const char *call = "fmi3ActivateModelPartition";
    if (!of_interface(c, call, INTERFACE_SE) || !clock_references(c, call, &clock, 1) ||
        !in_phase(c, call, PHASE_BIT(PHASE_CLOCK_ACTIVATION), NULL))
        return fmi3Error;
    if (!isfinite(time)) return report_what(c, "fmi3ActivateModelPartition: the activation "
                                               "time is not finite");
    state_activate(&c->s, time);
    return fmi3OK;
}
#endif
