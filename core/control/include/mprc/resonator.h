/* Phase-shift resonator (eq. 12 of the paper) with exact discrete poles, and phase schedules.
 *
 * Continuous form:  U(s)/E(s) = eps (s cos th - w0 sin th) / (s^2 + w0^2)
 * It is the real part of a complex integrator rotating at w0:
 *     dz/dt = j w0 z + eps e^{j th} e,    u = Re z
 * Discretization: impulse invariance of that complex pole, which puts the discrete poles
 * exactly at exp(+-j w0 Ts) for every w0 Ts < pi (no frequency warping, unlike plain Tustin):
 *     z[n] = e^{j w0 Ts} z[n-1] + Ts eps f e^{j th} e[n],    u[n] = f Re z[n]
 * i.e. U(z)/E(z) = eps Ts [cos th - cos(th - w0 Ts) z^-1] / (1 - 2 cos(w0 Ts) z^-1 + z^-2)
 * for a constant phase and fade f = 1. The phase enters at the input, so w0, th, eps and f
 * may change at every sample without a bump in u: the stored state keeps its output.
 * (The servo's 6p omega speed resonator is tuned with f = 1 and its low-speed weight in eps,
 * and with a signed, possibly decaying rotation: see servo.c, tune.)
 *
 * Why the rotation (coupled) form and not a biquad: with a1 = -2 cos(w0 Ts) in float32 the
 * pole angle is lost at small w0 Ts (cos rounds to 1). Here the rotation is applied as an
 * increment, z + (e^{j w0 Ts} - 1) z, with cos(w0 Ts) - 1 = -2 sin^2(w0 Ts / 2) computed from
 * the half angle, so both the angle and the radius of the pole are kept to float32 precision
 * down to w0 Ts = 1e-4.
 *
 * Cost per sample: 6 multiplies and 6 additions (2 multiplies for the input term,
 * 4 for the rotation), plus 1 multiply for the fade at the output; 2 more multiplies
 * and an addition while the anti-windup hold is active. */
#ifndef MPRC_RESONATOR_H
#define MPRC_RESONATOR_H

#include <stdbool.h>
#include "mprc/real.h"

/* link names carry the precision (MPRC_SYMBOL in mprc/real.h) */
#define mprc_rotation_of MPRC_SYMBOL(mprc_rotation_of)
#define mprc_rotation_double MPRC_SYMBOL(mprc_rotation_double)
#define mprc_rotation_compose MPRC_SYMBOL(mprc_rotation_compose)
#define mprc_rotation_power MPRC_SYMBOL(mprc_rotation_power)
#define mprc_schedule_check MPRC_SYMBOL(mprc_schedule_check)
#define mprc_schedule_eval MPRC_SYMBOL(mprc_schedule_eval)
#define mprc_schedule_eval_near MPRC_SYMBOL(mprc_schedule_eval_near)
#define mprc_rotation_of_series MPRC_SYMBOL(mprc_rotation_of_series)
#define mprc_resonator_reset MPRC_SYMBOL(mprc_resonator_reset)
#define mprc_resonator_tune MPRC_SYMBOL(mprc_resonator_tune)
#define mprc_resonator_tune_cs MPRC_SYMBOL(mprc_resonator_tune_cs)
#define mprc_resonator_step MPRC_SYMBOL(mprc_resonator_step)

