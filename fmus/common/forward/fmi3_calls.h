/* The FMI 3.0 functions that take an instance, each named once, for the binaries we put in
 * front of another (the launcher, the out-of-process proxy and server). A table is an
 * X-macro: X(name, params, args), name without its fmi3 prefix; params and args are given
 * for the functions a front binary passes through unchanged (the instance is `c`), empty
 * for the ones it writes itself. The signatures are fmi3FunctionTypes.h's, which checks
 * them. */
#ifndef HELI_FMI3_CALLS_H
#define HELI_FMI3_CALLS_H

/* passed through unchanged by the launcher */
#define FMI3_PASS(X) \
    X(EnterInitializationMode, (fmi3Instance c, fmi3Boolean td, fmi3Float64 tol, \
                                fmi3Float64 start, fmi3Boolean sd, fmi3Float64 stop), \
      (c, td, tol, start, sd, stop)) \
    X(Terminate, (fmi3Instance c), (c)) \
    FMI3_VALUES(X, Float32, fmi3Float32) FMI3_VALUES(X, Int8, fmi3Int8) \
    FMI3_VALUES(X, UInt8, fmi3UInt8) FMI3_VALUES(X, Int16, fmi3Int16) \
    FMI3_VALUES(X, UInt16, fmi3UInt16) FMI3_VALUES(X, Int32, fmi3Int32) \
    FMI3_VALUES(X, UInt32, fmi3UInt32) FMI3_VALUES(X, Int64, fmi3Int64) \
    FMI3_VALUES(X, UInt64, fmi3UInt64) FMI3_VALUES(X, Boolean, fmi3Boolean) \
    FMI3_VALUES(X, String, fmi3String) \
    X(GetBinary, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sizes[], \
                  fmi3Binary v[], size_t n), (c, vr, nvr, sizes, v, n)) \
    X(SetBinary, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                  const size_t sizes[], const fmi3Binary v[], size_t n), \
      (c, vr, nvr, sizes, v, n)) \
    X(GetNumberOfVariableDependencies, (fmi3Instance c, fmi3ValueReference vr, size_t *n), \
      (c, vr, n)) \
    X(GetFMUState, (fmi3Instance c, fmi3FMUState *s), (c, s)) \
    X(SetFMUState, (fmi3Instance c, fmi3FMUState s), (c, s)) \
    X(FreeFMUState, (fmi3Instance c, fmi3FMUState *s), (c, s)) \
    X(SerializedFMUStateSize, (fmi3Instance c, fmi3FMUState s, size_t *size), (c, s, size)) \
    X(SerializeFMUState, (fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t size), \
      (c, s, b, size)) \
    X(DeserializeFMUState, (fmi3Instance c, const fmi3Byte b[], size_t size, \
                            fmi3FMUState *s), (c, b, size, s)) \
    X(GetDirectionalDerivative, FMI3_DERIVATIVE_PARAMS, FMI3_DERIVATIVE_ARGS) \
    X(GetNumberOfEventIndicators, (fmi3Instance c, size_t *n), (c, n)) \
    X(GetNumberOfContinuousStates, (fmi3Instance c, size_t *n), (c, n)) \
    X(EnterStepMode, (fmi3Instance c), (c)) \
    FMI3_PASS_EXTRA(X)

/* passed through too, beyond what the master calls: clocks, intervals, shifts, model
 * partitions, configuration mode, dependencies, adjoint and output derivatives, the
 * evaluation of discrete states (the proxy refuses them) */
