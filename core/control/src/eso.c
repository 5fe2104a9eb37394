#include "mprc/eso.h"

#include "mprc/resonator.h"
#include "mprc/trig.h"

#define MPRC_ESO_PI MPRC_R(3.14159265358979323846)

/* complex arithmetic for the gains (written out: the twin does the same operations in the same order) */
typedef struct {
    mprc_real re, im;
} eso_cplx;

static eso_cplx cmul(eso_cplx a, eso_cplx b)
{
    eso_cplx r;
    r.re = a.re * b.re - a.im * b.im;
    r.im = a.re * b.im + a.im * b.re;
    return r;
}

static eso_cplx cdiv(eso_cplx a, eso_cplx b)
{
    const mprc_real den = b.re * b.re + b.im * b.im;
    eso_cplx r;
    r.re = (a.re * b.re + a.im * b.im) / den;
    r.im = (a.im * b.re - a.re * b.im) / den;
    return r;
}

mprc_status mprc_eso_init(mprc_eso *o, mprc_real bandwidth_rad_s, mprc_real b0_rad_s2_per_A, mprc_real ts_s)
{
    mprc_real beta;
    if (!o) return MPRC_ERR_NULL;
    if (!isfinite(ts_s) || !(ts_s > MPRC_R(0.0))) return MPRC_ERR_PERIOD;
    if (!isfinite(bandwidth_rad_s) || !(bandwidth_rad_s > MPRC_R(0.0)) ||
        !(bandwidth_rad_s * ts_s < (mprc_real)MPRC_ESO_BANDWIDTH_TS_MAX) ||
        !isfinite(b0_rad_s2_per_A) || !(b0_rad_s2_per_A > MPRC_R(0.0)))
        return MPRC_ERR_GAIN;
    /* beta = exp(-w_o Ts); the reset gives Gao's gains (no harmonics yet) */
    beta = mprc_exp(-bandwidth_rad_s * ts_s);
    o->ts_s = ts_s;
    o->b0 = b0_rad_s2_per_A;
    o->beta = beta;
    o->beta_h = beta;
    o->phi_min = MPRC_R(0.0);
    o->n_harm = 0;
    o->inv_b0 = MPRC_R(1.0) / b0_rad_s2_per_A;
    mprc_eso_reset(o);
    return MPRC_OK;
}

mprc_status mprc_eso_init_harmonics(mprc_eso *o, int n, mprc_real harmonic_bandwidth_rad_s,
                                    mprc_real harmonic_min_rad_s)
{
    if (!o) return MPRC_ERR_NULL;
    if (n < 0 || n > MPRC_ESO_HARMONICS_MAX) return MPRC_ERR_PARAM;
    if (n > 0 && (!isfinite(harmonic_bandwidth_rad_s) || !(harmonic_bandwidth_rad_s > MPRC_R(0.0)) ||
                  !(harmonic_bandwidth_rad_s * o->ts_s < (mprc_real)MPRC_ESO_BANDWIDTH_TS_MAX) ||
                  !isfinite(harmonic_min_rad_s) ||
                  !(harmonic_min_rad_s > MPRC_R(0.0))))
        return MPRC_ERR_GAIN;
    o->n_harm = n;
    if (n > 0) {
        o->beta_h = mprc_exp(-harmonic_bandwidth_rad_s * o->ts_s);
        o->phi_min = harmonic_min_rad_s * o->ts_s;
    }
    mprc_eso_reset(o);
    return MPRC_OK;
}

/* harmonic k inactive: its estimate handed to the constant part z2 (f^ unchanged: no bump), its state,
 * rotation and gains zero */
static void drop(mprc_eso *o, int k)
{
    if (o->active[k]) o->z2 = o->z2 + o->x[k];
    o->x[k] = o->y[k] = o->cm1[k] = o->sn[k] = o->lx[k] = o->ly[k] = MPRC_R(0.0);
    o->active[k] = false;
}

/* Gao's ESO, no active harmonic: l1 = 1 - beta^2, l2 = (1 - beta)^2 / Ts */
static void gao_gains(mprc_eso *o)
{
    const mprc_real omb = MPRC_R(1.0) - o->beta;
    o->l1 = MPRC_R(1.0) - o->beta * o->beta;
    o->l2 = omb * omb / o->ts_s;
}

