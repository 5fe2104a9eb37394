#include "mprc/pi.h"

static bool finite_nonneg(mprc_real v) { return isfinite(v) && v >= MPRC_R(0.0); }

mprc_status mprc_pi_init(mprc_pi *pi, mprc_real kp, mprc_real ki, mprc_real ts_s, mprc_pi_form form)
{
    if (!pi) return MPRC_ERR_NULL;
    if (!finite_nonneg(kp) || !finite_nonneg(ki)) return MPRC_ERR_GAIN;
    if (!isfinite(ts_s) || ts_s <= MPRC_R(0.0)) return MPRC_ERR_PERIOD;
    if (!mprc_pi_form_valid((int)form)) return MPRC_ERR_PARAM;
    pi->kp = kp;
    pi->ki = ki;
    pi->ts_s = ts_s;
    pi->form = form;
    pi->ki_ts = ki * ts_s;
    mprc_pi_reset(pi);
    return MPRC_OK;
}

void mprc_pi_reset(mprc_pi *pi) { pi->x = pi->x_prev = pi->e_prev = MPRC_R(0.0); }

mprc_real mprc_pi_step(mprc_pi *pi, mprc_real e) { return mprc_pi_step_inline(pi, e); }

void mprc_pi_undo(mprc_pi *pi) { mprc_pi_undo_inline(pi); }
