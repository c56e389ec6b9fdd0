/* The nonlinear 3-DOF helicopter, paper eq. (1), with amplifier, stops and encoders.
 *
 *   xi''  = a1e (Vf + Vb) cos p + a2e xi' + a3e sin xi + de(t)
 *   p''   = a1p (Vf - Vb)       + a2p p'  + a3p sin p  + dp(t)
 *   psi'' = (bt / Vop) (Vf + Vb) sin p + bt sin p + a2t psi' + dt(t)
 *
 * A line-for-line port of fmus/plant/model.py (the reference): the same operations in
 * the same order, with the same libm functions Python calls, so that the two plants give
 * the same doubles (built with -ffp-contract=off: a fused multiply-add would round
 * differently from Python).
 *
 * Model exchange (HELI_MODEL_EXCHANGE, model_interface.h): the same derivatives() for the
 * importer's solver, an axis resting against a stop held, the stops as state events and
 * their reset at the event (model.py's state_derivatives, event_indicators, event_update). */
#include <math.h>
#include "blocks.h"
#include "model.h"

#define PI 3.141592653589793   /* = Python's math.pi */

enum { FREE = 0, AT_UPPER = 1, AT_LOWER = -1 };
#define STOP_TOLERANCE 1e-9         /* rad, = model.py's */

void model_construct(Model *m)
{
    m->Vf = 0.0;
    m->Vb = 0.0;
    m->time = 0.0;
    model_initialize(m);
}

/* Start at rest at the initial angles (called once the parameters are final). */
void model_initialize(Model *m)
{
    const double x0[6] = {m->p.elevation_0, 0.0, m->p.pitch_0, 0.0, m->p.travel_0, 0.0};
    for (int i = 0; i < 6; i++) m->x[i] = x0[i];
    m->contact[0] = m->contact[1] = FREE;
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

/* applied_voltages(): the amplifier's limit |Vop/2 + Vi| <= v_abs_max on each input. */
static void applied_voltages(const Model *m, double *vf, double *vb)
{
    const Parameters *p = &m->p;
    double half = p->Vop / 2.0;                            /* voltage_limits() */
    double lo = -p->v_abs_max - half, hi = p->v_abs_max - half;
    *vf = py_min(py_max(m->Vf, lo), hi);
    *vb = py_min(py_max(m->Vb, lo), hi);
}

/* Advance over [t, t + h] with the inputs held: RK4 substeps, then the stops. */
void model_step(Model *m, double t, double h)
{
    const Parameters *p = &m->p;
    double vf, vb;
    applied_voltages(m, &vf, &vb);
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
    m->time = t + h;
}

/* -- model exchange: the importer's solver integrates x ------------------------------- */

/* The axes with stops: the index of the angle in x, its stops. */
static void stop_axis(const Parameters *p, int axis, int *i, double *low, double *high)
{
    *i = axis == 0 ? 0 : 2;
    *low = axis == 0 ? p->elevation_min : p->pitch_min;
    *high = axis == 0 ? p->elevation_max : p->pitch_max;
}

/* eq. (1) at the model's time and state, no axis held. */
static void free_derivatives(const Model *m, double *dx)
{
    double vf, vb;
    applied_voltages(m, &vf, &vb);
    derivatives(&m->p, m->time, m->x, vf, vb, dx);
}

void model_get_states(const Model *m, double *x)
{
    for (int i = 0; i < 6; i++) x[i] = m->x[i];
}

void model_set_states(Model *m, const double *x)
{
    for (int i = 0; i < 6; i++) m->x[i] = x[i];
}

/* state_derivatives(): an axis resting against a stop stays there. */
void model_derivatives(const Model *m, double *dx)
{
    free_derivatives(m, dx);
    for (int axis = 0; axis < 2; axis++)
        if (m->contact[axis] != FREE) {
            int i = axis == 0 ? 0 : 2;
            dx[i] = dx[i + 1] = 0.0;
        }
}

/* event_indicators(): upper, lower of elevation, then of pitch; a free axis's distance
 * to the stop, a resting axis's acceleration into it. */
void model_event_indicators(const Model *m, double *z)
{
    double free[6], low, high;
    int i;
    free_derivatives(m, free);
    for (int axis = 0; axis < 2; axis++) {
        stop_axis(&m->p, axis, &i, &low, &high);
        double a = free[i + 1];
        z[2 * axis] = m->contact[axis] == AT_UPPER ? a : high - m->x[i];
        z[2 * axis + 1] = m->contact[axis] == AT_LOWER ? -a : m->x[i] - low;
    }
}

/* event_update(): at a stop, put on it with the velocity into it zeroed, resting while
 * the acceleration pushes into it; a resting axis freed when it pulls away. 1 if x
 * changed. */
int model_event_update(Model *m)
{
    double free[6], low, high, *x = m->x;
    int i, changed = 0;
    free_derivatives(m, free);
    for (int axis = 0; axis < 2; axis++) {
        stop_axis(&m->p, axis, &i, &low, &high);
        double a = free[i + 1];
        int contact = m->contact[axis];
        if ((contact == AT_UPPER && !(a > 0)) || (contact == AT_LOWER && !(a < 0)))
            contact = FREE;
        if (contact == FREE && x[i] > high - STOP_TOLERANCE && (x[i] > high || x[i + 1] >= 0)) {
            changed |= x[i] != high || x[i + 1] > 0;
            x[i] = high;
            x[i + 1] = py_min(x[i + 1], 0.0);
            contact = x[i + 1] == 0 && a > 0 ? AT_UPPER : FREE;
        } else if (contact == FREE && x[i] < low + STOP_TOLERANCE &&
                   (x[i] < low || x[i + 1] <= 0)) {
            changed |= x[i] != low || x[i + 1] < 0;
            x[i] = low;
            x[i + 1] = py_max(x[i + 1], 0.0);
            contact = x[i + 1] == 0 && a < 0 ? AT_LOWER : FREE;
        }
        m->contact[axis] = contact;
    }
    return changed;
}

/* nominals(): the stops' range, half a turn for travel, 1 rad/s for the rates. */
void model_nominals(const Model *m, double *nominal)
{
    const Parameters *p = &m->p;
    nominal[0] = py_max(fabs(p->elevation_min), fabs(p->elevation_max));
    nominal[2] = py_max(fabs(p->pitch_min), fabs(p->pitch_max));
    nominal[4] = PI;
    nominal[1] = nominal[3] = nominal[5] = 1.0;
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
    default: break;
    }
    double v[6];
    /* the model-exchange locals: der(<state>) and the stops' event indicators */
    if (vr >= VR_der_elevation_true && vr <= VR_der_travel_rate) {
        model_derivatives(m, v);
        *value = v[vr - VR_der_elevation_true];
        return 1;
    }
    if (vr >= VR_elevation_stop_upper && vr <= VR_pitch_stop_lower) {
        model_event_indicators(m, v);
        *value = v[vr - VR_elevation_stop_upper];
        return 1;
    }
    return 0;
}

void model_input_changed(Model *m) { (void)m; }
