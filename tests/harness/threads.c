/* Host threading patterns, as real co-simulation engines use them: which thread
 * instantiates, steps and frees an FMU, whether those threads end before or after
 * fmi2FreeInstance, whether the library is unloaded (dlclose) while they still run, and
 * whether the process exits with or without freeing. Engines differ here (libcosim steps
 * on a thread pool and unloads FMUs before its threads end; Ecos ends its worker threads
 * after the run), and an FMU must survive all of them.
 *
 * Usage: threads PATTERN STEPS FMU...      FMU = BINARY,IDENTIFIER,GUID,RESOURCE_URI
 *
 *   pool-before-free    two rounds of two threads step every instance and end, then
 *                       the main thread frees and unloads
 *   pool-after-free     two threads step and stay alive; the main thread frees every
 *                       instance, then the threads end, then the libraries are unloaded
 *   handoff             instantiate on one thread, step on a second, free on a third
 *   unload-live-threads two threads step and stay alive; the first FMU is freed and
 *                       unloaded, the threads step the others, all are freed and unloaded,
 *                       then the threads end; then everything is loaded again and run once
 *   exit-without-free   step on a thread and on the main thread, exit without freeing
 *   exit-after-free     free but do not unload, exit while a thread that stepped still runs
 *   cycles              STEPS cycles of instantiate, initialise, one step, free (libraries
 *                       loaded once), printing "rss CYCLE KB" after cycles 1, 10, 100, ...
 *   reload-cycles       the same with dlopen and dlclose in every cycle
 *
 * Every FMU is instantiated as co-simulation, initialised with its start values and
 * stepped at 10 ms; an FMI 3.0 FMU (its binary has fmi3InstantiateCoSimulation; then
 * GUID is its instantiation token and RESOURCE_URI a resource path) through the fmi3
 * functions. Exit status 0 when every call succeeded, 1 on an FMI error (named on
 * stderr), 2 on bad usage. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "harness.h"

#define MAX_FMUS 16
#define STEP 0.01

typedef struct {
    char binary[1024], identifier[256], guid[256], uri[1024];
    void *lib;
    fmi2Component c;
    double t;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2DoStepTYPE *do_step;
    int fmi3;
    fmi3Instance c3;
    fmi3InstantiateCoSimulationTYPE *instantiate3;
    fmi3FreeInstanceTYPE *free_instance3;
    fmi3EnterInitializationModeTYPE *enter_init3;
    fmi3ExitInitializationModeTYPE *exit_init3;
    fmi3DoStepTYPE *do_step3;
} Fmu;

static Fmu fmus[MAX_FMUS];
static int n_fmus, steps;
static pthread_mutex_t calls = PTHREAD_MUTEX_INITIALIZER;   /* one caller of an instance at a time */

static void fail(const Fmu *f, const char *what)
{
    fprintf(stderr, "%s: %s failed\n", f->identifier, what);
    exit(1);
}

static void *symbol(Fmu *f, const char *name) { return fmi_function(f->lib, f->binary, name); }

static void load(Fmu *f)
{
    f->lib = dlopen(f->binary, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) { fprintf(stderr, "dlopen %s: %s\n", f->binary, dlerror()); exit(1); }
    if ((f->fmi3 = dlsym(f->lib, "fmi3InstantiateCoSimulation") != NULL)) {
        f->instantiate3 = symbol(f, "fmi3InstantiateCoSimulation");
        f->free_instance3 = symbol(f, "fmi3FreeInstance");
        f->enter_init3 = symbol(f, "fmi3EnterInitializationMode");
        f->exit_init3 = symbol(f, "fmi3ExitInitializationMode");
        f->do_step3 = symbol(f, "fmi3DoStep");
        return;
    }
    f->instantiate = symbol(f, "fmi2Instantiate");
    f->free_instance = symbol(f, "fmi2FreeInstance");
    f->setup = symbol(f, "fmi2SetupExperiment");
    f->enter_init = symbol(f, "fmi2EnterInitializationMode");
    f->exit_init = symbol(f, "fmi2ExitInitializationMode");
    f->do_step = symbol(f, "fmi2DoStep");
}

static void unload(Fmu *f)
{
    if (dlclose(f->lib) != 0) { fprintf(stderr, "dlclose %s: %s\n", f->binary, dlerror()); exit(1); }
    f->lib = NULL;
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                    fmi3String message)
{
    fprintf(stderr, "[%s] %s (status %d): %s\n", category ? category : "",
            env ? (const char *)env : "?", (int)status, message);
}

