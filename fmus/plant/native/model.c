/* The nonlinear 3-DOF helicopter, paper eq. (1), with amplifier, stops and encoders.
 *
 *   xi''  = a1e (Vf + Vb) cos p + a2e xi' + a3e sin xi + de(t)
 *   p''   = a1p (Vf - Vb)       + a2p p'  + a3p sin p  + dp(t)
 *   psi'' = (bt / Vop) (Vf + Vb) sin p + bt sin p + a2t psi' + dt(t)
 *
 * A line-for-line port of fmus/plant/model.py (the reference): the same operations in
 * the same order, with the same libm functions Python calls, so that the two plants give
 * the same doubles (built with -ffp-contract=off: a fused multiply-add would round
 * differently from Python). */
#include <math.h>
#include "blocks.h"
#include "model.h"

#define PI 3.141592653589793   /* = Python's math.pi */

void model_construct(Model *m)
{
    m->Vf = 0.0;
    m->Vb = 0.0;
    model_initialize(m);
}

/* Start at rest at the initial angles (called once the parameters are final). */
void model_initialize(Model *m)
{
    const double x0[6] = {m->p.elevation_0, 0.0, m->p.pitch_0, 0.0, m->p.travel_0, 0.0};
    for (int i = 0; i < 6; i++) m->x[i] = x0[i];
}

int model_validate(const Model *m, Text *why)
{
    const Parameters *p = &m->p;
    REQUIRE_POSITIVE(why, p, Vop);
    REQUIRE_POSITIVE(why, p, v_abs_max);
    REQUIRE_NON_NEGATIVE_INT(why, p, counts_e);
    REQUIRE_NON_NEGATIVE_INT(why, p, counts_p);
    REQUIRE_NON_NEGATIVE_INT(why, p, counts_t);
    REQUIRE_NON_NEGATIVE(why, p, d_e_freq);
    REQUIRE_NON_NEGATIVE(why, p, d_p_freq);
    REQUIRE_NON_NEGATIVE(why, p, d_t_freq);
    /* bounded as in Python (model.py MAX_SUBSTEPS): 2**31 - 1 would hang a doStep */
    if (p->substeps < 1 || p->substeps > 100000)
        return parameter_invalid_int(why, "substeps", p->substeps, "must be between 1 and "
                                     "100000 (RK4 steps per communication step)");
    REQUIRE_ORDERED(why, p, elevation_min, elevation_max);
    REQUIRE_ORDERED(why, p, pitch_min, pitch_max);
    if (!(p->elevation_min <= p->elevation_0 && p->elevation_0 <= p->elevation_max))
        return parameter_invalid_real(why, "elevation_0", p->elevation_0,
                                      "must lie between elevation_min and elevation_max");
    if (!(p->pitch_min <= p->pitch_0 && p->pitch_0 <= p->pitch_max))
        return parameter_invalid_real(why, "pitch_0", p->pitch_0,
                                      "must lie between pitch_min and pitch_max");
    if (p->Vop / 2 >= p->v_abs_max)
        return parameter_invalid_real(why, "Vop", p->Vop,
                                      "the quiescent voltage Vop/2 must be below v_abs_max");
    return 0;
}

/* Right-hand side of eq. (1). */
static void derivatives(const Parameters *p, double t, const double *x, double vf,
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
        x[i + 1] = py_min(x[i + 1], 0.0);
    } else if (x[i] <= low) {
        x[i] = low;
        x[i + 1] = py_max(x[i + 1], 0.0);
    }
}

/* Advance over [t, t + h] with the inputs held: RK4 substeps, then the stops. */
void model_step(Model *m, double t, double h)
{
    const Parameters *p = &m->p;
    double half = p->Vop / 2.0;                            /* voltage_limits() */
    double lo = -p->v_abs_max - half, hi = p->v_abs_max - half;
    double vf = py_min(py_max(m->Vf, lo), hi), vb = py_min(py_max(m->Vb, lo), hi);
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

/* Reading of an optical encoder: the angle rounded to the nearest count (Python's
 * math.floor gives an int, exact here: |angle / q| < 2^53). */
static double encoder(double angle, int counts)
{
    if (counts == 0) return angle;
    double q = 2.0 * PI / counts;
    return floor(angle / q + 0.5) * q;
}

/* Outputs: functions of the state alone (no direct feedthrough). */
int model_output(Model *m, unsigned vr, double *value)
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

void model_input_changed(Model *m) { (void)m; }
