/* Attitude controller: elevation and pitch tracking -> motor voltages (eqs. 11, 12;
 * docs/model.md §3). For each channel i in {e, p}, at the current sample:
 *
 *   ei1 = angle - ri,   ei2 = (rate estimate of the angle) - ri'
 *   ui  = -(ki1 ei1 + ki2 ei2) / bN_i + uRC_i              (eqs. 11, 12)
 *   Vf = (ue + up) / 2,   Vb = (ue - up) / 2,   each clipped to [v_min, v_max]
 *
 * The outputs depend directly on the inputs (direct feedthrough); the compensators
 * advance with the *applied* ue = Vf + Vb, up = Vf - Vb. A line-for-line port of
 * fmus/attitude_ctrl/model.py. */
#include "model.h"

static void channel_init(Channel *c, double b_nom, double k1, double k2, double f, double g,
                         double tau_rate)
{
    c->b_nom = b_nom;
    c->k1 = k1;
    c->k2 = k2;
    compensator_init(&c->compensator, b_nom, f, g);
    derivative_init(&c->rate, tau_rate);
}

/* u for the current sample, with uRC and e1, without taking the sample. */
static double channel_control(const Channel *c, double angle, double ref, double ref_dot,
                              double dt, double *u_rc, double *e1_out)
{
    double e1 = angle - ref;
    double e2 = derivative_peek(&c->rate, angle, dt) - ref_dot;
    *u_rc = compensator_output(&c->compensator, e1);
    *e1_out = e1;
    return -(c->k1 * e1 + c->k2 * e2) / c->b_nom + *u_rc;
}

static void channel_take(Channel *c, double angle, double e1, double u_applied, double dt,
                         double h)
{
    derivative_take(&c->rate, angle, dt);
    compensator_advance(&c->compensator, e1, u_applied, h);
}

void model_construct(Model *m)
{
    m->elevation = 0.0;
    m->pitch = 0.0;
    m->elevation_ref = 0.0;
    m->elevation_ref_dot = 0.0;
    m->pitch_ref = 0.0;
    m->pitch_ref_dot = 0.0;
    m->dt_next = 0.0;
    m->has_current = 0;
    model_initialize(m);
}

int model_validate(const Model *m, Text *why)
{
    const Parameters *p = &m->p;
    REQUIRE_POSITIVE(why, p, b_e_nom);
    REQUIRE_POSITIVE(why, p, b_p_nom);
    REQUIRE_POSITIVE(why, p, f_e);
    REQUIRE_POSITIVE(why, p, g_e);
    REQUIRE_POSITIVE(why, p, f_p);
    REQUIRE_POSITIVE(why, p, g_p);
    REQUIRE_NON_NEGATIVE(why, p, k_e1);
    REQUIRE_NON_NEGATIVE(why, p, k_e2);
    REQUIRE_NON_NEGATIVE(why, p, k_p1);
    REQUIRE_NON_NEGATIVE(why, p, k_p2);
    REQUIRE_NON_NEGATIVE(why, p, tau_rate_e);
    REQUIRE_NON_NEGATIVE(why, p, tau_rate_p);
    REQUIRE_ORDERED(why, p, v_min, v_max);
    return 0;
}

void model_initialize(Model *m)
{
    const Parameters *p = &m->p;
    channel_init(&m->elevation_channel, p->b_e_nom, p->k_e1, p->k_e2, p->f_e, p->g_e,
                 p->tau_rate_e);
    channel_init(&m->pitch_channel, p->b_p_nom, p->k_p1, p->k_p2, p->f_p, p->g_p,
                 p->tau_rate_p);
    m->has_current = 0;
}

void model_input_changed(Model *m) { m->has_current = 0; }

/* Vf, Vb (clipped), uRC_e, uRC_p and the errors for the inputs as set. */
static const Current *evaluate(Model *m)
{
    if (!m->has_current) {
        Current *c = &m->current;
        double u_e = channel_control(&m->elevation_channel, m->elevation, m->elevation_ref,
                                     m->elevation_ref_dot, m->dt_next, &c->rc_e, &c->e_e);
        double u_p = channel_control(&m->pitch_channel, m->pitch, m->pitch_ref,
                                     m->pitch_ref_dot, m->dt_next, &c->rc_p, &c->e_p);
        double lo = m->p.v_min, hi = m->p.v_max;
        c->vf = py_min(py_max((u_e + u_p) / 2.0, lo), hi);
        c->vb = py_min(py_max((u_e - u_p) / 2.0, lo), hi);
        m->has_current = 1;
    }
    return &m->current;
}

/* Take the sample at t, then advance the compensators over h with the applied
 * ue = Vf + Vb and up = Vf - Vb held (no wind-up while clipped). */
void model_step(Model *m, double t, double h)
{
    (void)t;
    const Current *c = evaluate(m);
    channel_take(&m->elevation_channel, m->elevation, c->e_e, c->vf + c->vb, m->dt_next, h);
    channel_take(&m->pitch_channel, m->pitch, c->e_p, c->vf - c->vb, m->dt_next, h);
    m->dt_next = h;
    m->has_current = 0;
}

int model_output(Model *m, unsigned vr, double *value)
{
    switch (vr) {
    case VR_Vf: *value = evaluate(m)->vf; return 1;
    case VR_Vb: *value = evaluate(m)->vb; return 1;
    case VR_u_rc_e: *value = evaluate(m)->rc_e; return 1;
    case VR_u_rc_p: *value = evaluate(m)->rc_p; return 1;
    default: return 0;
    }
}
