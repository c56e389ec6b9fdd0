/* Controller building blocks: fmus/common/blocks.py in C, function for function and line
 * for line (see blocks.h). Every continuous block advances over a communication step with
 * its inputs held by its exact discretisation (docs/model.md §4). */
#include <math.h>
#include "blocks.h"

double py_min(double a, double b) { return b < a ? b : a; }
double py_max(double a, double b) { return b > a ? b : a; }

/* (1 - exp(-a h)) / a, the integral of exp(-a s) over [0, h]; equals h for a = 0. */
static double phi1(double a, double h)
{
    if (a == 0.0) return h;
    return -expm1(-a * h) / a;
}

/* -- RobustCompensator, eq. (10) ---------------------------------------------------------- */

void compensator_init(RobustCompensator *c, double b_nom, double f, double g)
{
    c->b_nom = b_nom;
    c->f = f;
    c->g = g;
    c->z1 = 0.0;
    c->z2 = 0.0;
    c->started = 0;
}

/* Initial state z1 = -g e1, z2 = e1, so that uRC(0) = 0 (docs/model.md §4). */
void compensator_start(RobustCompensator *c, double e1)
{
    c->z1 = -c->g * e1;
    c->z2 = e1;
    c->started = 1;
}

/* uRC for tracking error e1 at the current sample (eq. 10, third line). */
double compensator_output(const RobustCompensator *c, double e1)
{
    double z2 = c->started ? c->z2 : e1;
    return c->f * c->g * (z2 - e1) / c->b_nom;
}

/* Advance z1, z2 exactly over h with e1 and u held: z1 relaxes to z1s = c1 / g, z2 is
 * driven by z1's exponential (valid for f = g too, through phi1's limit). */
void compensator_advance(RobustCompensator *c, double e1, double u, double h)
{
    if (!c->started) compensator_start(c, e1);
    double f = c->f, g = c->g;
    double c1 = -g * g * e1 + c->b_nom * u;
    double c2 = (f + g) * e1;
    double z1s = c1 / g;
    double dz1 = c->z1 - z1s;
    double ef = exp(-f * h);
    c->z1 = z1s + dz1 * exp(-g * h);
    c->z2 = c->z2 * ef + (c2 + z1s) * phi1(f, h) + dz1 * ef * phi1(g - f, h);
}

/* -- FilteredDerivative ------------------------------------------------------------------- */

void derivative_init(FilteredDerivative *d, double tau)
{
    d->tau = tau;
    d->has_prev = 0;
    d->y_prev = 0.0;
    d->d_prev = 0.0;
}

/* The estimate for sample y, h after the previous one, without taking it. */
double derivative_peek(const FilteredDerivative *d, double y, double h)
{
    if (!d->has_prev) return 0.0;
    return (d->tau * d->d_prev + y - d->y_prev) / (d->tau + h);
}

/* Take sample y (h after the previous one) and return the estimate. */
double derivative_take(FilteredDerivative *d, double y, double h)
{
    double estimate = derivative_peek(d, y, h);
    d->y_prev = y;
    d->has_prev = 1;
    d->d_prev = estimate;
    return estimate;
}

/* -- SecondOrderLag ----------------------------------------------------------------------- */

void lag_init(SecondOrderLag *s, double tau, double x0)
{
    s->tau = tau;
    s->x1 = x0;
    s->x2 = x0;
}

double lag_y(const SecondOrderLag *s) { return s->x2; }

double lag_y_dot(const SecondOrderLag *s) { return (s->x1 - s->x2) / s->tau; }

/* Exact step over h with u held (repeated pole: a t e^(-t/tau) term). */
void lag_advance(SecondOrderLag *s, double u, double h)
{
    double a = h / s->tau;
    double decay = exp(-a);
    double d1 = s->x1 - u;
    double d2 = s->x2 - u;
    s->x1 = u + d1 * decay;
    s->x2 = u + (d2 + d1 * a) * decay;
}
