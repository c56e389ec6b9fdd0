/* Position controller: travel error -> pitch reference (paper eqs. 5, 6, 10; docs/model.md §2).
 *
 *   e1 = psi - r_psi,   e2 = (rate estimate of psi) - r_psi'
 *   uN = -(k_t1 e1 + k_t2 e2) / bN_t                       (eq. 6)
 *   uRC = f_t g_t (z2 - e1) / bN_t, or 0 without RCITA      (eq. 10)
 *   p^ = uN + uRC                                          (eq. 5)
 *
 * then the compensator (eq. 10) and the prefilter r_p = p^ / (tau s + 1)^2 advance over
 * the step with e1 and p^ held. A line-for-line port of fmus/position_ctrl/model.py. */
#include "model.h"

void model_construct(Model *m)
{
    m->travel = 0.0;
    m->travel_ref = 0.0;
    m->travel_ref_dot = 0.0;
    m->pitch_cmd = 0.0;
    m->u_rc = 0.0;
    m->has_t_prev = 0;
    m->t_prev = 0.0;
    model_initialize(m);
}

int model_validate(const Model *m, Text *why)
{
    const Parameters *p = &m->p;
    REQUIRE_POSITIVE(why, p, b_t_nom);
    REQUIRE_POSITIVE(why, p, f_t);
    REQUIRE_POSITIVE(why, p, g_t);
    REQUIRE_POSITIVE(why, p, tau_prefilter);
    REQUIRE_NON_NEGATIVE(why, p, k_t1);
    REQUIRE_NON_NEGATIVE(why, p, k_t2);
    REQUIRE_NON_NEGATIVE(why, p, tau_rate);
    return 0;
}

void model_initialize(Model *m)
{
    const Parameters *p = &m->p;
    compensator_init(&m->compensator, p->b_t_nom, p->f_t, p->g_t);
    derivative_init(&m->rate, p->tau_rate);
    lag_init(&m->prefilter, p->tau_prefilter, 0.0);
}

void model_step(Model *m, double t, double h)
{
    const Parameters *p = &m->p;
    double dt_sample = !m->has_t_prev ? h : t - m->t_prev;
    m->t_prev = t;
    m->has_t_prev = 1;
    double e1 = m->travel - m->travel_ref;
    double e2 = derivative_take(&m->rate, m->travel, dt_sample) - m->travel_ref_dot;
    double u_nominal = -(p->k_t1 * e1 + p->k_t2 * e2) / p->b_t_nom;
    if (!m->compensator.started) compensator_start(&m->compensator, e1);
    m->u_rc = p->rcita ? compensator_output(&m->compensator, e1) : 0.0;
    m->pitch_cmd = u_nominal + m->u_rc;
    compensator_advance(&m->compensator, e1, m->pitch_cmd, h);
    lag_advance(&m->prefilter, m->pitch_cmd, h);
}

/* The outputs are the prefilter's states and the last sample's values: no direct
 * feedthrough. */
int model_output(Model *m, unsigned vr, double *value)
{
    switch (vr) {
    case VR_pitch_ref: *value = lag_y(&m->prefilter); return 1;
    case VR_pitch_ref_dot: *value = lag_y_dot(&m->prefilter); return 1;
    case VR_pitch_cmd: *value = m->pitch_cmd; return 1;
    case VR_u_rc: *value = m->u_rc; return 1;
    default: return 0;
    }
}

void model_input_changed(Model *m) { (void)m; }
