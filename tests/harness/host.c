/* A plain C co-simulation host, as an importing tool would be: it loads FMU binaries with
 * dlopen (LoadLibrary on Windows), and runs a fixed-step loop of FMI 2.0 and FMI 3.0
 * co-simulation FMUs, mixed as the plan file says. No Python in the process, except what an
 * FMU itself brings (or LD_PRELOAD).
 *
 * Plan file, one directive per line:
 *   step H | stop T
 *   fmu NAME BINARY MODEL_IDENTIFIER GUID RESOURCE_URI           (an FMI 2.0 FMU)
 *   fmu3 NAME BINARY MODEL_IDENTIFIER TOKEN RESOURCE_PATH        (an FMI 3.0 FMU)
 *   real NAME VR VALUE | integer NAME VR VALUE | boolean NAME VR 0|1   (start values)
 *   connect SOURCE VR TARGET VR
 *   order NAME FEEDTHROUGH      (propagation order; FEEDTHROUGH 1: re-read after feeding)
 *   record NAME VR LABEL
 * The master semantics are those of heli_cosim.master.master: at t_k read all connected outputs,
 * feed the components in order (re-reading a direct-feedthrough one), record, step all.
 *
 * Usage: host PLAN OUT.csv   -> writes the recorded columns; timing figures on stdout
 * (per FMU: mean doStep and get/set call in microseconds), whether libpython was
 * loaded into the process's global scope by an FMU, and whether any libpython is mapped
 * into the process at all (/proc/self/maps, after the run: 0 for native FMUs only); -1 for
 * what the host cannot tell (on Windows: no global scope, no /proc/self/maps).
 * Exit status 0 on success, 1 on an FMI error (named), 2 on a bad plan. */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifndef _WIN32
#include <dlfcn.h>
#include <time.h>
#endif
#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "harness.h"

#define MAX_FMUS 16
#define MAX_LINKS 256

typedef struct {
    char name[512];
    void *lib;
    fmi2Component c;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2DoStepTYPE *do_step;
    int fmi3;                       /* an FMI 3.0 FMU: the fmi3 functions below */
    fmi3Instance c3;
    fmi3InstantiateCoSimulationTYPE *instantiate3;
    fmi3FreeInstanceTYPE *free_instance3;
    fmi3EnterInitializationModeTYPE *enter_init3;
    fmi3ExitInitializationModeTYPE *exit_init3;
    fmi3TerminateTYPE *terminate3;
    fmi3GetFloat64TYPE *get_float64;
    fmi3SetFloat64TYPE *set_float64;
    fmi3SetInt32TYPE *set_int32;
    fmi3SetBooleanTYPE *set_boolean3;
    fmi3DoStepTYPE *do_step3;
    int feedthrough;
    double step_seconds, io_seconds;
    long steps, io_calls;
} Fmu;

typedef struct { int src; fmi2ValueReference src_vr; int dst; fmi2ValueReference dst_vr; } Link;
typedef struct { int fmu; fmi2ValueReference vr; char label[512]; } Column;

static Fmu fmus[MAX_FMUS];
static int n_fmus, order[MAX_FMUS], n_order;
static Link links[MAX_LINKS];
static int n_links;
static Column columns[MAX_LINKS];
static int n_columns;

/* 1 if a libpython of any version is mapped into this process (Linux), else 0. */
static int libpython_mapped(void)
{
    char line[4096];
    int found = 0;
    FILE *maps = fopen("/proc/self/maps", "r");
    if (!maps) return -1;
    while (!found && fgets(line, sizeof line, maps)) found = strstr(line, "libpython") != NULL;
    fclose(maps);
    return found;
}

/* 1 if an FMU brought libpython into the process's global scope, else 0; -1 on Windows,
 * which has no global scope. */
static int libpython_loaded(void)
{
#ifdef _WIN32
    return -1;
#else
    return dlsym(RTLD_DEFAULT, "Py_IsInitialized") != NULL;
#endif
}

static double now(void)
{
#ifdef _WIN32
    LARGE_INTEGER count, frequency;
    QueryPerformanceCounter(&count);
    QueryPerformanceFrequency(&frequency);
    return (double)count.QuadPart / (double)frequency.QuadPart;
#else
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
#endif
}

