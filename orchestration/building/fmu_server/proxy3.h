/* The FMI 3.0 API of the proxy (proxy.c): every function of fmi3Functions.h; clocks,
 * intervals, shifts, model partitions and configuration mode answer fmi3Error (the master
 * refuses FMUs with clocks before it loads them). */
#include "fmi3_calls.h"       /* (fmus/common/forward) */
#define P ((Proxy *)c)

const char *fmi3GetVersion(void) { return fmi3Version; }

static fmi3Instance instantiate3(fmi3String name, uint32_t kind, fmi3String token,
                                 fmi3String location, fmi3Boolean visible, fmi3Boolean logging,
                                 fmi3Boolean event_mode, fmi3Boolean early_return,
                                 fmi3InstanceEnvironment env, fmi3LogMessageCallback log)
{
    Proxy *p = proxy_new(name, "3");
    if (!p) return NULL;
    p->env = env;
    p->log = log;
    if (instantiate(p, name, kind, token, location, visible, logging, event_mode,
                    early_return) > fmi3Warning) {
        if (p->dead) failed(p, "%s", p->death);
        proxy_free(p);
        return NULL;
    }
    return p;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token,
                                          fmi3String location, fmi3Boolean visible,
                                          fmi3Boolean logging, fmi3InstanceEnvironment env,
                                          fmi3LogMessageCallback log)
{ return instantiate3(name, 0, token, location, visible, logging, 0, 0, env, log); }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String location,
                                         fmi3Boolean visible, fmi3Boolean logging,
                                         fmi3Boolean event_mode, fmi3Boolean early_return,
                                         const fmi3ValueReference required[], size_t n_required,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update)
{
    (void)required;
    if (n_required || update) {           /* (a callback cannot cross the process) */
        if (log) log(env, fmi3Error, "logStatusError", "intermediate updates are not "
                     "forwarded to an FMU in a process of its own");
        return NULL;
    }
    return instantiate3(name, 1, token, location, visible, logging, event_mode, early_return,
                        env, log);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token,
                                               fmi3String location, fmi3Boolean visible,
                                               fmi3Boolean logging, fmi3InstanceEnvironment env,
                                               fmi3LogMessageCallback log,
                                               fmi3ClockUpdateCallback clock_update,
                                               fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock)
{
    (void)name; (void)token; (void)location; (void)visible; (void)logging;
    (void)clock_update; (void)lock; (void)unlock;
    if (log) log(env, fmi3Error, "logStatusError", "scheduled execution is not forwarded "
                 "to an FMU in a process of its own");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c) { proxy_free(P); }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String categories[])
{ return debug_logging(P, "fmi3SetDebugLogging", on, n, categories); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tol_defined, fmi3Float64 tol,
                                       fmi3Float64 start, fmi3Boolean stop_defined, fmi3Float64 stop)
{ return experiment(P, OP_ENTER_INITIALIZATION, "fmi3EnterInitializationMode", tol_defined, tol,
                    start, stop_defined, stop); }

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    fmi3Status s = plain(P, OP_EXIT_INITIALIZATION, "fmi3ExitInitializationMode");
    P->stepping = s <= fmi3Warning;
    P->learn = 0;
    return s;
}
fmi3Status fmi3EnterEventMode(fmi3Instance c) { return plain(P, OP_ENTER_EVENT_MODE, "fmi3EnterEventMode"); }
fmi3Status fmi3Terminate(fmi3Instance c) { P->stepping = 0; return plain(P, OP_TERMINATE, "fmi3Terminate"); }
fmi3Status fmi3Reset(fmi3Instance c)
{
    P->stepping = P->have_spec = P->learn = 0;
    return plain(P, OP_RESET, "fmi3Reset");
}

