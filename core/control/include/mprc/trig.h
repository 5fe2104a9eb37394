/* sin, cos, exp and expm1 of the controllers, computed with mprc_real's own arithmetic: products,
 * sums and the operations that IEEE 754 rounds correctly on every target (fabs, floor). The C
 * library's sin, cos and exp differ between libraries in the last bit (newlib's cosf(0.52359879f) is
 * one ulp above glibc's), so a controller calling them would not compute the same bits on a target
 * as on the host; with these it does, in float and in double, at -ffp-contract=off. The double build
 * equals mprc/reference/trig.py (Python floats) bit for bit.
 *
 * Accuracy: the largest error measured, in units in the last place (ulp) of the exact result, against
 * x86-64's long double (64 bits: numpy's sinl, cosl, expl, expm1l) for double and against glibc's
 * double functions for float, over the stated ranges; tests/test_trig.py checks the bounds. */
#ifndef MPRC_TRIG_H
#define MPRC_TRIG_H

#include "mprc/real.h"

/* link names carry the precision (MPRC_SYMBOL in mprc/real.h) */
#define mprc_sincos MPRC_SYMBOL(mprc_sincos)
#define mprc_exp MPRC_SYMBOL(mprc_exp)
#define mprc_expm1 MPRC_SYMBOL(mprc_expm1)

#ifdef __cplusplus
extern "C" {
#endif

/* *sin_x = sin x, *cos_x = cos x for x = x_rad [rad].
 * Reduction (Cody and Waite): k = floor(x 2/pi + 1/2), x - k pi/2 = r + rl with pi/2 = P1 + P2 + P3
 *   in three parts, P1 and P2 short so that k P1 and k P2 are exact and x - k P1 has no rounding
 *   (P1, P2 of at most 33 bits for |k| < 2^20 in double; of 12 bits for |k| < 2^12 in float):
 *   t = x - k P1, r2 = t - k P2, w = k P3 - ((t - r2) - k P2), r = r2 - w, rl = (r2 - r) - w
 *   (rl: the rounding of r, carried into the polynomials). |r| <= pi/4 up to rounding. This holds
 *   for |x| <= LIMIT: 2^20 rad in double (|k| <= 667544), 2^11 rad in float (|k| <= 1304).
 *   Beyond LIMIT x is first replaced by fmod(x, 2 pi rounded to mprc_real), computed exactly by
 *   trig.c itself (binary long division): the same on
 *   every target, but the angle it stands for is off by up to |x| 2^-52 (double) / 2^-23 (float)
 *   relative to pi: deterministic there, not accurate.
 * Polynomials (Taylor, coefficients 1/n! rounded), z = r^2:
 *   sin(r + rl) = r + (r z (-1/3! + z (1/5! - ...)) + rl w), to r^17 in double, r^9 in float;
 *   cos(r + rl) = w + (((1 - w) - z/2) + (z^2 (1/4! - z (1/6! - ...)) - r rl)), w = 1 - z/2, to r^16
 *   in double, r^10 in float (the rounding of 1 - z/2 added back). The first term left out is below
 *   1.3e-19 |sin r| and 2.9e-18 |cos r| in double (0.001 and 0.03 ulp), 2.5e-9 |sin r| and 1.7e-10
 *   |cos r| in float (0.04 and 0.003 ulp).
 *   Then the quadrant k mod 4 swaps sin and cos and sets their signs.
 * Measured accuracy: double, 10^6 random arguments, half uniform in |x| <= 2 pi, half log-uniform
 *   in |x| from 2^-30 to LIMIT: at most 0.76 ulp (sin) and 0.78 ulp (cos); float, every float with
 *   2^-12 <= |x| <= 8: 0.77 and 0.78 ulp, 10^6 random ones up to LIMIT: 0.75 and 0.77 ulp.
 *   Nearest the multiples of pi/2 the rounding of k P3 counts: at the doubles nearest k pi/2 with
 *   the largest |k P3| / |r| below LIMIT (k = 204551, 409102, 554999; 29: |r| = 6.2e-19) at most
 *   0.65 ulp; at the floats nearest 161 2^j pi/2 (|r| = 4.2e-9 2^j) 2.2 ulp.
 * sin x = x exactly for |x| < 2^-27 (double), 2^-12 (float); sin(+-0) = +-0. NaN and +-inf give NaN.
 * |x| < 0.75 (k = 0) skips the reduction: r = x, rl = 0, as the reduction would give them.
 * Cost: a floor, 5 multiplications and 9 additions for the reduction; 27 multiplications and
 *   30 additions in all in double, 20 and 23 in float; an fmod beyond LIMIT. */
void mprc_sincos(mprc_real x_rad, mprc_real *sin_x, mprc_real *cos_x);

/* e^x.
 * Reduction: k = floor(x / ln 2 + 1/2), x - k ln 2 = r + rl with ln 2 = L1 + L2 in two parts, L1 of
 *   32 bits in double, 16 in float (k L1 exact for every k of a finite nonzero result):
 *   t = x - k L1 (exact), r = t - k L2, rl = (t - r) - k L2 (the rounding of r); |r| <= ln2/2 up to
 *   rounding.
 * Polynomial: expm1(r + rl) = p + pl, p = r + s, s = r^2 (1/2! + r (1/3! + ...)) + (rl + r rl)
 *   (Taylor, coefficients 1/n! rounded, to r^13 in double, r^8 in float), pl = (r - p) + s the
 *   rounding of p. The first term left out is below 0.08 ulp (double) and 0.01 ulp (float) of
 *   expm1(r).
 * Then e^x = 2^k (1 + p + pl), the sum rounded once (the rounding of 1 + p added to pl), 2^k a product
 *   of two exact powers of 2 built by squaring 2 or 1/2, so only the last product rounds: overflow
 *   gives +inf (x > 709.78 double, 88.72 float), underflow is gradual down to +0 (x < -745.13 double,
 *   -103.97 float). -inf gives +0, +inf +inf, NaN NaN.
 * Measured accuracy: double, 10^6 random arguments (log-uniform magnitudes from 2^-60 to 708 and
 *   uniform in [-708, 709]): at most 0.64 ulp; float, every float with 2^-26 <= |x| <= 88.7 of a
 *   normal result: 0.63 ulp.
 * Cost: a floor, 17 multiplications and 28 additions in double, 12 and 23 in float, and 2^k's
 *   products (at most 2 log2 |k| + 2). */
mprc_real mprc_exp(mprc_real x);

/* e^x - 1, accurate also where e^x is near 1.
 * The reduction and the polynomial p = expm1(r) of mprc_exp; then k = 0: p itself (so |x| tiny keeps
 *   its full relative accuracy: expm1(x) = x for |x| < 2^-54 double, 2^-25 float, -0 stays -0);
 *   |k| <= 53 (double) / 24 (float): (2^k - 1) + 2^k p + 2^k pl rounded once as in mprc_exp, 2^k - 1
 *   exact; larger k: 2^k (1 + p + (pl - 2^-k)); smaller k: 2^k (1 + p + pl) - 1.
 *   -inf gives -1, +inf +inf, NaN NaN, overflow +inf as mprc_exp.
 * Measured accuracy: double, the arguments of mprc_exp: at most 0.86 ulp; float, every float with
 *   2^-26 <= |x| <= 88.7 (x >= -87.3): 0.96 ulp.
 * Cost: that of mprc_exp plus a 2^k and 2 multiplications. */
mprc_real mprc_expm1(mprc_real x);

#ifdef __cplusplus
}
#endif

#endif
