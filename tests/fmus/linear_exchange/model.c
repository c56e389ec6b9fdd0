/* LinearExchange: a small FMI 2.0 model-exchange FMU in C for the tests of model-exchange
 * FMUs solved together (a vendor-style FMU: no Python, model exchange only).
 *
 * One continuous state x, one input u, one discrete state `level`:
 *     der(x) = a x + b u + g level          y = c x + d u + e level
 * `level` is level0 before t_switch and level1 from it on: a time event at t_switch
 * (nextEventTime); with a period > 0, from t_switch on a square wave: level1 for half
 * the period, level0 for the other half, an event at every edge. When an integrator step completes with x > reset_above, the FMU asks
 * for event mode (a step event, fmi2CompletedIntegratorStep) and the event resets x to
 * x0. `evaluations` counts the calls of fmi2GetDerivatives (the right-hand sides an
 * integrator evaluated: at least one per integrator step). With these parameters one
 * binary is a first-order lag, a cascade's stage, a step source, a sawtooth or one half
 * of an algebraic loop (d != 0; its modelDescription then declares y dependent on u). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

enum { VR_X, VR_DER_X, VR_U, VR_Y, VR_A, VR_B, VR_C, VR_D, VR_G, VR_E, VR_X0, VR_LEVEL0,
       VR_LEVEL1, VR_T_SWITCH, VR_RESET_ABOVE, VR_EVALUATIONS, VR_LEVEL, VR_PERIOD, N_VR };
enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED };

typedef struct {
    double v[N_VR];               /* every variable, by value reference */
    double time;
    int phase;
    const fmi2CallbackFunctions *cb;
    fmi2String name;
} Model;

static const double START[N_VR] = {
    [VR_A] = -1.0, [VR_B] = 1.0, [VR_C] = 1.0, [VR_T_SWITCH] = 1e308,
    [VR_RESET_ABOVE] = 1e308 };
#define NEVER 1e300      /* t_switch at or beyond it: no time event */

static void start(Model *m)
{
    memcpy(m->v, START, sizeof m->v);
    m->time = 0.0;
    m->phase = INSTANTIATED;
}

/* The square wave's half periods since t_switch (the edge at t counted from t on), or
 * -1 before t_switch. */
static double edges(const Model *m)
{
    const double *p = m->v;
    if (m->time < p[VR_T_SWITCH] - 1e-12 * fmax(1.0, fabs(m->time))) return -1.0;
    if (!(p[VR_PERIOD] > 0)) return 0.0;
    return floor((m->time - p[VR_T_SWITCH]) / (p[VR_PERIOD] / 2) + 1e-9);
}

static void level_at(Model *m)
{
    double k = edges(m);
    m->v[VR_LEVEL] = k < 0 || fmod(k, 2.0) != 0.0 ? m->v[VR_LEVEL0] : m->v[VR_LEVEL1];
}

/* The next time event after the time: t_switch, the square wave's next edge, or none
 * (NEVER). */
static double next_event(const Model *m)
{
    const double *p = m->v;
    double k = edges(m);
    if (p[VR_T_SWITCH] >= NEVER) return NEVER;
    if (k < 0) return p[VR_T_SWITCH];
    return p[VR_PERIOD] > 0 ? p[VR_T_SWITCH] + (k + 1) * (p[VR_PERIOD] / 2) : NEVER;
}

static double derivative(Model *m)
{
    double *p = m->v;
    return p[VR_A] * p[VR_X] + p[VR_B] * p[VR_U] + p[VR_G] * p[VR_LEVEL];
}

