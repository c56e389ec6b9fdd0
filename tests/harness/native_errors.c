/* Bad input to one native FMU from a plain C host: each case's status and the message the
 * FMU logged, one line each on stdout,
 *   case NAME status S message TEXT          (S: the fmi2Status; -1: fmi2Instantiate NULL)
 * then that the failed instance is still usable: reset, initialised, stepped, freed.
 *
 * Usage: native_errors BINARY GUID RESOURCE_URI INPUT_VR|- PARAMETER_VR BAD_VALUE OUTPUT_VR
 * Exit 0 if every call returned what FMI 2.0 says it must (the test reads the lines). */
#include <math.h>
#include <string.h>
#include "harness.h"

static char last[2048];

static void recording_logger(fmi2ComponentEnvironment env, fmi2String instance,
                             fmi2Status status, fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env; (void)instance; (void)status; (void)category;
    va_start(args, message);
    vsnprintf(last, sizeof last, message, args);
    va_end(args);
}

static const fmi2CallbackFunctions recording = {recording_logger, calloc, free, NULL, NULL};

static void report(const char *name, int status)
{
    printf("case %s status %d message %s\n", name, status, last);
    last[0] = '\0';
}

int main(int argc, char **argv)
{
    if (argc != 8) {
        fprintf(stderr, "usage: native_errors BINARY GUID URI INPUT_VR|- PARAMETER_VR "
                "BAD_VALUE OUTPUT_VR\n");
        return 2;
    }
    void *lib = library_open(argv[1]);
    if (!lib) { fprintf(stderr, "native_errors: %s\n", library_error()); return 2; }
    fmi2InstantiateTYPE *instantiate = fmi_function(lib, argv[1], "fmi2Instantiate");
    fmi2FreeInstanceTYPE *free_instance = fmi_function(lib, argv[1], "fmi2FreeInstance");
    fmi2SetupExperimentTYPE *setup = fmi_function(lib, argv[1], "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = fmi_function(lib, argv[1], "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_init = fmi_function(lib, argv[1], "fmi2ExitInitializationMode");
    fmi2ResetTYPE *reset = fmi_function(lib, argv[1], "fmi2Reset");
    fmi2SetRealTYPE *set_real = fmi_function(lib, argv[1], "fmi2SetReal");
    fmi2GetRealTYPE *get_real = fmi_function(lib, argv[1], "fmi2GetReal");
    fmi2DoStepTYPE *do_step = fmi_function(lib, argv[1], "fmi2DoStep");
    const char *guid = argv[2], *uri = argv[3];
    int has_input = strcmp(argv[4], "-") != 0;
    fmi2ValueReference input = has_input ? (fmi2ValueReference)strtoul(argv[4], NULL, 10) : 0;
    fmi2ValueReference parameter = (fmi2ValueReference)strtoul(argv[5], NULL, 10);
    fmi2ValueReference output = (fmi2ValueReference)strtoul(argv[7], NULL, 10);
    double bad = strtod(argv[6], NULL), nan_value = NAN, value = 0.0;
    int ok = 1;

    const char *bad_locations[][2] = {{"http-location", "http://example.org/resources"},
                                      {"remote-host-location", "file://otherhost/resources"},
                                      {"relative-location", "resources"}};
    fmi2Component c = instantiate("bad", fmi2CoSimulation, "{not-this-guid}", uri, &recording,
                                  fmi2False, fmi2False);
    ok &= c == NULL;
    report("wrong-guid", c ? 0 : -1);
    for (int i = 0; i < 3; i++) {
        c = instantiate("bad", fmi2CoSimulation, guid, bad_locations[i][1], &recording,
                        fmi2False, fmi2False);
        ok &= c == NULL;
        report(bad_locations[i][0], c ? 0 : -1);
    }
    c = instantiate("bad", fmi2CoSimulation, guid, uri, &recording, fmi2False, fmi2False);
    if (!c) { report("instantiate", -1); return 1; }

    int status = do_step(c, 0.0, 0.01, fmi2True);
    ok &= status == fmi2Error;
    report("doStep-before-initialisation", status);
    if (has_input) {
        status = set_real(c, &input, 1, &nan_value);
        ok &= status == fmi2Error;
        report("nan-input", status);
    }
    ok &= set_real(c, &parameter, 1, &bad) == fmi2OK;
    ok &= setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK && enter(c) == fmi2OK;
    status = exit_init(c);
    ok &= status == fmi2Error;
    report("parameter-out-of-range", status);

    /* still usable: reset, initialise with the defaults, step, then the later errors */
    ok &= reset(c) == fmi2OK;
    ok &= setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK && enter(c) == fmi2OK;
    status = exit_init(c);
    ok &= status == fmi2OK;
    report("initialised-after-reset", status);
    double good = 1.0;
    status = set_real(c, &parameter, 1, &good);
    ok &= status == fmi2Error;
    report("parameter-fixed", status);
    for (int k = 0; k < 100 && ok; k++) ok &= do_step(c, k * 0.01, 0.01, fmi2True) == fmi2OK;
    ok &= get_real(c, &output, 1, &value) == fmi2OK && isfinite(value);
    report("stepped", ok ? fmi2OK : fmi2Error);
    status = do_step(c, 1.0, 0.0, fmi2True);
    ok &= status == fmi2Error;
    report("zero-step", status);
    free_instance(c);
    printf("freed output %.17g\n", value);
    return ok ? 0 : 1;
}
