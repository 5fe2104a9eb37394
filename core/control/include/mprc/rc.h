/* Angle-domain plug-in repetitive control (RC) of a periodic disturbance, in the speed loop.
 *
 * A table of N bins holds one period of the correction in the disturbance's own angle phi in
 * [0, 2 pi): phi = order theta_m (mod 2 pi) for a mechanical-angle disturbance (cogging: order Nco),
 * or the high-speed rotor's angle (order 1, the unbalance). The table is read and written with
 * linear interpolation at the measured angle, so that it stays right while the speed varies and
 * through reversals (at rest it neither moves nor learns); its output is plugged into the speed
 * PI's error (e_PI = e + u_rc: the classic plug-in structure, whose loop from u_rc to the speed
 * is the complementary sensitivity T = C P / (1 + C P), about 1 well below the crossover).
 *
 * Time-domain prototype (Tomizuka, Tsao and Chew, "Analysis and synthesis of discrete-time
 * repetitive controllers", ASME JDSMC 1989; Kang and Longman, "The effect of interpolation on
 * stability and performance in repetitive control", AAS 05-327):
 *   u[k] = Q (u[k - P] + k_r e[k - P + m])     P: samples per period, m: phase lead [samples]
 * Angle-domain form, per period: T_{j+1}(phi) = T_j(phi) + k_r e_j(phi + m dphi) - (1 - q) T_j(phi),
 * i.e. the forgetting factor q (a zero-phase Q of gain q) and the learning gain k_r per period.
 * Per sample n, in bins: x[n] = phi[n] N / 2 pi (any x >= 0: the indices are taken mod N, so that
 * the servo gives x = order theta_m N / 2 pi with theta_m reduced once per sample for every table, the
 * order's reduction being the mask), dx[n] the bins moved since n - 1 (signed: the servo's angle
 * increment wrapped into [-pi, pi] times order N / 2 pi; mprc_rc_step's own x[n] - x[n-1] wrapped into
 * [-N/2, N/2]) and s = min(1, |dx|) the bins swept (so that each bin gets the per-period update once,
 * at any speed):
 *   read:   i = floor x,  f = x - i,  u[n] = T[i] + f (T[i+1] - T[i])
 *   write at xw = x - m dx,  j = floor xw,  g = xw - j,  b = s g,  a = s - b:
 *           T[j]   += a (k_r e[n] - (1 - q) T[j])
 *           T[j+1] += b (k_r e[n] - (1 - q) T[j+1])      (indices mod N: & (N - 1))
 * The read's x serves the write; no division, floor call or modulo per sample. The update is exact
 * while the angle moves less than one bin per sample (s < 1); beyond, bins are skipped
 * (mprc.analysis.alternatives reports it). Stability: mprc.analysis.alternatives.rc_check, on the
 * discrete loop (see there).
 * The table is caller-owned memory of N mprc_real; nothing allocates. */
#ifndef MPRC_RC_H
#define MPRC_RC_H

#include <stdbool.h>
#include "mprc/enums.h"
#include "mprc/real.h"

#define mprc_rc_init MPRC_SYMBOL(mprc_rc_init)
#define mprc_rc_reset MPRC_SYMBOL(mprc_rc_reset)
#define mprc_rc_step MPRC_SYMBOL(mprc_rc_step)

