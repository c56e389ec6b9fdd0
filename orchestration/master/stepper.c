/* The master's hot path in C: the communication points of heli_cosim.master.Master, for
 * a system of Real connections without algebraic loops, stepped between two recorded
 * chunks without returning to Python.
 *
 * It does exactly what Master._propagate and Master.run do, in the same order, with the
 * same FMI calls and the same doubles (t = start + k h), so its results equal the Python
 * loop's bit for bit (tested); the Python loop stays the reference, and serves systems
 * with algebraic loops or values of other types. Called through ctypes, which releases
 * the GIL: the FMUs' own Python takes it as any host's call would.
 *
 * FMI 2.0 and FMI 3.0 components alike: a component's `fmi3` flag selects the FMI 3.0
 * signatures (fmi3GetFloat64/fmi3SetFloat64 take nValues too, fmi3DoStep returns
 * eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime); a
 * terminateSimulation ends the chunk as CALL_END with the FMU's lastSuccessfulTime, and
 * the master ends the run as the Python loop does (as it does for an FMI 2.0 Discard
 * that fmi2Terminated says is the FMU's end).
 *
 * The last step, from t_(n-1), ends on the stop time the FMUs were told: where
 * t_(n-1) + h is not the stop time it is `last_h` (the master's last_step), and the last
 * point's time is the stop time.
 *
 * Recorded variables that are not outputs (--record: inputs, locals, parameters, scalar
 * Reals) are read by one more batched get per component at each recorded point, after the
 * point's inputs are set, as the Python loop reads them; each column of a row is a
 * pointer into the outputs or those values, in the order the master gives.
 *
 * Paced (a Pace given: --real-time) each point waits for its due time here, with an
 * absolute-deadline sleep on the monotonic clock, so no Python runs between two periods;
 * how late each point was released and how long its work took (and which doStep took
 * longest) go into the Pace's arrays, which the figures come from, with what came before
 * each release (when the loop reached the wait, when its sleep returned, the longest gap
 * in its spin): pacing.py tells from them the late periods that are the run's own from
 * the machine's.
 *
 * Compiled once per source version into the cache with the system C compiler; no FMI or
 * Python headers are needed. */
#define _POSIX_C_SOURCE 200112L
#include <errno.h>
#include <stdbool.h>
#include <stddef.h>
#include <time.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

typedef unsigned int ValueReference;      /* fmi2ValueReference, fmi3ValueReference */
typedef int (*GetReal2)(void *, const ValueReference *, size_t, double *);
typedef int (*SetReal2)(void *, const ValueReference *, size_t, const double *);
typedef int (*DoStep2)(void *, double, double, int);
typedef int (*GetReal3)(void *, const ValueReference *, size_t, double *, size_t);
typedef int (*SetReal3)(void *, const ValueReference *, size_t, const double *, size_t);
typedef int (*DoStep3)(void *, double, double, bool, bool *, bool *, bool *, double *);

typedef struct {
    void *instance;
    void *get_real;                        /* fmi2GetReal or fmi3GetFloat64 */
    void *set_real;                        /* fmi2SetReal or fmi3SetFloat64 */
    void *do_step;                         /* fmi2DoStep or fmi3DoStep */
    int fmi3;                              /* the FMI 3.0 signatures */
    int feedthrough;                       /* re-read after its inputs are set */
    int n_outputs;
    const ValueReference *output_vr;
    double *outputs;                       /* this component's current output values */
    int n_inputs;
    const ValueReference *input_vr;
    const double **input_source;           /* per input: the output value that feeds it */
    double *inputs;                        /* scratch for the setter */
    int n_extras;                          /* recorded variables that are not outputs */
    const ValueReference *extra_vr;        /* (--record: inputs, locals, parameters) */
    double *extras;                        /* their values, read at a recorded point */
    int n_record;                          /* this component's columns of a row */
    const double **record;                 /* per column: its value, in outputs or extras */
} Component;