/* l1, l2 and each active harmonic's lx, ly (eso.h: the characteristic polynomial at the roots of a(z)) */
static void gains(mprc_eso *o)
{
    const mprc_real omb = MPRC_R(1.0) - o->beta, omb_h = MPRC_R(1.0) - o->beta_h;
    mprc_real d1 = omb * omb, p1 = MPRC_R(1.0), sum = MPRC_R(0.0), n_act = MPRC_R(0.0);
    int j, k;
    for (k = 0; k < o->n_harm; ++k) {
        if (!o->active[k]) continue;
        n_act = n_act + MPRC_R(1.0);
        d1 = d1 * (omb_h * omb_h);                                  /* d(1) = (1 - beta)^2 prod (1 - beta_h)^2 */
        p1 = p1 * (o->cm1[k] * o->cm1[k] + o->sn[k] * o->sn[k]);    /* P(1) = prod |1 - p_k|^2 */
    }
    if (n_act == MPRC_R(0.0)) {
        gao_gains(o);
        return;
    }
    o->l2 = d1 / (o->ts_s * p1);
    for (k = 0; k < o->n_harm; ++k) {
        eso_cplx pk, num, b2, den, g;
        const mprc_real cm1 = o->cm1[k], sn = o->sn[k];
        if (!o->active[k]) continue;
        pk.re = MPRC_R(1.0) + cm1;
        pk.im = sn;
        /* d(p_k) = (p_k - beta)^2 prod_j (p_k - beta_h)^2 */
        num.re = omb + cm1;
        num.im = sn;
        num = cmul(num, num);
        b2.re = omb_h + cm1;
        b2.im = sn;
        b2 = cmul(b2, b2);
        for (j = 0; j < o->n_harm; ++j)
            if (o->active[j]) num = cmul(num, b2);
        /* Ts sin(w_k Ts) p_k (p_k - 1) prod_{j != k} (p_k - p_j)(p_k - conj p_j) */
        den.re = cm1;
        den.im = sn;
        den = cmul(pk, den);
        den.re = den.re * (o->ts_s * sn);
        den.im = den.im * (o->ts_s * sn);
        for (j = 0; j < o->n_harm; ++j) {
            eso_cplx u, v;
            if (j == k || !o->active[j]) continue;
            u.re = v.re = cm1 - o->cm1[j];
            u.im = sn - o->sn[j];
            v.im = sn + o->sn[j];
            den = cmul(den, cmul(u, v));
        }
        /* j lx - ly = G_k */
        g = cdiv(num, den);
        o->lx[k] = g.im;
        o->ly[k] = -g.re;
        sum = sum + (o->lx[k] - o->ly[k] * sn / (-cm1));
    }
    /* l1 = (d'(1) - (1 + K) d(1)) / P(1) - (Ts/2) sum_k (lx_k - ly_k sin / (1 - cos)),
     * d'(1) = d(1) (2 / (1 - beta) + 2 K / (1 - beta_h)) */
    o->l1 = (d1 * (MPRC_R(2.0) / omb + MPRC_R(2.0) * n_act / omb_h) - (MPRC_R(1.0) + n_act) * d1) / p1 -
            MPRC_R(0.5) * o->ts_s * sum;
    if (!isfinite(o->l1) || !isfinite(o->l2) || !isfinite(sum)) { /* beyond the precision (modes too close
        * for it): no harmonic, their estimates handed to z2, and Gao's gains */
        for (k = 0; k < o->n_harm; ++k) drop(o, k);
        gao_gains(o);
    }
}

void mprc_eso_tune(mprc_eso *o, const mprc_real *w_rad_s)
{
    int j, k;
    bool changed = false;
    for (k = 0; k < o->n_harm; ++k) changed = changed || !(w_rad_s[k] == o->w[k]);
    if (!changed) return;
    for (k = 0; k < o->n_harm; ++k) {
        const mprc_real w = w_rad_s[k];
        const mprc_real phi = w * o->ts_s;
        bool act = isfinite(w) && phi >= o->phi_min && phi <= MPRC_ESO_PI - o->phi_min;
        for (j = 0; j < k && act; ++j)
            if (o->active[j] && mprc_fabs(w - o->w[j]) * o->ts_s < o->phi_min) act = false;
        o->w[k] = w;
        if (act) {
            const mprc_rotation r = mprc_rotation_of(phi);
            o->active[k] = true;
            o->cm1[k] = r.cm1;
            o->sn[k] = r.sn;
        } else {
            drop(o, k);
        }
    }
    gains(o);
}

void mprc_eso_reset(mprc_eso *o)
{
    int k;
    o->z1 = o->z2 = MPRC_R(0.0);
    for (k = 0; k < MPRC_ESO_HARMONICS_MAX; ++k) {
        o->x[k] = o->y[k] = MPRC_R(0.0);
        o->w[k] = (mprc_real)NAN; /* no frequency yet: the next tune computes the gains */
        o->active[k] = false;
        o->cm1[k] = o->sn[k] = o->lx[k] = o->ly[k] = MPRC_R(0.0);
    }
    o->primed = false;
    gains(o); /* those of no active harmonic: Gao's */
}

mprc_real mprc_eso_estimate(const mprc_eso *o) { return mprc_eso_estimate_inline(o); }

mprc_real mprc_eso_step(mprc_eso *o, mprc_real y_rad_s, mprc_real u_prev_A)
{
    mprc_real p, e, f;
    int k;
    if (!o->primed) { /* z1[n] = y[n], z2[n] = 0, x = y = 0 */
        o->primed = true;
        o->z1 = y_rad_s;
        o->z2 = MPRC_R(0.0);
        for (k = 0; k < o->n_harm; ++k) o->x[k] = o->y[k] = MPRC_R(0.0);
        return MPRC_R(0.0);
    }
    /* p[n] = z1[n-1] + Ts (z2[n-1] + sum_k x_k[n-1] + b0 u[n-1]);  e[n] = y[n] - p[n] */
    f = mprc_eso_estimate_inline(o);
    p = o->z1 + o->ts_s * (f + o->b0 * u_prev_A);
    e = y_rad_s - p;
    /* x_k[n] = Re(e^{j w_k Ts} (x + j y)[n-1]) + lx_k e[n],  y_k[n] = Im(...) + ly_k e[n] */
    for (k = 0; k < o->n_harm; ++k) {
        mprc_real xr, yr;
        if (!o->active[k]) continue;
        xr = o->x[k] + (o->cm1[k] * o->x[k] - o->sn[k] * o->y[k]);
        yr = o->y[k] + (o->sn[k] * o->x[k] + o->cm1[k] * o->y[k]);
        o->x[k] = xr + o->lx[k] * e;
        o->y[k] = yr + o->ly[k] * e;
    }
    /* z1[n] = p[n] + l1 e[n];  z2[n] = z2[n-1] + l2 e[n] */
    o->z1 = p + o->l1 * e;
    o->z2 = o->z2 + o->l2 * e;
    return mprc_eso_estimate_inline(o);
}