#define VALUES(Name, type_, T) \
    fmi3Status fmi3Get##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                             T values[], size_t n) \
    { return get_values(P, "fmi3Get" #Name, type_, vr, nvr, (void *)values, n); } \
    fmi3Status fmi3Set##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                             const T values[], size_t n) \
    { return set_values(P, "fmi3Set" #Name, type_, vr, nvr, (const void *)values, n); }
VALUES(Float32, T_FLOAT32, fmi3Float32)
VALUES(Float64, T_FLOAT64, fmi3Float64)
VALUES(Int8, T_INT8, fmi3Int8)
VALUES(UInt8, T_UINT8, fmi3UInt8)
VALUES(Int16, T_INT16, fmi3Int16)
VALUES(UInt16, T_UINT16, fmi3UInt16)
VALUES(Int32, T_INT32, fmi3Int32)
VALUES(UInt32, T_UINT32, fmi3UInt32)
VALUES(Int64, T_INT64, fmi3Int64)
VALUES(UInt64, T_UINT64, fmi3UInt64)
VALUES(Boolean, T_BOOL8, fmi3Boolean)
VALUES(String, T_STRING, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t sizes[], fmi3Binary values[], size_t n)
{
    P->cached = 0;
    values_head(P, OP_GET, T_BINARY, vr, nvr, n);
    fmi3Status s = call(P, "fmi3GetBinary");
    if (s > fmi3Warning) return s;
    char **kept = keep(P, n);
    for (size_t i = 0; i < n && kept; i++) {
        sizes[i] = (size_t)get_u64(&P->rep);
        const void *bytes = take(&P->rep, sizes[i]);
        kept[i] = malloc(sizes[i] ? sizes[i] : 1);
        if (bytes && kept[i]) memcpy(kept[i], bytes, sizes[i]);
        values[i] = (fmi3Binary)kept[i];
    }
    return P->rep.failed ? failed(P, "%s: a broken reply", "fmi3GetBinary") : s;
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t sizes[], const fmi3Binary values[], size_t n)
{
    values_head(P, OP_SET, T_BINARY, vr, nvr, n);
    for (size_t i = 0; i < n; i++) {
        put_u64(&P->req, sizes[i]);
        put(&P->req, values[i], sizes[i]);
    }
    P->cached = 0;
    if (P->stepping) return defer(P);
    return call(P, "fmi3SetBinary");
}

/* What is not forwarded (fmi3_calls.h's FMI3_PASS_EXTRA): fmi3Error, with a message. */
static void unused(fmi3Instance c, ...) { (void)c; }
#define NOT_FORWARDED(name, params, args) \
    fmi3Status fmi3##name params { \
        unused args; \
        return failed(P, "%s is not forwarded to an FMU in a process of its own", "fmi3" #name); \
    }
FMI3_PASS_EXTRA(NOT_FORWARDED)

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t *n)
{
    P->cached = 0;
    begin(P, OP_COUNT_OF);
    put_u32(&P->req, COUNT_DEPENDENCIES);
    put_u32(&P->req, vr);
    fmi3Status s = call(P, "fmi3GetNumberOfVariableDependencies");
    if (s <= fmi3Warning) *n = (size_t)get_u64(&P->rep);
    return s;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *state)
{
    uint64_t id = 0;
    fmi3Status s = state_op(P, OP_GET_STATE, "fmi3GetFMUState", 0, &id);
    *state = (fmi3FMUState)(uintptr_t)id;
    return s;
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state)
{ return state_op(P, OP_SET_STATE, "fmi3SetFMUState", (uint64_t)(uintptr_t)state, NULL); }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *state)
{
    fmi3Status s = state_op(P, OP_FREE_STATE, "fmi3FreeFMUState", (uint64_t)(uintptr_t)*state, NULL);
    *state = NULL;
    return s;
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState state, size_t *size)
{ return serialized_size(P, "fmi3SerializedFMUStateSize", state, size); }
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState state, fmi3Byte bytes[], size_t size)
{ return serialize(P, "fmi3SerializeFMUState", state, bytes, size); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte bytes[], size_t size,
                                   fmi3FMUState *state)
{ return deserialize(P, "fmi3DeserializeFMUState", bytes, size, state); }

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu,
                                        const fmi3ValueReference k[], size_t nk,
                                        const fmi3Float64 seed[], size_t nseed,
                                        fmi3Float64 sens[], size_t nsens)
{ return directional(P, "fmi3GetDirectionalDerivative", u, nu, k, nk, seed, nseed, sens, nsens); }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needed, fmi3Boolean *terminate,
                                    fmi3Boolean *nominals, fmi3Boolean *values,
                                    fmi3Boolean *defined, fmi3Float64 *next)
{
    uint32_t out[5] = {0};
    fmi3Status s = update_discrete(P, "fmi3UpdateDiscreteStates", out, next);
    *needed = out[0] != 0; *terminate = out[1] != 0; *nominals = out[2] != 0;
    *values = out[3] != 0; *defined = out[4] != 0;
    return s;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c)
{ return plain(P, OP_ENTER_CONTINUOUS_TIME_MODE, "fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean no_set_prior,
                                       fmi3Boolean *event, fmi3Boolean *terminate)
{
    uint32_t out[2] = {0};
    fmi3Status s = completed_step(P, "fmi3CompletedIntegratorStep", no_set_prior, out);
    *event = out[0] != 0;
    *terminate = out[1] != 0;
    return s;
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { return set_time(P, "fmi3SetTime", t); }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n)
{ return set_states(P, "fmi3SetContinuousStates", x, n); }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n)
{ return doubles_out(P, OP_GET_DERIVATIVES, "fmi3GetContinuousStateDerivatives", dx, n); }
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n)
{ return doubles_out(P, OP_GET_EVENT_INDICATORS, "fmi3GetEventIndicators", z, n); }
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n)
{ return doubles_out(P, OP_GET_CONTINUOUS_STATES, "fmi3GetContinuousStates", x, n); }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n)
{ return doubles_out(P, OP_GET_NOMINALS, "fmi3GetNominalsOfContinuousStates", x, n); }

static fmi3Status count_of(fmi3Instance c, uint32_t what, const char *name, size_t *n)
{
    P->cached = 0;
    begin(P, OP_COUNT_OF);
    put_u32(&P->req, what);
    fmi3Status s = call(P, name);
    if (s <= fmi3Warning) *n = (size_t)get_u64(&P->rep);
    return s;
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n)
{ return count_of(c, COUNT_EVENT_INDICATORS, "fmi3GetNumberOfEventIndicators", n); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n)
{ return count_of(c, COUNT_CONTINUOUS_STATES, "fmi3GetNumberOfContinuousStates", n); }

fmi3Status fmi3EnterStepMode(fmi3Instance c) { return plain(P, OP_ENTER_STEP_MODE, "fmi3EnterStepMode"); }

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean no_set_prior,
                      fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early,
                      fmi3Float64 *last)
{
    uint32_t out[3] = {0};
    double at = t + h;
    fmi3Status s = do_step(P, "fmi3DoStep", t, h, no_set_prior, out, &at);
    if (event) *event = out[0] != 0;
    if (terminate) *terminate = out[1] != 0;
    if (early) *early = out[2] != 0;
    if (last) *last = at;
    return s;
}

#undef P
