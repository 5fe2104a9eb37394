#include "mprc/resonator.h"

mprc_rotation mprc_rotation_of(mprc_real phi_rad)
{
    const mprc_real sh = mprc_sin(MPRC_R(0.5) * phi_rad);
    const mprc_real ch = mprc_cos(MPRC_R(0.5) * phi_rad);
    mprc_rotation r;
    r.cm1 = MPRC_R(-2.0) * sh * sh; /* cos phi - 1 = -2 sin^2(phi/2) */
    r.sn = MPRC_R(2.0) * sh * ch;   /* sin phi = 2 sin(phi/2) cos(phi/2) */
    return r;
}

mprc_rotation mprc_rotation_double(mprc_rotation r)
{
    mprc_rotation d;
    d.cm1 = MPRC_R(2.0) * r.cm1 * (r.cm1 + MPRC_R(2.0));
    d.sn = MPRC_R(2.0) * r.sn * (r.cm1 + MPRC_R(1.0));
    return d;
}

mprc_rotation mprc_rotation_compose(mprc_rotation a, mprc_rotation b)
{
    mprc_rotation c;
    c.cm1 = a.cm1 + b.cm1 + (a.cm1 * b.cm1 - a.sn * b.sn);
    c.sn = a.sn + b.sn + (a.sn * b.cm1 + a.cm1 * b.sn);
    return c;
}

mprc_rotation mprc_rotation_power(mprc_rotation r, int n)
{
    /* binary powering: acc = r^(bits of n seen), sq = r^(2^k); n = 2 gives mprc_rotation_double(r) */
    mprc_rotation acc = r, sq = r;
    bool have = false;
    while (n > 0) {
        if (n & 1) {
            acc = have ? mprc_rotation_compose(acc, sq) : sq;
            have = true;
        }
        n >>= 1;
        if (n > 0) sq = mprc_rotation_double(sq);
    }
    return acc;
}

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
    int i = 0;
    const int last = s->n - 1;
    mprc_real frac;
    if (w < s->w_rad_s[0]) {
        *near = 0;
        return s->theta_rad[0];
    }
    if (w >= s->w_rad_s[last]) {
        *near = last;
        return s->theta_rad[last];
    }
    while (i + 1 < last && w >= s->w_rad_s[i + 1]) ++i; /* w[i] <= w < w[i+1] */
    if (!s->interpolate) {
        *near = i;
        return s->theta_rad[i];
    }
    frac = (w - s->w_rad_s[i]) / (s->w_rad_s[i + 1] - s->w_rad_s[i]);
    *near = frac < MPRC_R(0.5) ? i : i + 1;
    return s->theta_rad[i] + (s->theta_rad[i + 1] - s->theta_rad[i]) * frac;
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
    while (k-- > 0) r = mprc_rotation_double(r);
    return r;
}

void mprc_resonator_reset(mprc_resonator *r) { r->x = r->y = MPRC_R(0.0); }

void mprc_resonator_tune(mprc_resonator *r, mprc_rotation rot, mprc_real theta_rad,
                         mprc_real eps, mprc_real ts, mprc_real fade)
{
    mprc_resonator_tune_cs(r, rot, mprc_cos(theta_rad), mprc_sin(theta_rad), eps, ts, fade);
}

void mprc_resonator_tune_cs(mprc_resonator *r, mprc_rotation rot, mprc_real cos_theta, mprc_real sin_theta,
                            mprc_real eps, mprc_real ts, mprc_real fade)
{
    mprc_resonator_tune_cs_inline(r, rot, cos_theta, sin_theta, eps, ts, fade);
}

mprc_real mprc_resonator_step(mprc_resonator *r, mprc_real e, bool hold)
{
    return mprc_resonator_step_inline(r, e, hold);
}