static fmi2Status fail(Model *m, const char *what, unsigned vr)
{
    m->cb->logger(m->cb->componentEnvironment, m->name, fmi2Error, "logStatusError",
                  "%s: value reference %u is not settable here", what, vr);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String uri,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log)
{
    (void)uri; (void)vis; (void)log;
    if (type != fmi2ModelExchange || strcmp(guid, "{7d2e9c41-linear-exchange-0001}") != 0)
        return NULL;
    Model *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->cb = cb;
    m->name = name;
    start(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String k[])
{ (void)c; (void)on; (void)n; (void)k; return fmi2OK; }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real stop)
{ (void)td; (void)tol; (void)sd; (void)stop; ((Model *)c)->time = t0; return fmi2OK; }

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Model *m = c;
    m->phase = INITIALIZATION;
    m->v[VR_X] = m->v[VR_X0];
    level_at(m);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { ((Model *)c)->phase = EVENT; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { ((Model *)c)->phase = TERMINATED; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { start(c); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real out[])
{
    Model *m = c;
    double *p = m->v;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VR) return fail(m, "fmi2GetReal", vr[i]);
        if (vr[i] == VR_Y) out[i] = p[VR_C] * p[VR_X] + p[VR_D] * p[VR_U] + p[VR_E] * p[VR_LEVEL];
        else if (vr[i] == VR_DER_X) out[i] = derivative(m);
        else out[i] = p[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real in[])
{
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        int parameter = (vr[i] >= VR_A && vr[i] <= VR_RESET_ABOVE) || vr[i] == VR_PERIOD;
        if (!(vr[i] == VR_U || (parameter && m->phase <= INITIALIZATION)))
            return fail(m, "fmi2SetReal", vr[i]);
        m->v[vr[i]] = in[i];
        if (vr[i] == VR_X0 && m->phase == INITIALIZATION) m->v[VR_X] = in[i];
        if (m->phase == INITIALIZATION) level_at(m);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer o[])
{ (void)o; return n ? fail(c, "fmi2GetInteger", vr[0]) : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean o[])
{ (void)o; return n ? fail(c, "fmi2GetBoolean", vr[0]) : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String o[])
{ (void)o; return n ? fail(c, "fmi2GetString", vr[0]) : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer i[])
{ (void)i; return n ? fail(c, "fmi2SetInteger", vr[0]) : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean i[])
{ (void)i; return n ? fail(c, "fmi2SetBoolean", vr[0]) : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String i[])
{ (void)i; return n ? fail(c, "fmi2SetString", vr[0]) : fmi2OK; }

/* -- model exchange ------------------------------------------------------------------- */
fmi2Status fmi2EnterEventMode(fmi2Component c) { ((Model *)c)->phase = EVENT; return fmi2OK; }

/* The event iteration: the level at this time, x reset if it is above reset_above. */
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Model *m = c;
    double *p = m->v;
    level_at(m);
    int reset = p[VR_X] > p[VR_RESET_ABOVE];
    if (reset) p[VR_X] = p[VR_X0];
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = reset ? fmi2True : fmi2False;
    info->nextEventTime = next_event(m);
    info->nextEventTimeDefined = info->nextEventTime < NEVER ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ((Model *)c)->phase = CONTINUOUS; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_prior,
                                       fmi2Boolean *enter_event_mode, fmi2Boolean *terminate)
{
    Model *m = c;
    (void)no_prior;
    *enter_event_mode = m->v[VR_X] > m->v[VR_RESET_ABOVE] ? fmi2True : fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Model *)c)->time = t; return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n)
{
    if (n != 1) return fail(c, "fmi2SetContinuousStates", (unsigned)n);
    ((Model *)c)->v[VR_X] = x[0];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n)
{
    Model *m = c;
    if (n != 1) return fail(m, "fmi2GetDerivatives", (unsigned)n);
    m->v[VR_EVALUATIONS] += 1;
    dx[0] = derivative(m);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n)
{ (void)z; return n ? fail(c, "fmi2GetEventIndicators", (unsigned)n) : fmi2OK; }

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n)
{
    if (n != 1) return fail(c, "fmi2GetContinuousStates", (unsigned)n);
    x[0] = ((Model *)c)->v[VR_X];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n)
{
    if (n != 1) return fail(c, "fmi2GetNominalsOfContinuousStates", (unsigned)n);
    x[0] = 1.0;
    return fmi2OK;
}

/* FMU states and directional derivatives: not offered (../fmi2_unsupported.c). */