#ifdef __cplusplus
extern "C" {
#endif

/* Capacity of a phase schedule (a build may set its own). */
#ifndef MPRC_SCHEDULE_MAX
#define MPRC_SCHEDULE_MAX 48
#endif

/* Rotation by one sample of the resonant frequency: e^{j w0 Ts} = (1 + cm1) + j sn. */
typedef struct {
    mprc_real cm1;   /* cos(w0 Ts) - 1 */
    mprc_real sn;    /* sin(w0 Ts) */
} mprc_rotation;

typedef struct {
    /* coefficients, set by mprc_resonator_tune */
    mprc_rotation rot;
    mprc_real gc;    /* Ts eps f cos(th) [output unit / input unit] */
    mprc_real gs;    /* Ts eps f sin(th) */
    mprc_real fade;  /* f, output weight in [0, 1] */
    /* state: z = x + j y [output unit] */
    mprc_real x;
    mprc_real y;
} mprc_resonator;

/* Phase schedule theta(w0): a table over the resonant frequency.
 * Piecewise constant: theta[i] for w[i] <= w0 < w[i+1], theta[0] below w[0], theta[n-1] above.
 * Interpolated: linear between points, clamped at the ends. */
typedef struct {
    int n;                                /* points used, 1..MPRC_SCHEDULE_MAX */
    bool interpolate;                     /* false: piecewise constant, true: linear */
    mprc_real w_rad_s[MPRC_SCHEDULE_MAX]; /* resonant frequencies, strictly increasing [rad/s] */
    mprc_real theta_rad[MPRC_SCHEDULE_MAX];
} mprc_schedule;

/* Rotation for the angle phi = w0 Ts [rad], from one sin/cos of phi/2. */
mprc_rotation mprc_rotation_of(mprc_real phi_rad);

/* Rotation by twice the angle of r, without trigonometry:
 * cos 2a - 1 = 2 (cos a - 1)(cos a + 1),  sin 2a = 2 sin a cos a. */
mprc_rotation mprc_rotation_double(mprc_rotation r);

/* Rotation by the sum of the angles of a and b, without trigonometry:
 * e^{j(a+b)} - 1 = (1 + ca)(1 + cb) - sa sb - 1 + j (sa (1 + cb) + sb (1 + ca)), with c = cos - 1. */
mprc_rotation mprc_rotation_compose(mprc_rotation a, mprc_rotation b);

/* Rotation by n times the angle of r (n >= 1), by repeated squaring (mprc_rotation_double) and
 * composing: about 2 log2(n) steps, the angle's relative error growing like n ulp. */
mprc_rotation mprc_rotation_power(mprc_rotation r, int n);

/* MPRC_OK, or MPRC_ERR_SCHEDULE when n is out of 1..MPRC_SCHEDULE_MAX, a value is not
 * finite or the frequencies are not strictly increasing. */
mprc_status mprc_schedule_check(const mprc_schedule *s);

/* theta(w0) [rad]. */
mprc_real mprc_schedule_eval(const mprc_schedule *s, mprc_real w_rad_s);

/* The same, and in *near the index of the table point whose theta is nearest in the table's order
 * (the segment's end nearer to w0; the end point outside the table; the point itself when piecewise
 * constant), so that theta - theta_rad[*near] is at most half a segment's change. */
mprc_real mprc_schedule_eval_near(const mprc_schedule *s, mprc_real w_rad_s, int *near);

/* The bodies of mprc_rotation_double, _compose, _power and mprc_schedule_eval_near, inline, for the
 * servo's retune (one body each: those functions call them; inlined, the retune keeps its values in
 * registers instead of spilling them around a call). */
static inline mprc_rotation mprc_rotation_double_inline(mprc_rotation r)
{
    mprc_rotation d;
    d.cm1 = MPRC_R(2.0) * r.cm1 * (r.cm1 + MPRC_R(2.0));
    d.sn = MPRC_R(2.0) * r.sn * (r.cm1 + MPRC_R(1.0));
    return d;
}

static inline mprc_rotation mprc_rotation_compose_inline(mprc_rotation a, mprc_rotation b)
{
    mprc_rotation c;
    c.cm1 = a.cm1 + b.cm1 + (a.cm1 * b.cm1 - a.sn * b.sn);
    c.sn = a.sn + b.sn + (a.sn * b.cm1 + a.cm1 * b.sn);
    return c;
}

static inline mprc_rotation mprc_rotation_power_inline(mprc_rotation r, int n)
{
    /* binary powering: acc = r^(bits of n seen), sq = r^(2^k); n = 2 gives mprc_rotation_double(r) */
    mprc_rotation acc = r, sq = r;
    bool have = false;
    while (n > 0) {
        if (n & 1) {
            acc = have ? mprc_rotation_compose_inline(acc, sq) : sq;
            have = true;
        }
        n >>= 1;
        if (n > 0) sq = mprc_rotation_double_inline(sq);
    }
    return acc;
}

static inline mprc_real mprc_schedule_eval_near_inline(const mprc_schedule *s, mprc_real w, int *near)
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

/* Rotation for the angle phi [rad] without libm: the Taylor series of sin and cos - 1 to the 7th and
 * 8th order at phi / 2^k with |phi / 2^k| <= 1/16 (truncation below 5e-17 relative), doubled k times
 * (mprc_rotation_double). For the phase's change within a schedule segment at a retune. */
mprc_rotation mprc_rotation_of_series(mprc_real phi_rad);

/* Clear the state (coefficients stay). */
void mprc_resonator_reset(mprc_resonator *r);

/* Set the coefficients for rotation rot, phase theta [rad], gain eps, period ts_s [s] and
 * fade f in [0, 1]. Costs one sin/cos of theta: call it when the frequency or phase changes
 * (at the speed-loop rate), not necessarily every sample. */
void mprc_resonator_tune(mprc_resonator *r, mprc_rotation rot, mprc_real theta_rad,
                         mprc_real eps, mprc_real ts_s, mprc_real fade);

/* The same with cos(theta) and sin(theta) given (no trigonometry: the servo keeps them with the
 * phase they belong to). */
void mprc_resonator_tune_cs(mprc_resonator *r, mprc_rotation rot, mprc_real cos_theta, mprc_real sin_theta,
                            mprc_real eps, mprc_real ts_s, mprc_real fade);

/* mprc_resonator_tune_cs, inline, for the servo's retune (one body for both). */
static inline void mprc_resonator_tune_cs_inline(mprc_resonator *r, mprc_rotation rot, mprc_real cos_theta,
                                                 mprc_real sin_theta, mprc_real eps, mprc_real ts_s, mprc_real fade)
{
    const mprc_real g = ts_s * eps * fade;
    r->rot = rot;
    r->gc = g * cos_theta;
    r->gs = g * sin_theta;
    r->fade = fade;
}

/* One sample: returns u[n] for the error e[n].
 * hold: the output this resonator feeds was saturated at the last sample; then the input
 * term is taken only if it does not grow |z| (anti-windup: the state stops growing). */
mprc_real mprc_resonator_step(mprc_resonator *r, mprc_real e, bool hold);

/* The state update of one sample, on the coefficients and state of a resonator wherever they are
 * stored (an mprc_resonator, or one lane of the servo's structure-of-arrays bank, mprc/servo.h):
 *   z[n] = e^{j w0 Ts} z[n-1] + (gc + j gs) e[n],  z = x + j y,  e^{j w0 Ts} = (1 + cm1) + j sn,
 * the input term dropped when hold is set and it would grow |z| (anti-windup). One body for every
 * resonator step; inlined with hold a constant, the test goes away. */
static inline void mprc_resonator_advance(mprc_real cm1, mprc_real sn, mprc_real gc, mprc_real gs,
                                          mprc_real *x, mprc_real *y, mprc_real e, bool hold)
{
    /* rotated state: e^{j w0 Ts} z[n-1] = z + (cm1 z + j sn z) */
    const mprc_real xr = *x + (cm1 * *x - sn * *y);
    const mprc_real yr = *y + (sn * *x + cm1 * *y);
    /* input term: Ts eps f e^{j th} e[n] */
    const mprc_real dx = gc * e;
    const mprc_real dy = gs * e;
    if (hold && (xr * dx + yr * dy) > MPRC_R(0.0)) {
        *x = xr; /* saturated: do not let |z| grow */
        *y = yr;
    } else {
        *x = xr + dx;
        *y = yr + dy;
    }
}

/* mprc_resonator_step, inline, for the controller's own sample loops (one body for both). */
static inline mprc_real mprc_resonator_step_inline(mprc_resonator *r, mprc_real e, bool hold)
{
    mprc_resonator_advance(r->rot.cm1, r->rot.sn, r->gc, r->gs, &r->x, &r->y, e, hold);
    return r->fade * r->x;
}

#ifdef __cplusplus
}
#endif

#endif