#define FMI3_PASS_EXTRA(X) \
    X(GetClock, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Clock v[]), \
      (c, vr, n, v)) \
    X(SetClock, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                 const fmi3Clock v[]), (c, vr, n, v)) \
    X(GetVariableDependencies, (fmi3Instance c, fmi3ValueReference dependent, size_t e1[], \
                                fmi3ValueReference independents[], size_t e2[], \
                                fmi3DependencyKind kinds[], size_t n), \
      (c, dependent, e1, independents, e2, kinds, n)) \
    X(GetAdjointDerivative, FMI3_DERIVATIVE_PARAMS, FMI3_DERIVATIVE_ARGS) \
    X(EnterConfigurationMode, (fmi3Instance c), (c)) \
    X(ExitConfigurationMode, (fmi3Instance c), (c)) \
    X(GetIntervalDecimal, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                           fmi3Float64 v[], fmi3IntervalQualifier q[]), (c, vr, n, v, q)) \
    X(GetIntervalFraction, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                            fmi3UInt64 a[], fmi3UInt64 b[], fmi3IntervalQualifier q[]), \
      (c, vr, n, a, b, q)) \
    X(GetShiftDecimal, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                        fmi3Float64 v[]), (c, vr, n, v)) \
    X(GetShiftFraction, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                         fmi3UInt64 a[], fmi3UInt64 b[]), (c, vr, n, a, b)) \
    X(SetIntervalDecimal, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                           const fmi3Float64 v[]), (c, vr, n, v)) \
    X(SetIntervalFraction, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                            const fmi3UInt64 a[], const fmi3UInt64 b[]), (c, vr, n, a, b)) \
    X(SetShiftDecimal, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                        const fmi3Float64 v[]), (c, vr, n, v)) \
    X(SetShiftFraction, (fmi3Instance c, const fmi3ValueReference vr[], size_t n, \
                         const fmi3UInt64 a[], const fmi3UInt64 b[]), (c, vr, n, a, b)) \
    X(EvaluateDiscreteStates, (fmi3Instance c), (c)) \
    X(GetOutputDerivatives, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, \
                             const fmi3Int32 orders[], fmi3Float64 v[], size_t n), \
      (c, vr, nvr, orders, v, n)) \
    X(ActivateModelPartition, (fmi3Instance c, fmi3ValueReference clock, fmi3Float64 t), \
      (c, clock, t))

/* a type's getter and setter */
#define FMI3_VALUES(X, Type, T) \
    X(Get##Type, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, T v[], \
                  size_t n), (c, vr, nvr, v, n)) \
    X(Set##Type, (fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const T v[], \
                  size_t n), (c, vr, nvr, v, n))
#define FMI3_DERIVATIVE_PARAMS \
    (fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[], \
     size_t nk, const fmi3Float64 seed[], size_t nseed, fmi3Float64 sens[], size_t nsens)
#define FMI3_DERIVATIVE_ARGS (c, u, nu, k, nk, seed, nseed, sens, nsens)

/* model exchange's, passed through on a model-exchange instance only */
#define FMI3_PASS_EXCHANGE(X) \
    X(CompletedIntegratorStep, (fmi3Instance c, fmi3Boolean no_prior, fmi3Boolean *event, \
                                fmi3Boolean *terminate), (c, no_prior, event, terminate)) \
    X(SetTime, (fmi3Instance c, fmi3Float64 t), (c, t)) \
    X(SetContinuousStates, (fmi3Instance c, const fmi3Float64 x[], size_t n), (c, x, n)) \
    X(GetContinuousStateDerivatives, (fmi3Instance c, fmi3Float64 dx[], size_t n), (c, dx, n)) \
    X(GetEventIndicators, (fmi3Instance c, fmi3Float64 z[], size_t n), (c, z, n)) \
    X(GetContinuousStates, (fmi3Instance c, fmi3Float64 x[], size_t n), (c, x, n)) \
    X(GetNominalsOfContinuousStates, (fmi3Instance c, fmi3Float64 x[], size_t n), (c, x, n))

/* written by the launcher itself */
#define FMI3_OWN(X) \
    X(InstantiateCoSimulation,,) X(InstantiateModelExchange,,) X(FreeInstance,,) \
    X(SetDebugLogging,,) X(ExitInitializationMode,,) X(EnterEventMode,,) X(Reset,,) \
    X(GetFloat64,,) X(SetFloat64,,) X(UpdateDiscreteStates,,) X(EnterContinuousTimeMode,,) \
    X(DoStep,,)

/* every one (pythonfmu3's binary has them all) */
#define FMI3_ALL(X) FMI3_OWN(X) FMI3_PASS(X) FMI3_PASS_EXCHANGE(X)

#endif
