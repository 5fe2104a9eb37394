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

#ifdef __cplusplus
extern "C" {
#endif

/* Discretization of the continuous PI  C(s) = Kp + Ki/s, i.e. u(t) = Kp e(t) + Ki int e dt,
 * at period Ts, with x the integrator state [output unit]:
 *   MPRC_PI_BACKWARD  backward Euler (integrator updated, then output), C(z) = Kp + Ki Ts z/(z-1):
 *                       x[n] = x[n-1] + Ki Ts e[n];                  u[n] = Kp e[n] + x[n]
 *   MPRC_PI_FORWARD   forward Euler (output, then update), C(z) = Kp + Ki Ts /(z-1):
 *                       u[n] = Kp e[n] + x[n-1];                     x[n] = x[n-1] + Ki Ts e[n]
 *                     (sample for sample a backward-Euler PI with Kp - Ki Ts, up to rounding)
 *   MPRC_PI_TUSTIN    trapezoidal, C(z) = Kp + (Ki Ts / 2)(z+1)/(z-1):
 *                       x[n] = x[n-1] + Ki Ts (e[n] + e[n-1]) / 2;   u[n] = Kp e[n] + x[n]
 * The values are those of the configuration's current.form / speed.form (mprc.config). */
typedef enum {
    MPRC_PI_BACKWARD = 0,
    MPRC_PI_FORWARD = 1,
    MPRC_PI_TUSTIN = 2
} mprc_pi_form;

typedef struct {
    /* user parameters */
    mprc_real kp;      /* proportional gain [output unit / input unit] */
    mprc_real ki;      /* integral gain [output unit / (input unit s)] */
    mprc_real ts_s;    /* sampling period [s] */
    mprc_pi_form form; /* discretization (see above) */
    /* derived */
    mprc_real ki_ts;   /* ki * ts_s */
    /* state */
    mprc_real x;       /* integrator state [output unit] */
    mprc_real x_prev;  /* x before the last step, for mprc_pi_undo */
    mprc_real e_prev;  /* e[n-1] of the last step (Tustin only; 0 after reset) [input unit] */
} mprc_pi;

/* Set gains, period and form, clear the state. MPRC_ERR_GAIN, MPRC_ERR_PERIOD or MPRC_ERR_PARAM
 * (an unknown form) on bad input, and nothing is written. */
mprc_status mprc_pi_init(mprc_pi *pi, mprc_real kp, mprc_real ki, mprc_real ts_s, mprc_pi_form form);

/* True for the three forms above. */
static inline bool mprc_pi_form_valid(int form)
{
    return form == MPRC_PI_BACKWARD || form == MPRC_PI_FORWARD || form == MPRC_PI_TUSTIN;
}

/* Clear the integrator (and e[n-1]) only. */
void mprc_pi_reset(mprc_pi *pi);

/* Unlimited output for error e, with the integrator advanced in the PI's form.
 * The caller limits the sum of this and other parallel terms and, when the limit was
 * active and e pushed further into it, calls mprc_pi_undo to take the step back. */
mprc_real mprc_pi_step(mprc_pi *pi, mprc_real e);

/* The same, inline, for the controller's own sample loops (one body for both): the step of
 * each form, and the step in the PI's form. Backward Euler is tested first: the default form
 * pays one load and one predictable branch (servo.c takes one branch for both current axes). */
static inline mprc_real mprc_pi_step_backward_inline(mprc_pi *pi, mprc_real e)
{
    /* x[n] = x[n-1] + ki Ts e[n];  u[n] = kp e[n] + x[n] */
    pi->x_prev = pi->x;
    pi->x += pi->ki_ts * e;
    return pi->kp * e + pi->x;
}

static inline mprc_real mprc_pi_step_forward_inline(mprc_pi *pi, mprc_real e)
{
    /* u[n] = kp e[n] + x[n-1];  x[n] = x[n-1] + ki Ts e[n] */
    const mprc_real u = pi->kp * e + pi->x;
    pi->x_prev = pi->x;
    pi->x += pi->ki_ts * e;
    return u;
}

static inline mprc_real mprc_pi_step_tustin_inline(mprc_pi *pi, mprc_real e)
{
    /* x[n] = x[n-1] + ki Ts (e[n] + e[n-1]) / 2;  u[n] = kp e[n] + x[n] */
    pi->x_prev = pi->x;
    pi->x += pi->ki_ts * (MPRC_R(0.5) * (e + pi->e_prev));
    pi->e_prev = e;
    return pi->kp * e + pi->x;
}

static inline mprc_real mprc_pi_step_inline(mprc_pi *pi, mprc_real e)
{
    if (pi->form == MPRC_PI_BACKWARD) return mprc_pi_step_backward_inline(pi, e);
    if (pi->form == MPRC_PI_FORWARD) return mprc_pi_step_forward_inline(pi, e);
    return mprc_pi_step_tustin_inline(pi, e);
}

/* Anti-windup (conditional integration): x[n] = x[n-1], the step's integration is dropped.
 * e[n-1] stays the step's e[n] (Tustin): the next step integrates the next interval,
 * (e[n] + e[n+1]) / 2, which the undo did not touch. */
void mprc_pi_undo(mprc_pi *pi);

static inline void mprc_pi_undo_inline(mprc_pi *pi)
{
    /* x[n] = x[n-1] */
    pi->x = pi->x_prev;
}

#ifdef __cplusplus
}
#endif

#endif
