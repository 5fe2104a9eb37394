#include "mprc/eso.h"

mprc_status mprc_eso_init(mprc_eso *o, mprc_real bandwidth_rad_s, mprc_real b0_rad_s2_per_A, mprc_real ts_s)
{
    mprc_real beta;
    if (!o) return MPRC_ERR_NULL;
    if (!isfinite(ts_s) || !(ts_s > MPRC_R(0.0))) return MPRC_ERR_PERIOD;
    if (!isfinite(bandwidth_rad_s) || !(bandwidth_rad_s > MPRC_R(0.0)) || !(bandwidth_rad_s * ts_s < MPRC_R(20.0)) ||
        !isfinite(b0_rad_s2_per_A) || !(b0_rad_s2_per_A > MPRC_R(0.0)))
        return MPRC_ERR_GAIN;
    /* beta = exp(-w_o Ts): l1 = 1 - beta^2, l2 = (1 - beta)^2 / Ts */
    beta = mprc_exp(-bandwidth_rad_s * ts_s);
    o->ts = ts_s;
    o->b0 = b0_rad_s2_per_A;
    o->l1 = MPRC_R(1.0) - beta * beta;
    o->l2 = (MPRC_R(1.0) - beta) * (MPRC_R(1.0) - beta) / ts_s;
    o->inv_b0 = MPRC_R(1.0) / b0_rad_s2_per_A;
    mprc_eso_reset(o);
    return MPRC_OK;
}

void mprc_eso_reset(mprc_eso *o)
{
    o->z1 = o->z2 = MPRC_R(0.0);
    o->primed = false;
}

mprc_real mprc_eso_step(mprc_eso *o, mprc_real y_rad_s, mprc_real u_prev_A)
{
    return mprc_eso_step_inline(o, y_rad_s, u_prev_A);
}
