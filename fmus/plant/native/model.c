/* The nonlinear 3-DOF helicopter, paper eq. (1), with amplifier, stops and encoders.
 *
 *   xi''  = a1e (Vf + Vb) cos p + a2e xi' + a3e sin xi + de(t)
 *   p''   = a1p (Vf - Vb)       + a2p p'  + a3p sin p  + dp(t)
 *   psi'' = (bt / Vop) (Vf + Vb) sin p + bt sin p + a2t psi' + dt(t)
 *
 * A line-for-line port of fmus/plant/model.py: the same operations in the same order, so
 * that with ideal sensors the two plants agree to rounding (built with -ffp-contract=off:
 * a fused multiply-add would round differently from Python). */
#include <math.h>
#include <stdio.h>
#include "model.h"

#define PI 3.141592653589793   /* = Python's math.pi */

void plant_defaults(PlantModel *m)
{
#define HELI_DEFAULT(name, vr, start) m->p.name = start;
    PLANT_REAL_PARAMETERS(HELI_DEFAULT)
    PLANT_INTEGER_PARAMETERS(HELI_DEFAULT)
#undef HELI_DEFAULT
    m->Vf = m->Vb = 0.0;
    plant_initialize(m);
}

/* Start at rest at the initial angles (called once the parameters are final). */
void plant_initialize(PlantModel *m)
{
    const double x0[6] = {m->p.elevation_0, 0.0, m->p.pitch_0, 0.0, m->p.travel_0, 0.0};
    for (int i = 0; i < 6; i++) m->x[i] = x0[i];
}

#define FAIL(...) do { snprintf(buf, size, __VA_ARGS__); return buf; } while (0)

const char *plant_validate(const PlantModel *m, char *buf, size_t size)
{
    const PlantParameters *p = &m->p;
#define POSITIVE(name) if (!(p->name > 0)) FAIL("parameter '%s' = %.17g must be > 0", #name, (double)p->name)
#define NON_NEGATIVE(name) if (!(p->name >= 0)) FAIL("parameter '%s' = %.17g must be >= 0", #name, (double)p->name)
    POSITIVE(Vop); POSITIVE(v_abs_max);
    NON_NEGATIVE(counts_e); NON_NEGATIVE(counts_p); NON_NEGATIVE(counts_t);
    NON_NEGATIVE(d_e_freq); NON_NEGATIVE(d_p_freq); NON_NEGATIVE(d_t_freq);
    if (p->substeps < 1) FAIL("parameter 'substeps' = %d must be >= 1", p->substeps);
    if (!(p->elevation_min < p->elevation_max))
        FAIL("parameters 'elevation_min' = %.17g and 'elevation_max' = %.17g must satisfy "
             "elevation_min < elevation_max", p->elevation_min, p->elevation_max);
    if (!(p->pitch_min < p->pitch_max))
        FAIL("parameters 'pitch_min' = %.17g and 'pitch_max' = %.17g must satisfy "
             "pitch_min < pitch_max", p->pitch_min, p->pitch_max);
    if (!(p->elevation_min <= p->elevation_0 && p->elevation_0 <= p->elevation_max))
        FAIL("parameter 'elevation_0' = %.17g must lie between elevation_min and elevation_max",
             p->elevation_0);
    if (!(p->pitch_min <= p->pitch_0 && p->pitch_0 <= p->pitch_max))
        FAIL("parameter 'pitch_0' = %.17g must lie between pitch_min and pitch_max", p->pitch_0);
    if (p->Vop / 2 >= p->v_abs_max)
        FAIL("parameter 'Vop' = %.17g: the quiescent voltage Vop/2 must be below v_abs_max",
             p->Vop);
    return NULL;
#undef POSITIVE
#undef NON_NEGATIVE
}

static double clip(double v, double lo, double hi)
{
    /* as Python's min(max(v, lo), hi) */
    double a = lo > v ? lo : v;
    return hi < a ? hi : a;
}

