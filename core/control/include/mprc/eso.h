/* Extended state observer (ESO) of the lumped disturbance in the speed loop, optionally with
 * resonant terms: harmonic-oscillator states at known frequencies (an internal-model ESO), and
 * the current command's compensation by its estimate (active disturbance rejection).
 *
 * Model (first order, the gimbal's mechanics as the speed loop sees it):
 *   d omega / dt = b0 iq + f,     b0 = K_T / J [rad/s^2 per A],
 *   f = -(T_d + T_friction) / J + (model error) [rad/s^2], the "lumped" disturbance, modelled as
 *   f = d0 + sum_k c_k:  dd0/dt = 0 (the "extended" state of Gao's ESO) and, for each harmonic k
 *   at a known frequency w_k [rad/s], d/dt (c_k, s_k) = w_k (-s_k, c_k) (a sinusoid of any
 *   amplitude and phase; Pan and Wang, "Internal model based active disturbance rejection
 *   control", arXiv:1603.03734, 2016; the resonant / generalized ESO of the CMG gimbal servos, e.g.
 *   Lu and Wu, Actuators 14(4) 196, 2025, with resonant terms in the controller beside the observer).
 * Continuous ESO: dz/dt = A z + B u + L (y - z1), every pole of the estimation error at -w_o
 *   (Gao, "Scaling and bandwidth-parameterization based controller tuning", ACC 2003; without
 *   harmonics l1 = 2 w_o, l2 = w_o^2).
 * Discretization: Euler prediction of omega over the speed period Ts, the exact rotation
 *   R_k = e^{j w_k Ts} of each harmonic, and a correction by the newest measurement (the "current"
 *   discrete ESO of Miklosovic, Radke and Gao, "Discrete implementation and generalization of the
 *   extended state observer", ACC 2006). Difference equation (u[n-1]: the command of the last period):
 *     p[n]   = z1[n-1] + Ts (z2[n-1] + sum_k x_k[n-1] + b0 u[n-1])     prediction of omega at t_n
 *     (xr_k, yr_k) = R_k (x_k[n-1], y_k[n-1])                             each harmonic turned by w_k Ts
 *     e[n]   = y[n] - p[n]
 *     z1[n]  = p[n] + l1 e[n],  z2[n] = z2[n-1] + l2 e[n],
 *     x_k[n] = xr_k + lx_k e[n],  y_k[n] = yr_k + ly_k e[n]
 *   and the estimate f^[n] = z2[n] + sum_k x_k[n] [rad/s^2].
 * Gains: the estimation error obeys err[n] = (I - L C) A err[n-1]; its characteristic polynomial
 *   a(z) (1 + C A (zI - A)^-1 L), a(z) = (z - 1)^2 P(z), P = prod_k q_k, q_k = z^2 - 2 cos(w_k Ts) z + 1,
 *   is set to d(z) = (z - beta)^2 prod_k (z - beta_h)^2, beta = exp(-w_o Ts), beta_h = exp(-w_h Ts)
 *   (w_h: the harmonics' bandwidth, the rate at which each harmonic's estimate converges).
 *   Evaluated at the roots of a(z) it gives each gain in closed form (no linear solve):
 *     at p_k = e^{j w_k Ts}:  j lx_k - ly_k = G_k = d(p_k) / (Ts sin(w_k Ts) p_k (p_k - 1) P_k(p_k)),
 *                             P_k = prod_{j != k} q_j
 *     at z = 1:               l2 = d(1) / (Ts P(1)),  P(1) = prod_k |1 - p_k|^2
 *     d/dz at z = 1:          l1 = (d'(1) - (1 + K) d(1)) / P(1) - (Ts / 2) sum_k (lx_k - ly_k sin / (1 - cos))
 *   (q_k'(1) = q_k(1), so P'(1) = K P(1)); without harmonics l1 = 1 - beta^2, l2 = (1 - beta)^2 / Ts.
 * A harmonic is active while w_k is at least w_min from 0, from the Nyquist frequency and from every
 * active harmonic before it (where two modes meet the observer cannot tell them apart and its gains
 * grow without bound); the gains are those of the active ones. A harmonic that turns inactive hands
 * its estimate x_k to z2 (f^ unchanged: no bump); one that turns active starts from zero.
 * The compensated command is u = u_law - f^ / b0 (mprc_servo). The first step after a reset starts the
 * estimate at z1 = y, z2 = 0, x = y = 0 (no correction jump). Nothing allocates; the struct is
 * caller-owned. */