static int find(const char *name)
{
    for (int i = 0; i < n_fmus; i++)
        if (strcmp(fmus[i].name, name) == 0) return i;
    fprintf(stderr, "host: plan names an unknown FMU '%s'\n", name);
    exit(2);
}

static void *symbol(Fmu *f, const char *name) { return fmi_function(f->lib, f->name, name); }

static int check(Fmu *f, int status, const char *call, double t)
{
    if (status <= fmi2Warning) return 0;
    fprintf(stderr, "host: %s: %s failed with status %d at t = %g s\n", f->name, call,
            (int)status, t);
    return 1;
}

static void load(const char *name, const char *binary, const char *id, const char *guid,
                 const char *uri)
{
    Fmu *f = &fmus[n_fmus++];
    (void)id;
    snprintf(f->name, sizeof f->name, "%s", name);
    f->lib = library_open(binary);
    if (!f->lib) {
        fprintf(stderr, "host: %s: cannot load %s: %s\n", name, binary, library_error());
        exit(1);
    }
    f->instantiate = symbol(f, "fmi2Instantiate");
    f->free_instance = symbol(f, "fmi2FreeInstance");
    f->setup = symbol(f, "fmi2SetupExperiment");
    f->enter_init = symbol(f, "fmi2EnterInitializationMode");
    f->exit_init = symbol(f, "fmi2ExitInitializationMode");
    f->terminate = symbol(f, "fmi2Terminate");
    f->get_real = symbol(f, "fmi2GetReal");
    f->set_real = symbol(f, "fmi2SetReal");
    f->set_integer = symbol(f, "fmi2SetInteger");
    f->set_boolean = symbol(f, "fmi2SetBoolean");
    f->do_step = symbol(f, "fmi2DoStep");
    f->c = f->instantiate(name, fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2False);
    if (!f->c) {
        fprintf(stderr, "host: %s: fmi2Instantiate failed\n", name);
        exit(1);
    }
}

/* FMI 3.0's logger: the same lines as the FMI 2.0 one (harness.h). */
static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message)
{
    fprintf(stderr, "[%s] %s (status %d): %s\n", category ? category : "",
            env ? (const char *)env : "?", (int)status, message);
}

static void load3(const char *name, const char *binary, const char *token, const char *path)
{
    Fmu *f = &fmus[n_fmus++];
    snprintf(f->name, sizeof f->name, "%s", name);
    f->fmi3 = 1;
    f->lib = library_open(binary);
    if (!f->lib) {
        fprintf(stderr, "host: %s: cannot load %s: %s\n", name, binary, library_error());
        exit(1);
    }
    f->instantiate3 = symbol(f, "fmi3InstantiateCoSimulation");
    f->free_instance3 = symbol(f, "fmi3FreeInstance");
    f->enter_init3 = symbol(f, "fmi3EnterInitializationMode");
    f->exit_init3 = symbol(f, "fmi3ExitInitializationMode");
    f->terminate3 = symbol(f, "fmi3Terminate");
    f->get_float64 = symbol(f, "fmi3GetFloat64");
    f->set_float64 = symbol(f, "fmi3SetFloat64");
    f->set_int32 = symbol(f, "fmi3SetInt32");
    f->set_boolean3 = symbol(f, "fmi3SetBoolean");
    f->do_step3 = symbol(f, "fmi3DoStep");
    f->c3 = f->instantiate3(name, token, path, fmi3False, fmi3False, fmi3False, fmi3False,
                            NULL, 0, f->name, logger3, NULL);
    if (!f->c3) {
        fprintf(stderr, "host: %s: fmi3InstantiateCoSimulation failed\n", name);
        exit(1);
    }
}

/* -- one call of either standard (their status codes are the same numbers) ---------------- */

static int set_real(Fmu *f, unsigned vr, double v)
{
    return f->fmi3 ? (int)f->set_float64(f->c3, &vr, 1, &v, 1) : (int)f->set_real(f->c, &vr, 1, &v);
}