/* Right-hand side of eq. (1). */
static void derivatives(const PlantParameters *p, double t, const double *x, double vf,
                        double vb, double *dx)
{
    double de = p->d_e_bias + p->d_e_amp * sin(p->d_e_freq * t + p->d_e_phase);
    double dp = p->d_p_bias + p->d_p_amp * sin(p->d_p_freq * t + p->d_p_phase);
    double dt = p->d_t_bias + p->d_t_amp * sin(p->d_t_freq * t + p->d_t_phase);
    double s_pitch = sin(x[2]);
    double v_sum = vf + vb;
    dx[0] = x[1];
    dx[1] = p->a1_e * v_sum * cos(x[2]) + p->a2_e * x[1] + p->a3_e * sin(x[0]) + de;
    dx[2] = x[3];
    dx[3] = p->a1_p * (vf - vb) + p->a2_p * x[3] + p->a3_p * s_pitch + dp;
    dx[4] = x[5];
    dx[5] = (p->b_t / p->Vop) * v_sum * s_pitch + p->b_t * s_pitch + p->a2_t * x[5] + dt;
}

/* Mechanical stop: hold the angle at the stop, zero the velocity into it. */
static void apply_stop(double *x, int i, double low, double high)
{
    if (x[i] >= high) {
        x[i] = high;
        if (x[i + 1] > 0.0) x[i + 1] = 0.0;
    } else if (x[i] <= low) {
        x[i] = low;
        if (x[i + 1] < 0.0) x[i + 1] = 0.0;
    }
}

/* Advance over [t, t + h] with the inputs held: RK4 substeps, then the stops. */
void plant_step(PlantModel *m, double t, double h)
{
    const PlantParameters *p = &m->p;
    double half = p->Vop / 2.0;
    double lo = -p->v_abs_max - half, hi = p->v_abs_max - half;
    double vf = clip(m->Vf, lo, hi), vb = clip(m->Vb, lo, hi);
    int n = p->substeps;
    double dt = h / n;
    double *x = m->x;
    double k1[6], k2[6], k3[6], k4[6], y[6];
    for (int i = 0; i < n; i++) {
        double ti = t + i * dt;
        derivatives(p, ti, x, vf, vb, k1);
        for (int j = 0; j < 6; j++) y[j] = x[j] + dt / 2 * k1[j];
        derivatives(p, ti + dt / 2, y, vf, vb, k2);
        for (int j = 0; j < 6; j++) y[j] = x[j] + dt / 2 * k2[j];
        derivatives(p, ti + dt / 2, y, vf, vb, k3);
        for (int j = 0; j < 6; j++) y[j] = x[j] + dt * k3[j];
        derivatives(p, ti + dt, y, vf, vb, k4);
        for (int j = 0; j < 6; j++)
            x[j] = x[j] + dt / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
        apply_stop(x, 0, p->elevation_min, p->elevation_max);
        apply_stop(x, 2, p->pitch_min, p->pitch_max);
    }
}

/* Reading of an optical encoder: the angle rounded to the nearest count. */
static double encoder(double angle, int counts)
{
    if (counts == 0) return angle;
    double q = 2.0 * PI / counts;
    return floor(angle / q + 0.5) * q;
}

int plant_output(const PlantModel *m, unsigned vr, double *value)
{
    switch (vr) {
    case VR_elevation: *value = encoder(m->x[0], m->p.counts_e); return 1;
    case VR_pitch: *value = encoder(m->x[2], m->p.counts_p); return 1;
    case VR_travel: *value = encoder(m->x[4], m->p.counts_t); return 1;
    case VR_elevation_true: *value = m->x[0]; return 1;
    case VR_pitch_true: *value = m->x[2]; return 1;
    case VR_travel_true: *value = m->x[4]; return 1;
    case VR_elevation_rate: *value = m->x[1]; return 1;
    case VR_pitch_rate: *value = m->x[3]; return 1;
    case VR_travel_rate: *value = m->x[5]; return 1;
    default: return 0;
    }
}