#ifdef __cplusplus
extern "C" {
#endif

/* Largest table (a power of two), and the most tables of a servo (a build may set its own). */
#ifndef MPRC_RC_BINS_MAX
#define MPRC_RC_BINS_MAX 512
#endif
#ifndef MPRC_RC_MAX
#define MPRC_RC_MAX 2
#endif
/* The limits mprc_rc_init and mprc_servo_init enforce: the smallest table, the largest learning gain
 * k_r [-], the largest phase lead |m| [speed samples] and the most periods per turn of a table's angle. */
#define MPRC_RC_BINS_MIN 4
#define MPRC_RC_GAIN_MAX 2
#define MPRC_RC_LEAD_MAX 64
#define MPRC_RC_ORDER_MAX 10000

/* One repetitive controller of the servo: its table's angle and period. */
typedef struct {
    mprc_angle angle;             /* MPRC_ANGLE_MECHANICAL (phi = order theta_m, mprc_servo_set_angle) or
                                     MPRC_ANGLE_EXTERNAL (phi = order phi_r, phi_r integrated from Omega) */
    int order;                    /* periods of the disturbance per turn of that angle, 1..MPRC_RC_ORDER_MAX */
    int n_bins;                   /* N, a power of two in [MPRC_RC_BINS_MIN, MPRC_RC_BINS_MAX] */
    mprc_real gain;               /* k_r, learning gain per period [-], in [0, MPRC_RC_GAIN_MAX] */
    mprc_real q;                  /* forgetting factor per period [-], in (0, 1] */
    mprc_real lead_samples;       /* m, phase lead [speed samples], in [-MPRC_RC_LEAD_MAX, MPRC_RC_LEAD_MAX] */
} mprc_rc_def;

typedef struct {
    int n_bins;            /* N */
    unsigned mask;         /* N - 1 */
    mprc_real bins_per_rad; /* N / 2 pi */
    mprc_real n_bins_r;    /* N as a mprc_real */
    mprc_real half_bins;   /* N / 2 */
    mprc_real gain;        /* k_r, learning gain per period [-] */
    mprc_real forget;      /* 1 - q */
    mprc_real lead;        /* m [samples] */
    mprc_real x_prev;      /* position of the last step, phi N / 2 pi [bins] */
    bool primed;           /* false after reset: the next step only reads */
} mprc_rc;

/* N a power of two in [MPRC_RC_BINS_MIN, MPRC_RC_BINS_MAX] (MPRC_ERR_PARAM), k_r in [0, MPRC_RC_GAIN_MAX]
 * and q in (0, 1] (MPRC_ERR_GAIN), m in [-MPRC_RC_LEAD_MAX, MPRC_RC_LEAD_MAX] samples (MPRC_ERR_PARAM);
 * nothing written on an error. The
 * caller resets its table with mprc_rc_reset. */
mprc_status mprc_rc_init(mprc_rc *rc, int n_bins, mprc_real gain, mprc_real q, mprc_real lead_samples);

/* Clear the table (rc->n_bins entries) and the angle memory. */
void mprc_rc_reset(mprc_rc *rc, mprc_real *table);

/* One speed sample at the disturbance angle phi [rad], in [0, 2 pi), and error e [rad/s];
 * learns when ``learn`` (the caller passes false while its output is limited). Returns u[n]. */
mprc_real mprc_rc_step(mprc_rc *rc, mprc_real *table, mprc_real phi_rad, mprc_real e, bool learn);

/* A periodic table's value at x = phi N / 2 pi in [0, N] (N = mask + 1, a power of two), linear
 * between the bins: i = floor x, f = x - i, T[i] + f (T[i+1] - T[i]), indices mod N. */
static inline mprc_real mprc_table_read_inline(const mprc_real *table, unsigned mask, mprc_real x)
{
    const int i0 = (int)x;
    const unsigned i = (unsigned)i0 & mask, i1 = (i + 1u) & mask;
    return table[i] + (x - (mprc_real)i0) * (table[i1] - table[i]);
}

/* The table update of one sample at x [bins] (the read's position, computed once for both; any x >= 0,
 * indices mod N), having moved dx [bins] since the last sample (signed, already wrapped: the caller
 * knows the angle's increment, mprc_rc_step and the servo compute it once per sample), error e [rad/s].
 * All in bins, so that nothing is multiplied by N / 2 pi again and no division or modulo is left:
 *   s = min(1, |dx|),  xw = x - m dx,  j = floor xw,  g = xw - j  (floor by truncation, one less below zero)
 *   b = s g,  a = s - b
 *   T[j mod N]     += a (k_r e - (1 - q) T[j mod N])
 *   T[j+1 mod N]   += b (k_r e - (1 - q) T[j+1 mod N])      (mod N: & (N - 1))
 * At rest (dx = 0) a = b = 0 and the table keeps its values. */
static inline void mprc_rc_update_inline(const mprc_rc *rc, mprc_real *table, mprc_real x, mprc_real dx, mprc_real e)
{
    const mprc_real s_abs = mprc_fabs(dx), s = s_abs < MPRC_R(1.0) ? s_abs : MPRC_R(1.0);
    const mprc_real ke = rc->gain * e, forget = rc->forget, xw = x - rc->lead * dx;
    const unsigned mask = rc->mask;
    int j0 = (int)xw;
    mprc_real g, a, b, t0, t1;
    unsigned j, j1;
    if (xw < (mprc_real)j0) j0 = j0 - 1;
    g = xw - (mprc_real)j0;
    j = (unsigned)j0 & mask;
    j1 = (j + 1u) & mask;
    b = s * g;
    a = s - b;
    t0 = table[j];
    t1 = table[j1];
    table[j] = t0 + a * (ke - forget * t0);
    table[j1] = t1 + b * (ke - forget * t1);
}

/* One sample: u[n] = T[i] + f (T[i+1] - T[i]) at x = phi N / 2 pi, then the update, having moved
 * dx = x[n] - x[n-1] wrapped into [-N/2, N/2] by adding or subtracting N (the step's own memory of x;
 * the servo uses its angles' increments instead). The first step after reset only reads. */
static inline mprc_real mprc_rc_step_inline(mprc_rc *rc, mprc_real *table, mprc_real phi, mprc_real e, bool learn)
{
    const mprc_real x = phi * rc->bins_per_rad;
    const mprc_real u = mprc_table_read_inline(table, rc->mask, x);
    mprc_real dx = x - rc->x_prev;
    if (!rc->primed) {
        rc->primed = true;
        rc->x_prev = x;
        return u;
    }
    rc->x_prev = x;
    if (mprc_fabs(dx) > rc->half_bins) dx = dx > MPRC_R(0.0) ? dx - rc->n_bins_r : dx + rc->n_bins_r;
    if (learn) mprc_rc_update_inline(rc, table, x, dx, e);
    return u;
}

#ifdef __cplusplus
}
#endif

#endif