static int get_real(Fmu *f, unsigned vr, double *v)
{
    return f->fmi3 ? (int)f->get_float64(f->c3, &vr, 1, v, 1) : (int)f->get_real(f->c, &vr, 1, v);
}

static int set_integer(Fmu *f, unsigned vr, int v)
{
    return f->fmi3 ? (int)f->set_int32(f->c3, &vr, 1, &v, 1) : (int)f->set_integer(f->c, &vr, 1, &v);
}

static int set_boolean(Fmu *f, unsigned vr, int v)
{
    fmi3Boolean b = v != 0;
    return f->fmi3 ? (int)f->set_boolean3(f->c3, &vr, 1, &b, 1)
                   : (int)f->set_boolean(f->c, &vr, 1, &v);
}

static int enter_initialization(Fmu *f, double stop)
{
    if (f->fmi3) return (int)f->enter_init3(f->c3, fmi3False, 0, 0, fmi3True, stop);
    int status = (int)f->setup(f->c, fmi2False, 0, 0, fmi2True, stop);
    return status > fmi2Warning ? status : (int)f->enter_init(f->c);
}

static int exit_initialization(Fmu *f)
{
    return f->fmi3 ? (int)f->exit_init3(f->c3) : (int)f->exit_init(f->c);
}

static int do_step(Fmu *f, double t, double h)
{
    if (!f->fmi3) return (int)f->do_step(f->c, t, h, fmi2True);
    fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
    fmi3Float64 reached = t;
    int status = (int)f->do_step3(f->c3, t, h, fmi3True, &event, &terminate, &early, &reached);
    return status <= fmi2Warning && terminate ? fmi2Discard : status;
}

static void end(Fmu *f, int terminate)
{
    if (f->fmi3) {
        if (terminate) f->terminate3(f->c3);
        f->free_instance3(f->c3);
    } else {
        if (terminate) f->terminate(f->c);
        f->free_instance(f->c);
    }
}

static void close_all(int terminate)
{
    if (getenv("HOST_EXIT_WITHOUT_FREEING")) return;   /* as a careless tool would */
    for (int i = 0; i < n_fmus; i++) end(&fmus[i], terminate);
}

static double get(Fmu *f, fmi2ValueReference vr, double t, int *failed)
{
    double v = 0, a = now();
    *failed |= check(f, get_real(f, vr, &v), "get Real", t);
    f->io_seconds += now() - a;
    f->io_calls++;
    return v;
}

