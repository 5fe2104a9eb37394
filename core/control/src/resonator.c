#include "mprc/resonator.h"

#include "mprc/trig.h"

mprc_rotation mprc_rotation_of(mprc_real phi_rad)
{
    mprc_real sh, ch;
    mprc_rotation r;
    mprc_sincos(MPRC_R(0.5) * phi_rad, &sh, &ch);
    r.cm1 = MPRC_R(-2.0) * sh * sh; /* cos phi - 1 = -2 sin^2(phi/2) */
    r.sn = MPRC_R(2.0) * sh * ch;   /* sin phi = 2 sin(phi/2) cos(phi/2) */
    return r;
}

mprc_rotation mprc_rotation_double(mprc_rotation r) { return mprc_rotation_double_inline(r); }

mprc_rotation mprc_rotation_compose(mprc_rotation a, mprc_rotation b) { return mprc_rotation_compose_inline(a, b); }

mprc_rotation mprc_rotation_power(mprc_rotation r, int n) { return mprc_rotation_power_inline(r, n); }

mprc_status mprc_schedule_check(const mprc_schedule *s)
{
    int i;
    if (!s) return MPRC_ERR_NULL;
    if (s->n < 1 || s->n > MPRC_SCHEDULE_MAX) return MPRC_ERR_SCHEDULE;
    for (i = 0; i < s->n; ++i) {
        if (!isfinite(s->w_rad_s[i]) || !isfinite(s->theta_rad[i])) return MPRC_ERR_SCHEDULE;
        if (i > 0 && !(s->w_rad_s[i] > s->w_rad_s[i - 1])) return MPRC_ERR_SCHEDULE;
    }
    return MPRC_OK;
}

mprc_real mprc_schedule_eval(const mprc_schedule *s, mprc_real w)
{
    int near;
    return mprc_schedule_eval_near(s, w, &near);
}

mprc_real mprc_schedule_eval_near(const mprc_schedule *s, mprc_real w, int *near)
{
    return mprc_schedule_eval_near_inline(s, w, near);
}

mprc_rotation mprc_rotation_of_series(mprc_real phi_rad)
{
    /* sin x = x (1 - x^2/6 (1 - x^2/20 (1 - x^2/42))),  cos x - 1 = -x^2/2 (1 - x^2/12 (1 - x^2/30 (1 - x^2/56))) */
    mprc_real x = phi_rad, x2;
    mprc_rotation r;
    int k = 0;
    while (k < 64 && (x > MPRC_R(0.0625) || x < MPRC_R(-0.0625))) {
        x = MPRC_R(0.5) * x;
        ++k;
    }
    x2 = x * x;
    r.sn = x * (MPRC_R(1.0) - x2 / MPRC_R(6.0) * (MPRC_R(1.0) - x2 / MPRC_R(20.0) * (MPRC_R(1.0) - x2 / MPRC_R(42.0))));
    r.cm1 = -x2 / MPRC_R(2.0) *
            (MPRC_R(1.0) - x2 / MPRC_R(12.0) * (MPRC_R(1.0) - x2 / MPRC_R(30.0) * (MPRC_R(1.0) - x2 / MPRC_R(56.0))));
    while (k-- > 0) r = mprc_rotation_double_inline(r);
    return r;
}

void mprc_resonator_reset(mprc_resonator *r) { r->x = r->y = MPRC_R(0.0); }

void mprc_resonator_tune(mprc_resonator *r, mprc_rotation rot, mprc_real theta_rad,
                         mprc_real eps, mprc_real ts_s, mprc_real fade)
{
    mprc_real sin_theta, cos_theta;
    mprc_sincos(theta_rad, &sin_theta, &cos_theta);
    mprc_resonator_tune_cs(r, rot, cos_theta, sin_theta, eps, ts_s, fade);
}

void mprc_resonator_tune_cs(mprc_resonator *r, mprc_rotation rot, mprc_real cos_theta, mprc_real sin_theta,
                            mprc_real eps, mprc_real ts_s, mprc_real fade)
{
    mprc_resonator_tune_cs_inline(r, rot, cos_theta, sin_theta, eps, ts_s, fade);
}

mprc_real mprc_resonator_step(mprc_resonator *r, mprc_real e, bool hold)
{
    return mprc_resonator_step_inline(r, e, hold);
}