static void instantiate3(Fmu *f)
{
    f->c3 = f->instantiate3(f->identifier, f->guid, f->uri, fmi3False, fmi3False, fmi3False,
                            fmi3False, NULL, 0, f->identifier, logger3, NULL);
    if (!f->c3) fail(f, "fmi3InstantiateCoSimulation");
    f->t = 0.0;
    if (f->enter_init3(f->c3, fmi3False, 0.0, 0.0, fmi3False, 0.0) > fmi3Warning)
        fail(f, "fmi3EnterInitializationMode");
    if (f->exit_init3(f->c3) > fmi3Warning) fail(f, "fmi3ExitInitializationMode");
}

static void instantiate(Fmu *f)
{
    if (f->fmi3) { instantiate3(f); return; }
    f->c = f->instantiate(f->identifier, fmi2CoSimulation, f->guid, f->uri, &callbacks,
                          fmi2False, fmi2False);
    if (!f->c) fail(f, "fmi2Instantiate");
    f->t = 0.0;
    if (f->setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning)
        fail(f, "fmi2SetupExperiment");
    if (f->enter_init(f->c) > fmi2Warning) fail(f, "fmi2EnterInitializationMode");
    if (f->exit_init(f->c) > fmi2Warning) fail(f, "fmi2ExitInitializationMode");
}

static void step(Fmu *f)
{
    for (int k = 0; k < steps; k++) {
        if (f->fmi3) {
            fmi3Boolean event, terminate, early;
            fmi3Float64 reached;
            if (f->do_step3(f->c3, f->t, STEP, fmi3True, &event, &terminate, &early,
                            &reached) > fmi3Warning || terminate)
                fail(f, "fmi3DoStep");
        } else if (f->do_step(f->c, f->t, STEP, fmi2True) > fmi2Warning) {
            fail(f, "fmi2DoStep");
        }
        f->t += STEP;
    }
}

static void free_instance(Fmu *f)
{
    if (f->fmi3) f->free_instance3(f->c3);
    else f->free_instance(f->c);
    f->c = NULL;
    f->c3 = NULL;
}

/* -- work done on threads ----------------------------------------------------------------- */

typedef void (*Action)(Fmu *);
typedef struct { Action action; int first, last; } Job;  /* on fmus[first .. last-1] */

static void run_job(const Job *job)
{
    pthread_mutex_lock(&calls);
    for (int i = job->first; i < job->last; i++) job->action(&fmus[i]);
    pthread_mutex_unlock(&calls);
}

static void *one_job(void *arg)
{
    run_job(arg);
    return NULL;
}

static void on_new_thread(Action action, int first, int last)
{
    pthread_t thread;
    Job job = {action, first, last};
    pthread_create(&thread, NULL, one_job, &job);
    pthread_join(thread, NULL);
}

/* A thread that stays alive between jobs: the main thread hands it work and, at the
 * end, lets it finish. */
typedef struct {
    pthread_t thread;
    pthread_mutex_t m;
    pthread_cond_t cv;
    Job job;
    int pending, quit;
} Worker;

static void *worker_loop(void *arg)
{
    Worker *w = arg;
    pthread_mutex_lock(&w->m);
    for (;;) {
        while (!w->pending && !w->quit) pthread_cond_wait(&w->cv, &w->m);
        if (w->pending) {
            pthread_mutex_unlock(&w->m);
            run_job(&w->job);
            pthread_mutex_lock(&w->m);
            w->pending = 0;
            pthread_cond_broadcast(&w->cv);
        } else {
            break;
        }
    }
    pthread_mutex_unlock(&w->m);
    return NULL;
}

static void worker_start(Worker *w)
{
    memset(w, 0, sizeof *w);
    pthread_mutex_init(&w->m, NULL);
    pthread_cond_init(&w->cv, NULL);
    pthread_create(&w->thread, NULL, worker_loop, w);
}

static void worker_do(Worker *w, Action action, int first, int last)
{
    pthread_mutex_lock(&w->m);
    w->job = (Job){action, first, last};
    w->pending = 1;
    pthread_cond_broadcast(&w->cv);
    while (w->pending) pthread_cond_wait(&w->cv, &w->m);
    pthread_mutex_unlock(&w->m);
}

