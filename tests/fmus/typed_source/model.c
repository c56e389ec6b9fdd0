/* TypedSource: a small FMI 2.0 co-simulation FMU in C with variables of every type, for
 * the master's tests (a vendor-style FMU: no Python, its own modelDescription).
 * At each doStep: n += 1; steps = n + offset; phase cycles 1, 2, 3; high = steps % 4 >= 2;
 * label = "s<steps>"; x = t + h + level. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

typedef struct {
    int n, offset, steps, phase, high;
    double level, x, t;
    char label[32];
    const fmi2CallbackFunctions *cb;
    fmi2String name;
} Model;

static void outputs(Model *m)
{
    m->steps = m->n + m->offset;
    m->phase = m->n % 3 + 1;
    m->high = (m->steps % 4) >= 2;
    snprintf(m->label, sizeof m->label, "s%d", m->steps);
    m->x = m->t + m->level;
}

static fmi2Status bad(Model *m, const char *what, unsigned vr)
{
    m->cb->logger(m->cb->componentEnvironment, m->name, fmi2Error, "logStatusError",
                  "%s: no variable with value reference %u", what, vr);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String uri,
                              const fmi2CallbackFunctions *cb, fmi2Boolean v, fmi2Boolean l)
{
    (void)type; (void)uri; (void)v; (void)l;
    if (strcmp(guid, "{5c1f3e2a-typed-source-0001}") != 0) return NULL;
    Model *m = calloc(1, sizeof *m);
    m->cb = cb;
    m->name = name;
    m->level = 0.5;
    outputs(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String k[])
{ (void)c; (void)on; (void)n; (void)k; return fmi2OK; }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start,
                               fmi2Boolean sd, fmi2Real stop)
{ (void)td; (void)tol; (void)sd; (void)stop; ((Model *)c)->t = start; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { outputs(c); return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c)
{
    Model *m = c;
    m->n = m->offset = 0; m->t = 0.0; m->level = 0.5;
    outputs(m);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 4) v[i] = m->x;
        else if (vr[i] == 6) v[i] = m->level;
        else return bad(m, "fmi2GetReal", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = m->steps;
        else if (vr[i] == 1) v[i] = m->phase;
        else if (vr[i] == 5) v[i] = m->offset;
        else return bad(m, "fmi2GetInteger", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2) v[i] = m->high;
        else return bad(m, "fmi2GetBoolean", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 3) v[i] = m->label;
        else return bad(m, "fmi2GetString", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 6) m->level = v[i];
        else return bad(m, "fmi2SetReal", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 5) m->offset = v[i];
        else return bad(m, "fmi2SetInteger", vr[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{ (void)v; return n ? bad(c, "fmi2SetBoolean", vr[0]) : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{ (void)v; return n ? bad(c, "fmi2SetString", vr[0]) : fmi2OK; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean np)
{
    Model *m = c;
    (void)np;
    m->n += 1;
    m->t = t + h;
    outputs(m);
    return fmi2OK;
}

/* FMU states and directional derivatives: not offered (../fmi2_unsupported.c). */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[])
{ (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer o[], fmi2Real v[])
{ (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v)
{ (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{ (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v)
{ (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{ (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v)
{ (void)c; (void)k; (void)v; return fmi2Error; }