int main(int argc, char **argv)
{
    char line[2048], a[512], b[512], c[512], d[512], e[512];
    double h = 0.01, stop = 1.0;
    int failed = 0;
    if (argc != 3) {
        fprintf(stderr, "usage: host PLAN OUT.csv\n");
        return 2;
    }
    FILE *plan = fopen(argv[1], "r");
    if (!plan) { perror(argv[1]); return 2; }
    double t0 = now();
    while (fgets(line, sizeof line, plan)) {
        if (sscanf(line, "step %lf", &h) == 1 || sscanf(line, "stop %lf", &stop) == 1) continue;
        if (sscanf(line, "fmu3 %511s %511s %511s %511s %511s", a, b, c, d, e) == 5) {
            load3(a, b, d, e);         /* (first: "fmu %s" would read "fmu3" as "fmu" "3") */
        } else if (sscanf(line, "fmu %511s %511s %511s %511s %511s", a, b, c, d, e) == 5) {
            load(a, b, c, d, e);
        } else if (sscanf(line, "real %511s %511s %511s", a, b, c) == 3) {
            Fmu *f = &fmus[find(a)];
            fmi2ValueReference vr = strtoul(b, NULL, 10);
            double v = strtod(c, NULL);
            failed |= check(f, set_real(f, vr, v), "set Real (start)", 0);
        } else if (sscanf(line, "integer %511s %511s %511s", a, b, c) == 3) {
            Fmu *f = &fmus[find(a)];
            fmi2ValueReference vr = strtoul(b, NULL, 10);
            failed |= check(f, set_integer(f, vr, atoi(c)), "set Integer (start)", 0);
        } else if (sscanf(line, "boolean %511s %511s %511s", a, b, c) == 3) {
            Fmu *f = &fmus[find(a)];
            fmi2ValueReference vr = strtoul(b, NULL, 10);
            failed |= check(f, set_boolean(f, vr, atoi(c)), "set Boolean (start)", 0);
        } else if (sscanf(line, "connect %511s %511s %511s %511s", a, b, c, d) == 4) {
            links[n_links++] = (Link){find(a), strtoul(b, NULL, 10), find(c), strtoul(d, NULL, 10)};
        } else if (sscanf(line, "order %511s %511s", a, b) == 2) {
            int i = find(a);
            fmus[i].feedthrough = atoi(b);
            order[n_order++] = i;
        } else if (sscanf(line, "record %511s %511s %511s", a, b, c) == 3) {
            Column *col = &columns[n_columns++];
            col->fmu = find(a);
            col->vr = strtoul(b, NULL, 10);
            snprintf(col->label, sizeof col->label, "%s", c);
        } else if (line[0] != '#' && line[0] != '\n') {
            fprintf(stderr, "host: %s: cannot read plan line: %s", argv[1], line);
            return 2;
        }
    }
    fclose(plan);
    if (failed || n_order != n_fmus) {
        if (!failed) fprintf(stderr, "host: the plan orders %d of %d FMUs\n", n_order, n_fmus);
        close_all(0);
        return failed ? 1 : 2;
    }
    for (int i = 0; i < n_fmus && !failed; i++) {
        Fmu *f = &fmus[i];
        failed |= check(f, enter_initialization(f, stop), "enter initialisation mode", 0);
    }
    for (int i = 0; i < n_fmus && !failed; i++)
        failed |= check(&fmus[i], exit_initialization(&fmus[i]), "exit initialisation mode", 0);
    double t_setup = now() - t0;

    FILE *out = fopen(argv[2], "w");
    if (!out) { perror(argv[2]); close_all(1); return 2; }
    fprintf(out, "time");
    for (int i = 0; i < n_columns; i++) fprintf(out, ",%s", columns[i].label);
    fputc('\n', out);

    long n = (long)(stop / h + 0.5), k;
    double t = 0, t_loop = now();
    for (k = 0; !failed; k++) {
        t = k * h;
        for (int o = 0; o < n_order && !failed; o++) {     /* propagate in order */
            int target = order[o];
            for (int l = 0; l < n_links; l++) {
                if (links[l].dst != target) continue;
                Fmu *src = &fmus[links[l].src], *dst = &fmus[target];
                double v = get(src, links[l].src_vr, t, &failed), s = now();
                failed |= check(dst, set_real(dst, links[l].dst_vr, v), "set Real", t);
                dst->io_seconds += now() - s;
                dst->io_calls++;
            }
        }
        if (failed) break;
        fprintf(out, "%.17g", t);
        for (int i = 0; i < n_columns; i++)
            fprintf(out, ",%.17g", get(&fmus[columns[i].fmu], columns[i].vr, t, &failed));
        fputc('\n', out);
        if (k == n) break;
        for (int i = 0; i < n_fmus && !failed; i++) {
            Fmu *f = &fmus[i];
            double s = now();
            failed |= check(f, do_step(f, t, h), "doStep", t);
            f->step_seconds += now() - s;
            f->steps++;
        }
    }
    double t_total = now() - t_loop;
    fclose(out);
    close_all(1);
    printf("setup_s %.6f\nloop_s %.6f\nsteps %ld\n", t_setup, t_total, k);
    /* whether an FMU brought libpython into the process's global scope */
    printf("libpython_loaded_by_fmu %d\n", libpython_loaded());
    printf("libpython_mapped %d\n", libpython_mapped());
    for (int i = 0; i < n_fmus; i++)
        printf("fmu %s doStep_us %.3f getset_us %.3f\n", fmus[i].name,
               fmus[i].steps ? 1e6 * fmus[i].step_seconds / fmus[i].steps : 0.0,
               fmus[i].io_calls ? 1e6 * fmus[i].io_seconds / fmus[i].io_calls : 0.0);
    if (failed) {
        fprintf(stderr, "host: stopped at t = %g s\n", t);
        return 1;
    }
    return 0;
}