static void worker_end(Worker *w)
{
    pthread_mutex_lock(&w->m);
    w->quit = 1;
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->m);
    pthread_join(w->thread, NULL);
}

/* -- the patterns --------------------------------------------------------------------------- */

static void all(Action action) { for (int i = 0; i < n_fmus; i++) action(&fmus[i]); }

static long rss_kb(void)
{
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f) {
        if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
        fclose(f);
    }
    return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

/* Instances made and freed over and over: what a notebook, an optimiser or a GUI that
 * reloads does. The memory must not grow with the cycles. */
static void cycles(int n, int reload)
{
    int cycle_steps = steps;
    steps = 1;
    if (!reload) all(load);
    for (int k = 1; k <= n; k++) {
        if (reload) all(load);
        all(instantiate); all(step); all(free_instance);
        if (reload) all(unload);
        if (k == 1 || k == n || (k % 10 == 0 && (k == 10 || k == 100 || k % 1000 == 0)))
            printf("rss %d %ld\n", k, rss_kb());
    }
    if (!reload) all(unload);
    steps = cycle_steps;
}


static int pattern(const char *name)
{
    Worker a, b;
    if (strcmp(name, "pool-before-free") == 0) {
        all(load); all(instantiate);
        for (int round = 0; round < 2; round++) {
            on_new_thread(step, 0, n_fmus);
            on_new_thread(step, 0, n_fmus);
        }
        all(free_instance); all(unload);
    } else if (strcmp(name, "pool-after-free") == 0) {
        all(load); all(instantiate);
        worker_start(&a); worker_start(&b);
        worker_do(&a, step, 0, n_fmus); worker_do(&b, step, 0, n_fmus);
        all(free_instance);
        worker_end(&a); worker_end(&b);
        all(unload);
    } else if (strcmp(name, "handoff") == 0) {
        all(load);
        on_new_thread(instantiate, 0, n_fmus);
        on_new_thread(step, 0, n_fmus);
        on_new_thread(free_instance, 0, n_fmus);
        all(unload);
    } else if (strcmp(name, "unload-live-threads") == 0) {
        all(load); all(instantiate);
        worker_start(&a); worker_start(&b);
        worker_do(&a, step, 0, n_fmus); worker_do(&b, step, 0, n_fmus);
        free_instance(&fmus[0]); unload(&fmus[0]);
        worker_do(&a, step, 1, n_fmus); worker_do(&b, step, 1, n_fmus);
        for (int i = 1; i < n_fmus; i++) { free_instance(&fmus[i]); unload(&fmus[i]); }
        worker_end(&a); worker_end(&b);       /* they end after their libraries are gone */
        all(load);                            /* and everything comes back */
        on_new_thread(instantiate, 0, n_fmus);
        on_new_thread(step, 0, n_fmus);
        all(free_instance); all(unload);
    } else if (strcmp(name, "exit-without-free") == 0) {
        all(load); all(instantiate);
        on_new_thread(step, 0, n_fmus);
        all(step);
    } else if (strcmp(name, "exit-after-free") == 0) {
        all(load); all(instantiate);
        worker_start(&a);
        worker_do(&a, step, 0, n_fmus);
        all(free_instance);                   /* a still runs when the process exits */
    } else if (strcmp(name, "cycles") == 0) {
        cycles(steps, 0);
    } else if (strcmp(name, "reload-cycles") == 0) {
        cycles(steps, 1);
    } else {
        return 0;
    }
    return 1;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: threads PATTERN STEPS BINARY,IDENTIFIER,GUID,URI ...\n");
        return 2;
    }
    steps = atoi(argv[2]);
    for (int i = 3; i < argc && n_fmus < MAX_FMUS; i++) {
        Fmu *f = &fmus[n_fmus++];
        if (sscanf(argv[i], "%1023[^,],%255[^,],%255[^,],%1023s", f->binary, f->identifier,
                   f->guid, f->uri) != 4) {
            fprintf(stderr, "bad FMU argument '%s'\n", argv[i]);
            return 2;
        }
    }
    if (!pattern(argv[1])) {
        fprintf(stderr, "unknown pattern '%s'\n", argv[1]);
        return 2;
    }
    printf("%s: %d FMUs, done\n", argv[1], n_fmus);
    fflush(stdout);
    return 0;
}
