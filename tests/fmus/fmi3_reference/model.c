/* MissionReference3: the mission reference block (fmus/reference/model.py) as an FMI 3.0
 * co-simulation FMU, hand-written as a vendor would ship it.
 *
 * mission 0, hover: both references 0. mission 1, square wave: amplitude for the first
 * half of each period, 0 for the second, through 1/(tau s + 1)^2; references and rates
 * from the filter states (no inputs, no direct feedthrough). The filter is stepped
 * exactly, split at the square wave's edges: the same operations in the same order as the
 * Python block, so the outputs are the same doubles.
 *
 * Co-simulation only, without event mode, early return or intermediate update, with FMU
 * state (get, set, free; not serialised); every other FMI 3.0 function is exported and
 * returns fmi3Error with a message. */
#define _POSIX_C_SOURCE 200809L          /* strdup */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define TOKEN "{3c1a6f5e-2b7d-4e0a-9f3b-7d2e8a4c6b10}"
enum { VR_TIME, VR_MISSION, VR_AMPLITUDE_E, VR_AMPLITUDE_T, VR_PERIOD, VR_TAU,
       VR_ELEVATION_REF, VR_ELEVATION_REF_DOT, VR_TRAVEL_REF, VR_TRAVEL_REF_DOT,
       VR_FAIL_AT, VR_FAIL_WITH, N_VR };
enum { HOVER = 0, SQUARE = 1 };
typedef enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED, FAILED } State;

typedef struct {
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    State state;
    double time;
    fmi3Int32 mission;
    double amplitude_e, amplitude_t, period, tau;
    double x1, x2;                       /* the two lags of 1/(tau s + 1)^2 */
    double fail_at;                      /* (test build) */
    fmi3Int32 fail_with;
} Model;

/* Log the message and return the status; an error leaves the instance failed (only
 * fmi3Reset or fmi3FreeInstance are then allowed). */
static fmi3Status fail(Model *m, fmi3Status status, const char *format, ...)
{
    char text[512];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    if (m && m->log) m->log(m->environment, status, "logStatusError", text);
    if (m && status >= fmi3Error) m->state = FAILED;
    return status;
}

static void initialize(Model *m)          /* MissionReferenceModel.initialize */
{
    m->x1 = 0.0;
    m->x2 = 0.0;
}

static double output(const Model *m, fmi3ValueReference vr)
{
    switch (vr) {
    case VR_TIME: return m->time;
    case VR_AMPLITUDE_E: return m->amplitude_e;
    case VR_AMPLITUDE_T: return m->amplitude_t;
    case VR_PERIOD: return m->period;
    case VR_TAU: return m->tau;
    case VR_ELEVATION_REF: return m->amplitude_e * m->x2;
    case VR_ELEVATION_REF_DOT: return m->amplitude_e * ((m->x1 - m->x2) / m->tau);
    case VR_TRAVEL_REF: return m->amplitude_t * m->x2;
    case VR_TRAVEL_REF_DOT: return m->amplitude_t * ((m->x1 - m->x2) / m->tau);
#ifdef HELI_TEST_FAILURES
    case VR_FAIL_AT: return m->fail_at;
#endif
    default: return NAN;
    }
}

/* SecondOrderLag.advance: exact step over h with u held (repeated pole). */
static void advance(Model *m, double u, double h)
{
    double a = h / m->tau;
    double decay = exp(-a);
    double d1 = m->x1 - u;
    double d2 = m->x2 - u;
    m->x1 = u + d1 * decay;
    m->x2 = u + (d2 + d1 * a) * decay;
}

/* MissionReferenceModel.step: the filter through the square wave, split at its edges. */
static void step(Model *m, double t, double h)
{
    double end = t + h;
    while (t < end) {
        double level = 0.0, edge = end;
        if (m->mission == SQUARE) {
            double half = m->period / 2.0;
            double k = floor(t / half + 1e-9);
            level = fmod(k, 2.0) == 0.0 ? 1.0 : 0.0;
            edge = (k + 1) * half;
        }
        double stop = edge < end ? edge : end;
        advance(m, level, stop - t);
        t = stop;
    }
}

static fmi3Status check_parameters(Model *m)   /* MissionReferenceModel.validate */
{
    if (m->mission != HOVER && m->mission != SQUARE)
        return fail(m, fmi3Error, "%s (MissionReference3): parameter 'mission' = %d: unknown "
                    "mission code; known: 0 (hover), 1 (square)", m->name, (int)m->mission);
    if (!(m->period > 0.0))
        return fail(m, fmi3Error, "%s (MissionReference3): parameter 'period' = %g: must be "
                    "positive", m->name, m->period);
    if (!(m->tau > 0.0))
        return fail(m, fmi3Error, "%s (MissionReference3): parameter 'tau' = %g: must be "
                    "positive", m->name, m->tau);
    return fmi3OK;
}