typedef struct {                           /* where the chunk stopped, and why */
    long k;                                /* the communication point reached */
    long rows;                             /* rows written into the chunk */
    int done;                              /* the last point (n) was reached */
    int component, call, status;           /* a failed call: index, CALL_*, FMI status */
    double seconds[3];                     /* doStep, get/set, recording */
    double last_time;                      /* CALL_END: the FMU's lastSuccessfulTime */
} Outcome;

enum { CALL_NONE, CALL_GET, CALL_SET, CALL_STEP, CALL_END };

/* Where the loop is, for a watcher in another process (a campaign's runner, whose FMU may
 * kill it): the point, the component being called and the call, stored before each call. */
typedef struct {
    long k;
    int component, call;
} Watch;

/* A paced run's clock and records; every array has a slot per point k (0 .. n). */
typedef struct {
    double period_ns;                      /* wall time between two points: h / factor */
    long long origin_ns;                   /* when point 0 was released; < 0: not yet */
    double miss_limit;                     /* a point later than this (s) ends the run; 0: never */
    double *lateness;                      /* s: release - due (point 0: 0) */
    double *compute;                       /* s: release to the end of the point's calls */
    int *slowest;                          /* the component whose doStep took longest */
    double *slowest_s;                     /* and how long it took */
    long missed;                           /* the point that missed miss_limit, or -1 */
    double spin_ns;                        /* the last part of each wait spun, not slept */
    double *stall;                         /* s: the longest gap between two clock reads of
                                            * the spin (the CPU taken from the loop) */
    double *arrive;                        /* s: when the loop came to the wait, against the
                                            * due time (> 0: late before it waited) */
    double *woke;                          /* s: when its sleep returned, against the due
                                            * time (> 0: the kernel woke it late) */
    long until;                            /* the chunk ends before waiting for this point
                                            * (its wall time is up); < 0: at its rows */
} Pace;

#define MARK(i, which) do { if (watch) { watch->k = k; watch->component = (i); \
                                          watch->call = (which); } } while (0)

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static long long now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

/* Sleep until the monotonic clock reads due_ns: an absolute deadline, so neither a late
 * wake-up nor an interruption shifts the points that follow. */
