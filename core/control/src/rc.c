#include "mprc/rc.h"

mprc_status mprc_rc_init(mprc_rc *rc, int n_bins, mprc_real gain, mprc_real q, mprc_real lead_samples)
{
    if (!rc) return MPRC_ERR_NULL;
    if (n_bins < MPRC_RC_BINS_MIN || n_bins > MPRC_RC_BINS_MAX || (n_bins & (n_bins - 1)) != 0) return MPRC_ERR_PARAM;
    if (!isfinite(gain) || gain < MPRC_R(0.0) || gain > (mprc_real)MPRC_RC_GAIN_MAX || !isfinite(q) ||
        !(q > MPRC_R(0.0)) || q > MPRC_R(1.0))
        return MPRC_ERR_GAIN;
    if (!isfinite(lead_samples) || mprc_fabs(lead_samples) > (mprc_real)MPRC_RC_LEAD_MAX) return MPRC_ERR_PARAM;
    rc->n_bins = n_bins;
    rc->mask = (unsigned)(n_bins - 1);
    rc->bins_per_rad = (mprc_real)n_bins / MPRC_R(6.283185307179586);
    rc->n_bins_r = (mprc_real)n_bins;
    rc->half_bins = MPRC_R(0.5) * (mprc_real)n_bins;
    rc->gain = gain;
    rc->forget = MPRC_R(1.0) - q;
    rc->lead = lead_samples;
    rc->x_prev = MPRC_R(0.0);
    rc->primed = false;
    return MPRC_OK;
}

void mprc_rc_reset(mprc_rc *rc, mprc_real *table)
{
    int i;
    for (i = 0; i < rc->n_bins; ++i) table[i] = MPRC_R(0.0);
    rc->x_prev = MPRC_R(0.0);
    rc->primed = false;
}

mprc_real mprc_rc_step(mprc_rc *rc, mprc_real *table, mprc_real phi_rad, mprc_real e, bool learn)
{
    return mprc_rc_step_inline(rc, table, phi_rad, e, learn);
}
