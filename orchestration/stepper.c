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
 * Compiled once per source version into the cache with the system C compiler; no FMI or
 * Python headers are needed. */
#define _POSIX_C_SOURCE 199309L
#include <stddef.h>
#include <time.h>

typedef unsigned int fmi2ValueReference;
typedef int (*GetReal)(void *, const fmi2ValueReference *, size_t, double *);
typedef int (*SetReal)(void *, const fmi2ValueReference *, size_t, const double *);
typedef int (*DoStep)(void *, double, double, int);

typedef struct {
    void *instance;
    GetReal get_real;
    SetReal set_real;
    DoStep do_step;
    int feedthrough;                       /* re-read after its inputs are set */
    int n_outputs;
    const fmi2ValueReference *output_vr;
    double *outputs;                       /* this component's current output values */
    int n_inputs;
    const fmi2ValueReference *input_vr;
    const double **input_source;           /* per input: the output value that feeds it */
    double *inputs;                        /* scratch for fmi2SetReal */
} Component;

typedef struct {                           /* where the chunk stopped, and why */
    long k;                                /* the communication point reached */
    long rows;                             /* rows written into the chunk */
    int done;                              /* the last point (n) was reached */
    int component, call, status;           /* a failed call: index, CALL_*, FMI status */
    double seconds[3];                     /* doStep, get/set, recording */
} Outcome;

enum { CALL_NONE, CALL_GET, CALL_SET, CALL_STEP };

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define FAIL(i, which, s) do { out->component = (i); out->call = (which); out->status = (s); \
                               return 1; } while (0)

static int read_outputs(Component *c, int i, Outcome *out)
{
    if (c->n_outputs == 0) return 0;
    int s = c->get_real(c->instance, c->output_vr, (size_t)c->n_outputs, c->outputs);
    if (s > 1) FAIL(i, CALL_GET, s);
    return 0;
}

/* Points k .. k_end (inclusive) of n: propagate, record every record_every-th point and
 * the last, step all but after the last. Returns 0, or 1 with the failure in *out;
 * stops early, returning 0, when max_rows rows are written. */
int stepper_run(Component *comps, int n_comps, const int *order, double start, double h,
                long k, long n, long record_every, double *rows, long max_rows, Outcome *out)
{
    int row_length = 1;
    for (int i = 0; i < n_comps; i++) row_length += comps[i].n_outputs;
    out->rows = 0;
    out->done = 0;
    out->component = -1;
    out->call = CALL_NONE;
    for (;; k++) {
        out->k = k;
        double t = start + k * h;
        double a = now();
        for (int i = 0; i < n_comps; i++)
            if (read_outputs(&comps[i], i, out)) return 1;
        for (int j = 0; j < n_comps; j++) {
            int i = order[j];
            Component *c = &comps[i];
            if (c->n_inputs) {
                for (int m = 0; m < c->n_inputs; m++) c->inputs[m] = *c->input_source[m];
                int s = c->set_real(c->instance, c->input_vr, (size_t)c->n_inputs, c->inputs);
                if (s > 1) FAIL(i, CALL_SET, s);
            }
            if (c->feedthrough && read_outputs(c, i, out)) return 1;
        }
        double b = now();
        out->seconds[1] += b - a;
        if (k % record_every == 0 || k == n) {
            double *row = rows + out->rows * row_length;
            *row++ = t;
            for (int i = 0; i < n_comps; i++)
                for (int m = 0; m < comps[i].n_outputs; m++) *row++ = comps[i].outputs[m];
            out->rows++;
        }
        double c0 = now();
        out->seconds[2] += c0 - b;
        if (k == n) { out->done = 1; return 0; }
        for (int i = 0; i < n_comps; i++) {
            int s = comps[i].do_step(comps[i].instance, t, h, 1);
            if (s > 1) { out->seconds[0] += now() - c0; FAIL(i, CALL_STEP, s); }
        }
        out->seconds[0] += now() - c0;
        if (out->rows == max_rows) { out->k = k + 1; return 0; }
    }
}

