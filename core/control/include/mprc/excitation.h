/* Excitation signals for measuring a loop's frequency response: stepped sine, logarithmic chirp,
 * PRBS and multisine, one sample per call, no allocation.
 *
 * Signals (A = amplitude, w1, w2 = f_low_rad_s, f_high_rad_s, T = duration_s, Ts = ts_s, n = sample):
 *   STEPPED_SINE  A sin(w_i (n - n_i) Ts) on step i, w_i = w1 10^(i / points_per_decade) for every
 *                 w_i <= w2 (1 + 1e-6), each step settle_periods + dwell_periods periods of w_i long
 *                 (rounded up to whole samples), starting at phase 0; after the last step: 0 (the steps
 *                 must fit in T). The settle periods let the loop reach its steady state (the form of
 *                 ODrive's tuning mode); a reader uses the dwell periods.
 *   CHIRP         A sin(phi[n]), phi[n+1] = phi[n] + w(n Ts) Ts, w(t) = w1 (w2 / w1)^(t / T): the
 *                 instantaneous frequency log-linear in time, from w1 at t = 0 to w2 at t = T.
 *   PRBS          +A or -A (peak = RMS = A): the output bit of a maximal-length LFSR of prbs_order bits
 *                 (2..31, period 2^order - 1 clocks), clocked every prbs_divider samples. Its power is
 *                 that of sinc^2 with the first null at the clock, w_c = 2 pi / (prbs_divider Ts) (90 % of
 *                 it below w_c), in lines spaced w_c / (2^order - 1). f_low_rad_s, f_high_rad_s unused.
 *   MULTISINE     (A / n_lines) sum_k sin(w_k n Ts + phi_k), k = 0..n_lines-1, w_k = w1 (w2 / w1)^(k / (n_lines - 1))
 *                 (w1 alone for one line), Schroeder phases phi_k = -pi k (k + 1) / n_lines: the peak is
 *                 at most A (each line A / n_lines).
 * Every kind lasts round(T / Ts) samples and is 0 after them (so 0 outside 0 <= n Ts < T).
 *
 * Phase: an unsigned 32-bit accumulator in units of 2^-32 turn, its increment round(w Ts 2^32 / 2 pi)
 * (a resolution of 2^-32 turn per sample: 4.7e-6 Hz at 20 kHz). It wraps at a turn by itself, so the
 * angle is kept in [0, 2 pi) without rounding: the phase of a sine of constant frequency has no error
 * growing with time in float or double (a float angle summed sample by sample would lose 2^-24 of
 * 2 pi a sample: 0.3 rad after 60 s at 20 kHz). sin/cos through mprc_sincos (mprc/trig.h) of the angle
 * in [-pi, pi), so float and double give the same signal on every target up to the angle's rounding to
 * mprc_real. The chirp's increment is recomputed each sample from w(n Ts) (mprc_exp of an exact n), not
 * multiplied up, so its error does not accumulate either.
 *
 * Cost per sample: stepped sine and chirp one mprc_sincos (the chirp also one mprc_exp); PRBS a shift
 * and a parity of the register; multisine n_lines mprc_sincos. */
#ifndef MPRC_EXCITATION_H
#define MPRC_EXCITATION_H

#include <stdint.h>
#include "mprc/real.h"

/* link names carry the precision (MPRC_SYMBOL in mprc/real.h) */
#define mprc_excitation_init MPRC_SYMBOL(mprc_excitation_init)
#define mprc_excitation_reset MPRC_SYMBOL(mprc_excitation_reset)
#define mprc_excitation_step MPRC_SYMBOL(mprc_excitation_step)

