/* The FMI 2.0 functions that take an instance, each named once, for the binaries we put in
 * front of another (the launcher, the out-of-process server). A table is an X-macro:
 * X(name, params, args), name without its fmi2 prefix; params and args are given for the
 * functions a front binary passes through unchanged (the instance is `c`), empty for the
 * ones it writes itself. The signatures are fmi2FunctionTypes.h's, which checks them. */
#ifndef HELI_FMI2_CALLS_H
#define HELI_FMI2_CALLS_H

/* passed through unchanged by the launcher */
#define FMI2_PASS(X) \
    X(SetupExperiment, (fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start, \
                        fmi2Boolean sd, fmi2Real stop), (c, td, tol, start, sd, stop)) \
    X(EnterInitializationMode, (fmi2Component c), (c)) \
    X(Terminate, (fmi2Component c), (c)) \
    FMI2_VALUES(X, Integer, fmi2Integer) FMI2_VALUES(X, Boolean, fmi2Boolean) \
    FMI2_VALUES(X, String, fmi2String) \
    X(GetFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s)) \
    X(SetFMUstate, (fmi2Component c, fmi2FMUstate s), (c, s)) \
    X(FreeFMUstate, (fmi2Component c, fmi2FMUstate *s), (c, s)) \
    X(SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate s, size_t *size), (c, s, size)) \
    X(SerializeFMUstate, (fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size), \
      (c, s, b, size)) \
    X(DeSerializeFMUstate, (fmi2Component c, const fmi2Byte b[], size_t size, \
                            fmi2FMUstate *s), (c, b, size, s)) \
    X(GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference u[], size_t nu, \
                                 const fmi2ValueReference z[], size_t nz, \
                                 const fmi2Real dv[], fmi2Real dz[]), (c, u, nu, z, nz, dv, dz)) \
    X(SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, \
                                const fmi2Integer o[], const fmi2Real v[]), (c, vr, n, o, v)) \
    X(GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t n, \
                                 const fmi2Integer o[], fmi2Real v[]), (c, vr, n, o, v)) \
    X(CancelStep, (fmi2Component c), (c)) \
    X(GetStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Status *v), (c, k, v)) \
    X(GetIntegerStatus, (fmi2Component c, const fmi2StatusKind k, fmi2Integer *v), (c, k, v)) \
    X(GetStringStatus, (fmi2Component c, const fmi2StatusKind k, fmi2String *v), (c, k, v))

/* a type's getter and setter */
#define FMI2_VALUES(X, Type, T) \
    X(Get##Type, (fmi2Component c, const fmi2ValueReference vr[], size_t n, T v[]), \
      (c, vr, n, v)) \
    X(Set##Type, (fmi2Component c, const fmi2ValueReference vr[], size_t n, const T v[]), \
      (c, vr, n, v))

/* written by the launcher itself (pythonfmu's binary has them, with the ones above) */
#define FMI2_OWN(X) \
    X(Instantiate,,) X(FreeInstance,,) X(SetDebugLogging,,) X(ExitInitializationMode,,) \
    X(Reset,,) X(GetReal,,) X(SetReal,,) X(DoStep,,) X(GetRealStatus,,) X(GetBooleanStatus,,)

/* model exchange (which pythonfmu 0.7's binary does not have) */
#define FMI2_EXCHANGE(X) \
    X(EnterEventMode,,) X(NewDiscreteStates,,) X(EnterContinuousTimeMode,,) \
    X(CompletedIntegratorStep,,) X(SetTime,,) X(SetContinuousStates,,) X(GetDerivatives,,) \
    X(GetEventIndicators,,) X(GetContinuousStates,,) X(GetNominalsOfContinuousStates,,)

/* every one */
#define FMI2_ALL(X) FMI2_OWN(X) FMI2_PASS(X) FMI2_EXCHANGE(X)

#endif
