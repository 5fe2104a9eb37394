/* Extended state observer (ESO) of the lumped disturbance in the speed loop, and the current
 * command's compensation by its estimate (active disturbance rejection around the speed PI).
 *
 * Model (first order, the gimbal's mechanics as the speed loop sees it):
 *   d omega / dt = b0 iq + f,     b0 = K_T / J [rad/s^2 per A],
 *   f = -(T_d + T_friction) / J + (model error) [rad/s^2], the "lumped" disturbance, taken as a
 *   state of its own (df/dt = 0 in the observer's model: an "extended" state).
 * Continuous ESO (Gao, "Scaling and bandwidth-parameterization based controller tuning", ACC 2003):
 *   dz1/dt = z2 + b0 u + l1 (y - z1),  dz2/dt = l2 (y - z1),  l1 = 2 w_o, l2 = w_o^2 (both poles -w_o).
 * Discretization: Euler prediction over the speed period Ts with a correction by the newest
 * measurement (the "current" discrete ESO of Miklosovic, Radke and Gao, "Discrete implementation
 * and generalization of the extended state observer", ACC 2006), the gains placing both poles of
 * the estimation error at z = beta = exp(-w_o Ts) exactly. With A = [1 Ts; 0 1], C = [1 0] the
 * error matrix (I - L C) A has det 1 - l1 and trace 2 - l1 - l2 Ts, so
 *   l1 = 1 - beta^2,   l2 = (1 - beta)^2 / Ts.
 * Difference equation (u[n-1]: the current command applied over the last period):
 *   p[n]  = z1[n-1] + Ts (z2[n-1] + b0 u[n-1])      prediction of omega at t_n
 *   e[n]  = y[n] - p[n]
 *   z1[n] = p[n] + l1 e[n],   z2[n] = z2[n-1] + l2 e[n]
 * The compensated command is u = u_PI - z2 / b0 (mprc_servo adds the term when eso.on is set).
 * The first step after a reset starts the estimate at z1 = y, z2 = 0 (no correction jump).
 * Nothing allocates; the struct is caller-owned. */
#ifndef MPRC_ESO_H
#define MPRC_ESO_H

#include <stdbool.h>
#include "mprc/real.h"

#define mprc_eso_init MPRC_SYMBOL(mprc_eso_init)
#define mprc_eso_reset MPRC_SYMBOL(mprc_eso_reset)
#define mprc_eso_step MPRC_SYMBOL(mprc_eso_step)

/* The observer's parameters in mprc_servo_params. */
typedef struct {
    int on;                     /* 1: the ESO compensates iq_ref while the speed compensation is on; 0: none */
    mprc_real bandwidth_rad_s;  /* w_o, both poles of the estimation error [rad/s], > 0 and w_o Ts < 20 (on) */
    mprc_real b0_rad_s2_per_A;  /* b0 = K_T / J of the controller's model [rad/s^2 per A], > 0 (on) */
} mprc_eso_params;

typedef struct {
    /* user parameters */
    mprc_real ts;      /* period [s] */
    mprc_real b0;      /* b0 [rad/s^2 per A] */
    /* derived */
    mprc_real l1;      /* 1 - beta^2 */
    mprc_real l2;      /* (1 - beta)^2 / Ts [1/s] */
    mprc_real inv_b0;  /* 1 / b0 [A s^2/rad] */
    /* state */
    mprc_real z1;      /* estimated speed [rad/s] */
    mprc_real z2;      /* estimated lumped disturbance f [rad/s^2] */
    bool primed;       /* false after reset: the next step starts the estimate */
} mprc_eso;

/* Derive the gains from w_o [rad/s], b0 [rad/s^2 per A] and Ts [s] and reset. MPRC_ERR_PERIOD
 * (Ts), MPRC_ERR_GAIN (w_o not in (0, 20/Ts), b0 not > 0 or not finite); nothing written then. */
mprc_status mprc_eso_init(mprc_eso *o, mprc_real bandwidth_rad_s, mprc_real b0_rad_s2_per_A, mprc_real ts_s);

/* Clear the estimate; the next step starts it from its measurement. */
void mprc_eso_reset(mprc_eso *o);

/* One period: the measured speed y[n] [rad/s] and the command u[n-1] [A] applied since the last
 * step; returns z2[n], the estimated lumped disturbance [rad/s^2]. */
mprc_real mprc_eso_step(mprc_eso *o, mprc_real y_rad_s, mprc_real u_prev_A);

static inline mprc_real mprc_eso_step_inline(mprc_eso *o, mprc_real y, mprc_real u_prev)
{
    mprc_real p, e;
    if (!o->primed) { /* z1[n] = y[n], z2[n] = 0 */
        o->primed = true;
        o->z1 = y;
        o->z2 = MPRC_R(0.0);
        return o->z2;
    }
    /* p[n] = z1[n-1] + Ts (z2[n-1] + b0 u[n-1]);  e[n] = y[n] - p[n] */
    p = o->z1 + o->ts * (o->z2 + o->b0 * u_prev);
    e = y - p;
    /* z1[n] = p[n] + l1 e[n];  z2[n] = z2[n-1] + l2 e[n] */
    o->z1 = p + o->l1 * e;
    o->z2 = o->z2 + o->l2 * e;
    return o->z2;
}

#endif
