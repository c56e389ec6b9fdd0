/* Controller building blocks in C, a line-for-line port of fmus/common/blocks.py (the
 * reference): the same operations in the same order, so that the native controllers give
 * the Python ones' doubles bit for bit (compiled with -ffp-contract=off: a fused
 * multiply-add would round differently from Python). Python's None becomes a flag. */
#ifndef HELI_BLOCKS_H
#define HELI_BLOCKS_H

/* Not exported from the FMU's binary: only the fmi2 functions are (two blocks in one
 * process, loaded RTLD_GLOBAL, must not bind each other's model_step or blocks). */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Python's min(a, b) and max(a, b) for floats: the first argument unless the second is
 * strictly smaller (larger); the same result for NaN and for -0.0 against 0.0. */
double py_min(double a, double b);
double py_max(double a, double b);

/* Robust compensator of the paper, eq. (10), for one channel:
 *   z1' = -g z1 - g^2 e1 + bN u,   z2' = -f z2 + (f + g) e1 + z1,   uRC = f g (z2 - e1) / bN */
typedef struct {
    double b_nom, f, g;
    double z1, z2;
    int started;
} RobustCompensator;

void compensator_init(RobustCompensator *c, double b_nom, double f, double g);
void compensator_start(RobustCompensator *c, double e1);
double compensator_output(const RobustCompensator *c, double e1);
void compensator_advance(RobustCompensator *c, double e1, double u, double h);

/* Rate estimate s / (tau s + 1), backward Euler (docs/model.md §4):
 *   d_k = (tau d_{k-1} + y_k - y_{k-1}) / (tau + h),   d_{-1} = 0, y_{-1} = y_0 */
typedef struct {
    double tau;
    int has_prev;         /* Python: y_prev is not None */
    double y_prev, d_prev;
} FilteredDerivative;

void derivative_init(FilteredDerivative *d, double tau);
double derivative_peek(const FilteredDerivative *d, double y, double h);
double derivative_take(FilteredDerivative *d, double y, double h);

/* Two equal first-order lags 1 / (tau s + 1)^2 with output x2 and rate (x1 - x2) / tau. */
typedef struct {
    double tau, x1, x2;
} SecondOrderLag;

void lag_init(SecondOrderLag *s, double tau, double x0);
double lag_y(const SecondOrderLag *s);
double lag_y_dot(const SecondOrderLag *s);
void lag_advance(SecondOrderLag *s, double u, double h);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