/* -- life cycle ------------------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
    fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
    fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Model probe = { .name = (char *)(instanceName ? instanceName : "?"),
                    .environment = instanceEnvironment, .log = logMessage };
    if (!instantiationToken || strcmp(instantiationToken, TOKEN) != 0) {
        fail(&probe, fmi3Error, "%s: wrong instantiation token %s", probe.name,
             instantiationToken ? instantiationToken : "(none)");
        return NULL;
    }
    if (eventModeUsed) {
        fail(&probe, fmi3Error, "%s: event mode is not supported", probe.name);
        return NULL;
    }
    Model *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->name = strdup(probe.name);
    m->environment = instanceEnvironment;
    m->log = logMessage;
    m->state = INSTANTIATED;
    m->mission = SQUARE;
    m->amplitude_e = 0.3490658503988659;          /* math.radians(20.0) */
    m->amplitude_t = 0.3490658503988659;
    m->period = 100.0;
    m->tau = 3.0;
    m->fail_at = 1e308;
    initialize(m);
    return m;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Model *m = instance;
    if (!m) return;
    free(m->name);
    free(m);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
    fmi3Float64 tolerance, fmi3Float64 startTime, fmi3Boolean stopTimeDefined,
    fmi3Float64 stopTime)
{
    Model *m = instance;
    if (m->state != INSTANTIATED)
        return fail(m, fmi3Error, "%s: fmi3EnterInitializationMode out of order", m->name);
    m->time = startTime;
    m->state = INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Model *m = instance;
    if (m->state != INITIALIZATION)
        return fail(m, fmi3Error, "%s: fmi3ExitInitializationMode out of order", m->name);
    fmi3Status status = check_parameters(m);
    if (status != fmi3OK) return status;
    initialize(m);
    m->state = STEP;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Model *m = instance;
    if (m->state == FAILED)
        return fail(m, fmi3Error, "%s: fmi3Terminate after an error", m->name);
    m->state = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Model *m = instance;
    fmi3LogMessageCallback log = m->log;
    fmi3InstanceEnvironment environment = m->environment;
    char *name = m->name;
    memset(m, 0, sizeof *m);
    m->name = name;
    m->log = log;
    m->environment = environment;
    m->state = INSTANTIATED;
    m->mission = SQUARE;
    m->amplitude_e = 0.3490658503988659;
    m->amplitude_t = 0.3490658503988659;
    m->period = 100.0;
    m->tau = 3.0;
    m->fail_at = 1e308;
    initialize(m);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
    fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
    fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
    fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Model *m = instance;
    double t = currentCommunicationPoint, h = communicationStepSize;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = t;
    if (m->state != STEP)
        return fail(m, fmi3Error, "%s (MissionReference3): doStep called before the end of "
                    "initialisation", m->name);
    if (!(isfinite(h) && h > 0.0))
        return fail(m, fmi3Error, "%s (MissionReference3): communication step %g at t = %g "
                    "must be positive", m->name, h, t);
#ifdef HELI_TEST_FAILURES
    if (t >= m->fail_at && m->fail_with == 5) {
        *terminateSimulation = fmi3True;
        return fmi3OK;
    }
    if (t >= m->fail_at && m->fail_with >= 2 && m->fail_with <= 4)
        return fail(m, (fmi3Status)m->fail_with, "%s: failing at t = %g as asked", m->name, t);
#endif
    step(m, t, h);
    m->time = t + h;
    *lastSuccessfulTime = m->time;
    return fmi3OK;
}

/* -- values ---------------------------------------------------------------------------- */

#define CHECK_COUNT(m, n, nValues) \
    if ((n) != (nValues)) return fail(m, fmi3Error, "%s: %zu values for %zu scalar " \
                                      "variables", (m)->name, (size_t)(nValues), (size_t)(n))

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    Model *m = instance;
    CHECK_COUNT(m, nvr, nValues);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_MISSION || vr[i] == VR_FAIL_WITH || vr[i] >= N_VR)
            return fail(m, fmi3Error, "%s: no Float64 variable with value reference %u",
                        m->name, vr[i]);
        values[i] = output(m, vr[i]);
    }
    return fmi3OK;
}