static void sleep_until(long long due_ns)
{
#if defined(__linux__) && defined(TIMER_ABSTIME)
    struct timespec ts = {(time_t)(due_ns / 1000000000LL), (long)(due_ns % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {}
#else
    for (long long left; (left = due_ns - now_ns()) > 0;) {   /* relative, re-aimed */
        struct timespec ts = {(time_t)(left / 1000000000LL), (long)(left % 1000000000LL)};
        nanosleep(&ts, NULL);
    }
#endif
}

/* 1: the stepper paces with clock_nanosleep(TIMER_ABSTIME); 2: with a re-aimed
 * relative nanosleep (no absolute sleep on this system). */
int stepper_pacing(void)
{
#if defined(__linux__) && defined(TIMER_ABSTIME)
    return 1;
#else
    return 2;
#endif
}

/* Wait for point k; 1 if it came later than the Pace's miss limit, 2 (not waited for)
 * if the chunk's wall time is up before it: a chunk is as long in time whatever the rows
 * (--record-every), so the hand-overs to Python are as frequent and as small. */
static int pace_point(Pace *pace, long k)
{
    if (pace->until >= 0 && k >= pace->until && pace->origin_ns >= 0) return 2;
    if (pace->origin_ns < 0) {
#ifdef __linux__
        prctl(PR_SET_TIMERSLACK, 1UL);     /* wake within 1 ns of a due time, not 50 us */
#endif
        pace->origin_ns = now_ns() - (long long)(k * pace->period_ns);
    }
    long long due = pace->origin_ns + (long long)(k * pace->period_ns + 0.5);
    pace->arrive[k] = 1e-9 * (double)(now_ns() - due);   /* > 0: its own work ran past */
    if (pace->spin_ns > 0) {               /* wake early, then spin to the deadline: a */
        sleep_until(due - (long long)pace->spin_ns);   /* late wake-up is absorbed */
        long long last = now_ns(), t, gap = 0; /* a spinning thread reads its clock every */
        pace->woke[k] = 1e-9 * (double)(last - due);
        while ((t = now_ns()) < due) {         /* ~30 ns: a longer gap is a time the CPU */
            if (t - last > gap) gap = t - last; /* was not the loop's (an interrupt, */
            last = t;                           /* another task, the hypervisor) */
        }
        if (t - last > gap) gap = t - last;
        pace->stall[k] = 1e-9 * (double)gap;
    } else {
        sleep_until(due);
        pace->woke[k] = 1e-9 * (double)(now_ns() - due);
    }
    double late = 1e-9 * (double)(now_ns() - due);
    pace->lateness[k] = late;
    if (pace->miss_limit > 0 && late > pace->miss_limit) { pace->missed = k; return 1; }
    return 0;
}

/* What this machine gives a thread (isolated by the caller as the loop would be), as
 * cyclictest and hwlatdetect tell it: for `seconds`, periods of `period` s, each a sleep
 * to its absolute start (how late it woke: wake_s[k], one per period) and then `window`
 * s of spinning on the monotonic clock, where each gap between two reads longer than
 * `threshold` s is a time the CPU was not the thread's (up to max_gaps kept: its length
 * and when it began, s after the start). Returns the number of such gaps. The window is
 * shorter than the period: a SCHED_FIFO thread that never sleeps is throttled by the
 * kernel (sched_rt_runtime_us: 50 ms of every second by default), which is not what a
 * loop meets. */
long stepper_probe(double seconds, double period, double window, double threshold,
                   double *wake_s, double *gap_s, double *at_s, long max_gaps)
{
#ifdef __linux__
    prctl(PR_SET_TIMERSLACK, 1UL);
#endif
    long long start = now_ns(), limit = (long long)(threshold * 1e9);
    long n = (long)(seconds / period + 0.5), count = 0;
    for (long k = 1; k <= n; k++) {
        long long due = start + (long long)(k * period * 1e9 + 0.5);
        long long end = due + (long long)(window * 1e9);
        sleep_until(due);
        long long t = now_ns(), last = t;
        wake_s[k - 1] = 1e-9 * (double)(t - due);
        while ((t = now_ns()) < end) {
            if (t - last > limit) {
                if (count < max_gaps) {
                    gap_s[count] = 1e-9 * (double)(t - last);
                    at_s[count] = 1e-9 * (double)(last - start);
                }
                count++;
            }
            last = t;
        }
    }
    return count;
}

#define FAIL(i, which, s) do { out->component = (i); out->call = (which); out->status = (s); \
                               return 1; } while (0)

static int read_outputs(Component *c, int i, Outcome *out)
{
    if (c->n_outputs == 0) return 0;
    size_t n = (size_t)c->n_outputs;
    int s = c->fmi3 ? ((GetReal3)c->get_real)(c->instance, c->output_vr, n, c->outputs, n)
                    : ((GetReal2)c->get_real)(c->instance, c->output_vr, n, c->outputs);
    if (s > 1) FAIL(i, CALL_GET, s);
    return 0;
}

/* The recorded variables that are not outputs, at a recorded point (after the inputs are
 * set, as Master._picked reads them): one more batched get, at recorded points only. */
static int read_extras(Component *c, int i, Outcome *out)
{
    size_t n = (size_t)c->n_extras;
    int s = c->fmi3 ? ((GetReal3)c->get_real)(c->instance, c->extra_vr, n, c->extras, n)
                    : ((GetReal2)c->get_real)(c->instance, c->extra_vr, n, c->extras);
    if (s > 1) FAIL(i, CALL_GET, s);
    return 0;
}

static int write_inputs(Component *c)
{
    size_t n = (size_t)c->n_inputs;
    return c->fmi3 ? ((SetReal3)c->set_real)(c->instance, c->input_vr, n, c->inputs, n)
                   : ((SetReal2)c->set_real)(c->instance, c->input_vr, n, c->inputs);
}

/* doStep from t; *end is set if the FMU asked to end the simulation (FMI 3.0), *last to
 * its lastSuccessfulTime. */
static int do_step(Component *c, double t, double h, bool *end, double *last)
{
    if (!c->fmi3) return ((DoStep2)c->do_step)(c->instance, t, h, 1);
    bool event = false, early = false;
    *last = t;
    return ((DoStep3)c->do_step)(c->instance, t, h, true, &event, end, &early, last);
}

/* Points k .. k_end (inclusive) of n: propagate, record every record_every-th point and
 * the last, step all but after the last (that from point n - 1 by last_h, to `stop`).
 * Returns 0, or 1 with the failure in *out; stops early, returning 0, when max_rows rows
 * are written. */
int stepper_run(Component *comps, int n_comps, const int *order, double start, double h,
                long k, long n, long record_every, double *rows, long max_rows, Outcome *out,
                Watch *watch, Pace *pace, double stop, double last_h)
{
    int row_length = 1;
    for (int i = 0; i < n_comps; i++) row_length += comps[i].n_record;
    out->rows = 0;
    out->done = 0;
    out->component = -1;
    out->call = CALL_NONE;
    for (;; k++) {
        out->k = k;
        double t = k == n && n > 0 ? stop : start + k * h;
        double step = k == n - 1 ? last_h : h;
        if (pace && pace_point(pace, k)) return 0;
        double a = now();
        for (int i = 0; i < n_comps; i++) {
            MARK(i, CALL_GET);
            if (read_outputs(&comps[i], i, out)) return 1;
        }
        for (int j = 0; j < n_comps; j++) {
            int i = order[j];
            Component *c = &comps[i];
            if (c->n_inputs) {
                for (int m = 0; m < c->n_inputs; m++) c->inputs[m] = *c->input_source[m];
                MARK(i, CALL_SET);
                int s = write_inputs(c);
                if (s > 1) FAIL(i, CALL_SET, s);
            }
            MARK(i, CALL_GET);
            if (c->feedthrough && read_outputs(c, i, out)) return 1;
        }
        double b = now();
        out->seconds[1] += b - a;
        if (k % record_every == 0 || k == n) {
            for (int i = 0; i < n_comps; i++) {
                if (!comps[i].n_extras) continue;
                MARK(i, CALL_GET);
                if (read_extras(&comps[i], i, out)) { out->seconds[2] += now() - b; return 1; }
            }
            double *row = rows + out->rows * row_length;
            *row++ = t;
            for (int i = 0; i < n_comps; i++)
                for (int m = 0; m < comps[i].n_record; m++) *row++ = *comps[i].record[m];
            out->rows++;
        }
        double c0 = now();
        out->seconds[2] += c0 - b;
        if (k == n) {
            if (pace) pace->compute[k] = now() - a;
            out->done = 1;
            return 0;
        }
        double longest = -1.0, s0 = c0;
        for (int i = 0; i < n_comps; i++) {
            bool end = false;
            double last = t;
            MARK(i, CALL_STEP);
            int s = do_step(&comps[i], t, step, &end, &last);
            if (pace) {                    /* which doStep took longest: two clock reads */
                double s1 = now();
                if (s1 - s0 > longest) { longest = s1 - s0; pace->slowest[k] = i; }
                s0 = s1;
            }
            if (s > 1 && !(s == 2 && end)) {  /* (a Discard with terminateSimulation:
                                                * the FMU's end, as OK with it) */
                out->seconds[0] += now() - c0;
                FAIL(i, CALL_STEP, s);
            }
            if (end) {
                out->seconds[0] += now() - c0;
                out->last_time = last;
                FAIL(i, CALL_END, s);
            }
        }
        double d = now();
        out->seconds[0] += d - c0;
        if (pace) { pace->compute[k] = d - a; pace->slowest_s[k] = longest; }
        if (out->rows == max_rows) { out->k = k + 1; return 0; }
    }
}

