/* Discrete PI controller with output limit and conditional-integration anti-windup. */
#ifndef MPRC_PI_H
#define MPRC_PI_H

#include <stdbool.h>
#include "mprc/real.h"

/* link names carry the precision (MPRC_SYMBOL in mprc/real.h) */
#define mprc_pi_init MPRC_SYMBOL(mprc_pi_init)
#define mprc_pi_reset MPRC_SYMBOL(mprc_pi_reset)
#define mprc_pi_step MPRC_SYMBOL(mprc_pi_step)
#define mprc_pi_undo MPRC_SYMBOL(mprc_pi_undo)

typedef struct {
    /* user parameters */
    mprc_real kp;      /* proportional gain [output unit / input unit] */
    mprc_real ki;      /* integral gain [output unit / (input unit s)] */
    mprc_real ts;      /* sampling period [s] */
    /* derived */
    mprc_real ki_ts;   /* ki * ts */
    /* state */
    mprc_real x;       /* integrator state [output unit] */
    mprc_real x_prev;  /* x before the last step, for mprc_pi_undo */
} mprc_pi;

/* Set gains and period, clear the state. Returns MPRC_ERR_GAIN or MPRC_ERR_PERIOD on bad input. */
mprc_status mprc_pi_init(mprc_pi *pi, mprc_real kp, mprc_real ki, mprc_real ts);

/* Clear the integrator only. */
void mprc_pi_reset(mprc_pi *pi);

/* Unlimited output for error e, with the integrator advanced (backward Euler):
 *   continuous  u(t) = kp e(t) + ki int e dt
 *   discrete    x[n] = x[n-1] + ki Ts e[n];   u[n] = kp e[n] + x[n]
 * The caller limits the sum of this and other parallel terms and, when the limit was
 * active and e pushed further into it, calls mprc_pi_undo to take the step back. */
mprc_real mprc_pi_step(mprc_pi *pi, mprc_real e);

/* The same, inline, for the controller's own sample loops (one body for both). */
static inline mprc_real mprc_pi_step_inline(mprc_pi *pi, mprc_real e)
{
    /* x[n] = x[n-1] + ki Ts e[n];  u[n] = kp e[n] + x[n] */
    pi->x_prev = pi->x;
    pi->x += pi->ki_ts * e;
    return pi->kp * e + pi->x;
}

/* Anti-windup (conditional integration): x[n] = x[n-1]. */
void mprc_pi_undo(mprc_pi *pi);

static inline void mprc_pi_undo_inline(mprc_pi *pi)
{
    /* x[n] = x[n-1] */
    pi->x = pi->x_prev;
}

#endif