/* Parameters are fixed: settable until the end of initialisation (else logged, failed). */
static int settable(Model *m, fmi3ValueReference vr)
{
    if (m->state == INSTANTIATED || m->state == INITIALIZATION) return 1;
    fail(m, fmi3Error, "%s (MissionReference3): parameter with value reference %u is fixed; "
         "set it before the end of initialisation", m->name, vr);
    return 0;
}

static fmi3Status set_float64(Model *m, fmi3ValueReference vr, double value)
{
    double *target;
    switch (vr) {
    case VR_AMPLITUDE_E: target = &m->amplitude_e; break;
    case VR_AMPLITUDE_T: target = &m->amplitude_t; break;
    case VR_PERIOD: target = &m->period; break;
    case VR_TAU: target = &m->tau; break;
#ifdef HELI_TEST_FAILURES
    case VR_FAIL_AT: target = &m->fail_at; break;
#endif
    default:
        return fail(m, fmi3Error, "%s: the variable with value reference %u cannot be set",
                    m->name, vr);
    }
    if (!settable(m, vr)) return fmi3Error;
    if (!isfinite(value))
        return fail(m, fmi3Error, "%s (MissionReference3): parameter with value reference %u "
                    "= %g is not finite", m->name, vr, value);
    *target = value;
    initialize(m);        /* outputs reflect the parameters in initialisation mode */
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    Model *m = instance;
    CHECK_COUNT(m, nvr, nValues);
    for (size_t i = 0; i < nvr; i++) {
        fmi3Status status = set_float64(m, vr[i], values[i]);
        if (status != fmi3OK) return status;
    }
    return fmi3OK;
}

/* The Int32 variable of a value reference (mission; fail_with in the test build), or
 * NULL, the error logged and the instance failed. */
static fmi3Int32 *int32_variable(Model *m, fmi3ValueReference vr)
{
    if (vr == VR_MISSION) return &m->mission;
#ifdef HELI_TEST_FAILURES
    if (vr == VR_FAIL_WITH) return &m->fail_with;
#endif
    fail(m, fmi3Error, "%s: no Int32 variable with value reference %u", m->name, vr);
    return NULL;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues)
{
    Model *m = instance;
    CHECK_COUNT(m, nvr, nValues);
    for (size_t i = 0; i < nvr; i++) {
        fmi3Int32 *variable = int32_variable(m, vr[i]);
        if (!variable) return fmi3Error;
        values[i] = *variable;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
{
    Model *m = instance;
    CHECK_COUNT(m, nvr, nValues);
    for (size_t i = 0; i < nvr; i++) {
        fmi3Int32 *variable = int32_variable(m, vr[i]);
        if (!variable) return fmi3Error;
        if (!settable(m, vr[i])) return fmi3Error;
        *variable = values[i];
        initialize(m);
    }
    return fmi3OK;
}

/* -- FMU state: a copy of the model (its name and callbacks stay the instance's) -------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Model *m = instance, *copy = *FMUState ? *FMUState : malloc(sizeof *copy);
    if (!copy) return fail(m, fmi3Error, "%s: out of memory for an FMU state", m->name);
    *copy = *m;
    *FMUState = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Model *m = instance;
    const Model *state = FMUState;
    if (!state) return fail(m, fmi3Error, "%s: no FMU state given", m->name);
    char *name = m->name;
    fmi3LogMessageCallback log = m->log;
    fmi3InstanceEnvironment environment = m->environment;
    *m = *state;
    m->name = name;
    m->log = log;
    m->environment = environment;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

/* -- everything else: not offered (co-simulation without events, no FMU state) ---------- */

#define UNSUPPORTED(what) return fail((Model *)instance, fmi3Error, "%s: " what " is not " \
                                       "supported", instance ? ((Model *)instance)->name : "?")

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
    fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage) { return NULL; }
fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
    fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption,
    fmi3UnlockPreemptionCallback unlockPreemption) { return NULL; }
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { UNSUPPORTED("fmi3EnterEventMode"); }