#ifndef MPRC_ESO_H
#define MPRC_ESO_H

#include <stdbool.h>
#include "mprc/enums.h"
#include "mprc/real.h"

#define mprc_eso_init MPRC_SYMBOL(mprc_eso_init)
#define mprc_eso_init_harmonics MPRC_SYMBOL(mprc_eso_init_harmonics)
#define mprc_eso_reset MPRC_SYMBOL(mprc_eso_reset)
#define mprc_eso_tune MPRC_SYMBOL(mprc_eso_tune)
#define mprc_eso_step MPRC_SYMBOL(mprc_eso_step)
#define mprc_eso_estimate MPRC_SYMBOL(mprc_eso_estimate)

#ifdef __cplusplus
extern "C" {
#endif

/* Capacity: harmonics of one observer (states 2 + 2 MPRC_ESO_HARMONICS_MAX; a build may set its own). */
#ifndef MPRC_ESO_HARMONICS_MAX
#define MPRC_ESO_HARMONICS_MAX 4
#endif
/* The limits of the observer's parameters: w Ts below MPRC_ESO_BANDWIDTH_TS_MAX for its bandwidths w
 * (w_o and w_h), and a harmonic's order at most MPRC_ESO_ORDER_MAX. */
#define MPRC_ESO_BANDWIDTH_TS_MAX 20
#define MPRC_ESO_ORDER_MAX 100000

/* One harmonic of the observer's disturbance model in mprc_eso_params: at order times the speed of
 * its angle (mprc/enums.h: electrical order p |omega|, mechanical order |omega|, external order |Omega|). */
typedef struct {
    mprc_angle angle;           /* MPRC_ANGLE_ELECTRICAL, _MECHANICAL or _EXTERNAL */
    int order;                  /* 1..MPRC_ESO_ORDER_MAX */
} mprc_eso_harmonic;

/* The observer's parameters in mprc_servo_params. */
typedef struct {
    bool on;                    /* true: the observer runs from init and compensates iq_ref while the speed
                                   compensation is on (mprc_servo_enable); false: none */
    mprc_real bandwidth_rad_s;  /* w_o, the poles of z1, z2's estimation error [rad/s], > 0 and
                                   w_o Ts < MPRC_ESO_BANDWIDTH_TS_MAX (on) */
    mprc_real b0_rad_s2_per_A;  /* b0 = K_T / J of the controller's model [rad/s^2 per A], > 0 (on) */
    mprc_real gain_As_per_rad;  /* k_c = w_c / b0, the ADRC law's gain u = k_c e - f^/b0 in place of the
                                   speed PI once switched on [A s/rad], >= 0; 0: the ESO beside the PI */
    int n_harmonics;            /* harmonics used, 0..MPRC_ESO_HARMONICS_MAX */
    mprc_eso_harmonic harmonic[MPRC_ESO_HARMONICS_MAX];
    mprc_real harmonic_bandwidth_rad_s; /* w_h, the poles of each harmonic's estimation error [rad/s],
                                           > 0 and w_h Ts < MPRC_ESO_BANDWIDTH_TS_MAX (when n_harmonics > 0) */
    mprc_real harmonic_min_rad_s;       /* w_min, see above [rad/s], > 0 (when n_harmonics > 0) */
} mprc_eso_params;

typedef struct {
    /* user parameters */
    mprc_real ts_s;    /* period [s] */
    mprc_real b0;      /* b0 [rad/s^2 per A] */
    mprc_real beta;    /* exp(-w_o Ts) */
    mprc_real beta_h;  /* exp(-w_h Ts) */
    mprc_real phi_min; /* w_min Ts [rad] */
    int n_harm;        /* harmonics configured */
    /* derived */
    mprc_real l1;      /* [-] */
    mprc_real l2;      /* [1/s] */
    mprc_real inv_b0;  /* 1 / b0 [A s^2/rad] */
    mprc_real w[MPRC_ESO_HARMONICS_MAX];        /* each harmonic's frequency of the last tune [rad/s] (NaN: none) */
    bool active[MPRC_ESO_HARMONICS_MAX];
    mprc_real cm1[MPRC_ESO_HARMONICS_MAX], sn[MPRC_ESO_HARMONICS_MAX]; /* cos(w Ts) - 1, sin(w Ts) */
    mprc_real lx[MPRC_ESO_HARMONICS_MAX], ly[MPRC_ESO_HARMONICS_MAX];   /* [1/s] */
    /* state */
    mprc_real z1;      /* estimated speed [rad/s] */
    mprc_real z2;      /* estimated constant part d0 of f [rad/s^2] */
    mprc_real x[MPRC_ESO_HARMONICS_MAX], y[MPRC_ESO_HARMONICS_MAX]; /* each harmonic (c_k, s_k) [rad/s^2] */
    bool primed;       /* false after reset: the next step starts the estimate */
} mprc_eso;

/* Derive the gains from w_o [rad/s], b0 [rad/s^2 per A] and Ts [s], no harmonics, and reset.
 * MPRC_ERR_PERIOD (Ts), MPRC_ERR_GAIN (w_o not in (0, MPRC_ESO_BANDWIDTH_TS_MAX/Ts), b0 not > 0 or not finite); nothing
 * written then. */
mprc_status mprc_eso_init(mprc_eso *o, mprc_real bandwidth_rad_s, mprc_real b0_rad_s2_per_A, mprc_real ts_s);

/* After mprc_eso_init: n harmonics (0..MPRC_ESO_HARMONICS_MAX, else MPRC_ERR_PARAM), their bandwidth
 * w_h [rad/s] and w_min [rad/s] (MPRC_ERR_GAIN: w_h not in (0, MPRC_ESO_BANDWIDTH_TS_MAX/Ts), w_min not finite
 * and > 0), all
 * inactive until mprc_eso_tune gives their frequencies; resets. Nothing written on an error. */
mprc_status mprc_eso_init_harmonics(mprc_eso *o, int n, mprc_real harmonic_bandwidth_rad_s,
                                    mprc_real harmonic_min_rad_s);

/* Clear the estimate (the harmonics' frequencies are forgotten too); the next step starts it from
 * its measurement. */
void mprc_eso_reset(mprc_eso *o);

/* The harmonics' frequencies w_rad_s[0..n-1] [rad/s] (any values: one that is not finite or not in
 * the active range is inactive), and the gains of the active set; computed only when a frequency
 * changed. */
void mprc_eso_tune(mprc_eso *o, const mprc_real *w_rad_s);

/* One period: the measured speed y[n] [rad/s] and the command u[n-1] [A] applied since the last
 * step; returns f^[n], the estimated lumped disturbance [rad/s^2]. */
mprc_real mprc_eso_step(mprc_eso *o, mprc_real y_rad_s, mprc_real u_prev_A);

/* f^ = z2 + sum_k x_k, the present estimate [rad/s^2]. */
mprc_real mprc_eso_estimate(const mprc_eso *o);

static inline mprc_real mprc_eso_estimate_inline(const mprc_eso *o)
{
    mprc_real f = o->z2;
    int k;
    for (k = 0; k < o->n_harm; ++k)
        if (o->active[k]) f = f + o->x[k];
    return f;
}

#ifdef __cplusplus
}
#endif

#endif