#ifdef __cplusplus
extern "C" {
#endif

/* Lines of a multisine (a build may set its own). */
#ifndef MPRC_EXCITATION_LINES_MAX
#define MPRC_EXCITATION_LINES_MAX 32
#endif
/* Steps of a stepped sine. */
#define MPRC_EXCITATION_STEPS_MAX 400
/* PRBS register orders. */
#define MPRC_EXCITATION_PRBS_ORDER_MIN 2
#define MPRC_EXCITATION_PRBS_ORDER_MAX 31
/* samples of one excitation, at most (a float counts samples exactly up to 2^24) */
#define MPRC_EXCITATION_SAMPLES_MAX 16777216L

typedef enum {
    MPRC_EXCITE_OFF = 0,          /* no excitation: 0 */
    MPRC_EXCITE_STEPPED_SINE = 1,
    MPRC_EXCITE_CHIRP = 2,
    MPRC_EXCITE_PRBS = 3,
    MPRC_EXCITE_MULTISINE = 4
} mprc_excitation_kind;

typedef struct {
    mprc_excitation_kind kind;
    mprc_real amplitude;      /* peak, in the unit of the signal it is added to (rad/s, A, N m), >= 0 */
    mprc_real f_low_rad_s;    /* band's lower edge w1 [rad/s], > 0 (stepped sine, chirp, multisine) */
    mprc_real f_high_rad_s;   /* band's upper edge w2 [rad/s], w1 <= w2 < pi / ts_s (w1 < w2 for the chirp) */
    mprc_real duration_s;     /* T [s], > 0, at most MPRC_EXCITATION_SAMPLES_MAX samples */
    mprc_real ts_s;           /* period of the calls [s], > 0 */
    int points_per_decade;    /* stepped sine: steps per decade, 1..1000 */
    int settle_periods;       /* stepped sine: periods of each step before its dwell, 0..1000000 */
    int dwell_periods;        /* stepped sine: periods of each step to measure, 1..1000000 */
    int prbs_order;           /* PRBS: register bits, MPRC_EXCITATION_PRBS_ORDER_MIN..MAX */
    int prbs_divider;         /* PRBS: samples per clock, >= 1 */
    int n_lines;              /* multisine: lines, 1..MPRC_EXCITATION_LINES_MAX */
} mprc_excitation_params;

typedef struct {
    mprc_excitation_params p;
    /* derived at init */
    long n_samples;           /* samples in [0, T) */
    mprc_real chirp_rate;     /* chirp: ln(w2 / w1) Ts / T, per sample */
    mprc_real step_ratio;     /* stepped sine: ln(10) / points_per_decade */
    uint32_t prbs_taps;       /* PRBS: feedback mask */
    uint32_t line_inc[MPRC_EXCITATION_LINES_MAX];   /* multisine increments [2^-32 turn] */
    uint32_t line_start[MPRC_EXCITATION_LINES_MAX]; /* multisine phases at n = 0 [2^-32 turn] */
    /* state */
    long n;                   /* next sample */
    uint32_t phase;           /* stepped sine, chirp [2^-32 turn] */
    uint32_t inc;             /* stepped sine: this step's increment */
    int step;                 /* stepped sine: this step */
    long step_left;           /* stepped sine: samples left in this step */
    uint32_t prbs_reg;        /* PRBS register, never 0 */
    int prbs_count;           /* PRBS: samples left of this clock */
    mprc_real prbs_out;       /* PRBS: this clock's value */
    uint32_t line_phase[MPRC_EXCITATION_LINES_MAX];
} mprc_excitation;

/* Check p and set up e at sample 0 (MPRC_EXCITE_OFF: no other field is read). MPRC_ERR_NULL, MPRC_ERR_PERIOD (ts_s), MPRC_ERR_GAIN (amplitude)
 * or MPRC_ERR_PARAM (another field: an unknown kind, a band edge not finite, not positive, not in
 * order or at or above the Nyquist frequency pi / ts_s, a ratio w2 / w1 that overflows, a duration out of range, a stepped sine whose
 * steps do not fit in it or number more than MPRC_EXCITATION_STEPS_MAX, a PRBS order or divider, a
 * line count out of range), checked in that order; on an error nothing is written. */
mprc_status mprc_excitation_init(mprc_excitation *e, const mprc_excitation_params *p);

/* Back to sample 0 (the parameters stay). */
void mprc_excitation_reset(mprc_excitation *e);

/* The next sample (0 outside [0, T); MPRC_EXCITE_OFF always 0). */
mprc_real mprc_excitation_step(mprc_excitation *e);

#ifdef __cplusplus
}
#endif

#endif