#define GETTER(T, name) \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, \
                    T values[], size_t nValues) { UNSUPPORTED(#name); }
#define SETTER(T, name) \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, \
                    const T values[], size_t nValues) { UNSUPPORTED(#name); }
GETTER(fmi3Float32, fmi3GetFloat32) SETTER(fmi3Float32, fmi3SetFloat32)
GETTER(fmi3Int8, fmi3GetInt8)       SETTER(fmi3Int8, fmi3SetInt8)
GETTER(fmi3UInt8, fmi3GetUInt8)     SETTER(fmi3UInt8, fmi3SetUInt8)
GETTER(fmi3Int16, fmi3GetInt16)     SETTER(fmi3Int16, fmi3SetInt16)
GETTER(fmi3UInt16, fmi3GetUInt16)   SETTER(fmi3UInt16, fmi3SetUInt16)
GETTER(fmi3UInt32, fmi3GetUInt32)   SETTER(fmi3UInt32, fmi3SetUInt32)
GETTER(fmi3Int64, fmi3GetInt64)     SETTER(fmi3Int64, fmi3SetInt64)
GETTER(fmi3UInt64, fmi3GetUInt64)   SETTER(fmi3UInt64, fmi3SetUInt64)
GETTER(fmi3Boolean, fmi3GetBoolean) SETTER(fmi3Boolean, fmi3SetBoolean)
GETTER(fmi3String, fmi3GetString)   SETTER(fmi3String, fmi3SetString)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
    size_t valueSizes[], fmi3Binary values[], size_t nValues) { UNSUPPORTED("fmi3GetBinary"); }
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
    const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
    { UNSUPPORTED("fmi3SetBinary"); }
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
    fmi3Clock values[]) { UNSUPPORTED("fmi3GetClock"); }
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
    const fmi3Clock values[]) { UNSUPPORTED("fmi3SetClock"); }
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
    fmi3ValueReference valueReference, size_t *nDependencies)
    { UNSUPPORTED("fmi3GetNumberOfVariableDependencies"); }
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
    size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
    size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
    size_t nDependencies) { UNSUPPORTED("fmi3GetVariableDependencies"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
    size_t *size) { UNSUPPORTED("fmi3SerializedFMUStateSize"); }
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
    fmi3Byte serializedState[], size_t size) { UNSUPPORTED("fmi3SerializeFMUState"); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
    size_t size, fmi3FMUState *FMUState) { UNSUPPORTED("fmi3DeserializeFMUState"); }

#define DERIVATIVE(name) \
    fmi3Status name(fmi3Instance instance, const fmi3ValueReference unknowns[], \
        size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns, \
        const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], \
        size_t nSensitivity) { UNSUPPORTED(#name); }
DERIVATIVE(fmi3GetDirectionalDerivative)
DERIVATIVE(fmi3GetAdjointDerivative)

#define NO_ARGUMENTS(name) fmi3Status name(fmi3Instance instance) { UNSUPPORTED(#name); }
NO_ARGUMENTS(fmi3EnterConfigurationMode)
NO_ARGUMENTS(fmi3ExitConfigurationMode)
NO_ARGUMENTS(fmi3EvaluateDiscreteStates)
NO_ARGUMENTS(fmi3EnterContinuousTimeMode)
NO_ARGUMENTS(fmi3EnterStepMode)

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
    { UNSUPPORTED("fmi3GetIntervalDecimal"); }
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
    fmi3IntervalQualifier qualifiers[]) { UNSUPPORTED("fmi3GetIntervalFraction"); }
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, fmi3Float64 shifts[]) { UNSUPPORTED("fmi3GetShiftDecimal"); }
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
    { UNSUPPORTED("fmi3GetShiftFraction"); }
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, const fmi3Float64 intervals[]) { UNSUPPORTED("fmi3SetIntervalDecimal"); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
    { UNSUPPORTED("fmi3SetIntervalFraction"); }
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, const fmi3Float64 shifts[]) { UNSUPPORTED("fmi3SetShiftDecimal"); }
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
    { UNSUPPORTED("fmi3SetShiftFraction"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance,
    fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
    fmi3Boolean *nominalsOfContinuousStatesChanged,
    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
    fmi3Float64 *nextEventTime) { UNSUPPORTED("fmi3UpdateDiscreteStates"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
    fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode,
    fmi3Boolean *terminateSimulation) { UNSUPPORTED("fmi3CompletedIntegratorStep"); }
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { UNSUPPORTED("fmi3SetTime"); }

#define STATES(name, qualifier) \
    fmi3Status name(fmi3Instance instance, qualifier fmi3Float64 values[], size_t n) \
    { UNSUPPORTED(#name); }
STATES(fmi3SetContinuousStates, const)
STATES(fmi3GetContinuousStateDerivatives, )
STATES(fmi3GetEventIndicators, )
STATES(fmi3GetContinuousStates, )
STATES(fmi3GetNominalsOfContinuousStates, )

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
    { UNSUPPORTED("fmi3GetNumberOfEventIndicators"); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
    { UNSUPPORTED("fmi3GetNumberOfContinuousStates"); }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
    { UNSUPPORTED("fmi3GetOutputDerivatives"); }
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
    fmi3Float64 activationTime) { UNSUPPORTED("fmi3ActivateModelPartition"); }
