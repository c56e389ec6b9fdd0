/* A plain C host that imports an FMI 2.0 FMU as model exchange and integrates it itself,
 * as a tool's solver would, with no Python in the process: classical RK4 at a fixed step
 * on the FMU's derivatives, the inputs held, the event indicators checked at the end of
 * every step (a sign change from positive is an event: event mode, the event iteration,
 * continuous-time mode, the states read back).
 *
 * Usage: me_host BINARY GUID URI N_STATES N_INDICATORS VR_VF VR_VB VF VB STEP STEPS
 * Prints "x t x0 x1 ..." after every step, then "events N"; exit 0 if every call was OK. */
#include <math.h>
#include "harness.h"

#define MAX 16

static void *lib;

static void *function(const char *name)
{
    return fmi_function(lib, "me_host", name);
}

#define CALL(type, name, ...) \
    do { \
        if (((type *)function(#name))(__VA_ARGS__) != fmi2OK) { \
            fprintf(stderr, "me_host: %s failed\n", #name); \
            return 1; \
        } \
    } while (0)

static fmi2Component c;
static size_t nx, nz;

/* dx at time t and state x. */
static int derivatives(double t, const double *x, double *dx)
{
    CALL(fmi2SetTimeTYPE, fmi2SetTime, c, t);
    CALL(fmi2SetContinuousStatesTYPE, fmi2SetContinuousStates, c, x, nx);
    CALL(fmi2GetDerivativesTYPE, fmi2GetDerivatives, c, dx, nx);
    return 0;
}

/* The event iteration; the states read back into x. */
static int event(double *x)
{
    fmi2EventInfo info = {fmi2True, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
    CALL(fmi2EnterEventModeTYPE, fmi2EnterEventMode, c);
    while (info.newDiscreteStatesNeeded && !info.terminateSimulation)
        CALL(fmi2NewDiscreteStatesTYPE, fmi2NewDiscreteStates, c, &info);
    CALL(fmi2EnterContinuousTimeModeTYPE, fmi2EnterContinuousTimeMode, c);
    CALL(fmi2GetContinuousStatesTYPE, fmi2GetContinuousStates, c, x, nx);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 12) {
        fprintf(stderr, "usage: me_host BINARY GUID URI N_STATES N_INDICATORS VR_VF VR_VB VF "
                "VB STEP STEPS\n");
        return 2;
    }
    if (!(lib = library_open(argv[1]))) {
        fprintf(stderr, "me_host: %s\n", library_error());
        return 2;
    }
    nx = (size_t)atoi(argv[4]);
    nz = (size_t)atoi(argv[5]);
    fmi2ValueReference vr[2] = {(fmi2ValueReference)atoi(argv[6]),
                                (fmi2ValueReference)atoi(argv[7])};
    double u[2] = {atof(argv[8]), atof(argv[9])}, h = atof(argv[10]);
    long steps = atol(argv[11]);
    if (nx > MAX || nz > MAX) return 2;
    c = ((fmi2InstantiateTYPE *)function("fmi2Instantiate"))(
        "plant", fmi2ModelExchange, argv[2], argv[3], &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "me_host: fmi2Instantiate failed\n");
        return 1;
    }
    double x[MAX], y[MAX], k[4][MAX], z[MAX], z_new[MAX];
    CALL(fmi2SetupExperimentTYPE, fmi2SetupExperiment, c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    CALL(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode, c);
    CALL(fmi2SetRealTYPE, fmi2SetReal, c, vr, 2, u);
    CALL(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode, c);
    fmi2EventInfo info = {fmi2True, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
    while (info.newDiscreteStatesNeeded && !info.terminateSimulation)
        CALL(fmi2NewDiscreteStatesTYPE, fmi2NewDiscreteStates, c, &info);
    CALL(fmi2EnterContinuousTimeModeTYPE, fmi2EnterContinuousTimeMode, c);
    CALL(fmi2GetContinuousStatesTYPE, fmi2GetContinuousStates, c, x, nx);
    CALL(fmi2GetEventIndicatorsTYPE, fmi2GetEventIndicators, c, z, nz);
    long events = 0;
    for (long i = 0; i < steps; i++) {
        double t = i * h;
        /* RK4, in the operations of fmus/plant/model.py's step */
        if (derivatives(t, x, k[0])) return 1;
        for (size_t j = 0; j < nx; j++) y[j] = x[j] + h / 2 * k[0][j];
        if (derivatives(t + h / 2, y, k[1])) return 1;
        for (size_t j = 0; j < nx; j++) y[j] = x[j] + h / 2 * k[1][j];
        if (derivatives(t + h / 2, y, k[2])) return 1;
        for (size_t j = 0; j < nx; j++) y[j] = x[j] + h * k[2][j];
        if (derivatives(t + h, y, k[3])) return 1;
        for (size_t j = 0; j < nx; j++)
            x[j] = x[j] + h / 6 * (k[0][j] + 2 * k[1][j] + 2 * k[2][j] + k[3][j]);
        CALL(fmi2SetTimeTYPE, fmi2SetTime, c, t + h);
        CALL(fmi2SetContinuousStatesTYPE, fmi2SetContinuousStates, c, x, nx);
        CALL(fmi2GetEventIndicatorsTYPE, fmi2GetEventIndicators, c, z_new, nz);
        int due = 0;
        for (size_t j = 0; j < nz; j++) due |= z[j] > 0 && !(z_new[j] > 0);
        if (due) {
            events++;
            if (event(x)) return 1;
            CALL(fmi2GetEventIndicatorsTYPE, fmi2GetEventIndicators, c, z_new, nz);
        }
        for (size_t j = 0; j < nz; j++) z[j] = z_new[j];
        printf("x %.17g", t + h);
        for (size_t j = 0; j < nx; j++) printf(" %.17g", x[j]);
        printf("\n");
    }
    printf("events %ld\n", events);
    CALL(fmi2TerminateTYPE, fmi2Terminate, c);
    ((fmi2FreeInstanceTYPE *)function("fmi2FreeInstance"))(c);
    return 0;
}
