#include "mprc/trig.h"

/* The constants as hexadecimal literals: C99 rounds those correctly, so every compiler reads the same
 * bits (a decimal literal may round either way). The twin, mprc/reference/trig.py, holds the double ones. */
#ifdef MPRC_USE_FLOAT
/* pi/2 = PIO2_1 + PIO2_2 + PIO2_3 + 5.7e-18: PIO2_1 and PIO2_2 of 12 significant bits, so k PIO2_1 and
 * k PIO2_2 are exact for |k| < 2^12 */
#define PIO2_1 0x1.922p+0f
#define PIO2_2 (-0x1.2aep-18f)
#define PIO2_3 (-0x1.de973ep-31f)
#define TWO_OVER_PI 0x1.45f306p-1f
#define TWO_PI 0x1.921fb6p+2f
#define SINCOS_LIMIT 0x1p+11f /* 2048 rad: |k| <= 1304 */
/* 1/n! rounded to float: sin to r^9, cos to r^10 */
#define S3 (-0x1.555556p-3f)
#define S5 0x1.111112p-7f
#define S7 (-0x1.a01a02p-13f)
#define S9 0x1.71de3ap-19f
#define C4 0x1.555556p-5f
#define C6 (-0x1.6c16c2p-10f)
#define C8 0x1.a01a02p-16f
#define C10 (-0x1.27e4fcp-22f)
/* ln 2 = LN2_HI + LN2_LO + 5.5e-14, LN2_HI of 16 significant bits: k LN2_HI exact for |k| < 2^8 */
#define LN2_HI 0x1.62e4p-1f
#define LN2_LO 0x1.7f7d1cp-20f
#define INV_LN2 0x1.715476p+0f
#define EXP_OVERFLOW 89.0f    /* exp(x) > FLT_MAX above 88.73: +inf */
#define EXP_UNDERFLOW (-104.0f) /* exp(x) < 2^-150 below -103.98: +0 */
#define MANTISSA_BITS 24
#define OVERFLOW_RESULT HUGE_VALF
/* 1/n! rounded to float: expm1(r) to r^8 */
#define E3 0x1.555556p-3f
#define E4 0x1.555556p-5f
#define E5 0x1.111112p-7f
#define E6 0x1.6c16c2p-10f
#define E7 0x1.a01a02p-13f
#define E8 0x1.a01a02p-16f
#else
/* pi/2 = PIO2_1 + PIO2_2 + PIO2_3 + 1.0e-37: PIO2_1 and PIO2_2 of at most 33 significant bits, so
 * k PIO2_1 and k PIO2_2 are exact for |k| < 2^20 */
#define PIO2_1 0x1.921fb544p+0
#define PIO2_2 0x1.0b4611a6p-34
#define PIO2_3 0x1.3198a2e037073p-69
#define TWO_OVER_PI 0x1.45f306dc9c883p-1
#define TWO_PI 0x1.921fb54442d18p+2
#define SINCOS_LIMIT 0x1p+20 /* 1048576 rad: |k| <= 667544 */
/* 1/n! rounded to double: sin to r^17, cos to r^16 */
#define S3 (-0x1.5555555555555p-3)
#define S5 0x1.1111111111111p-7
#define S7 (-0x1.a01a01a01a01ap-13)
#define S9 0x1.71de3a556c734p-19
#define S11 (-0x1.ae64567f544e4p-26)
#define S13 0x1.6124613a86d09p-33
#define S15 (-0x1.ae7f3e733b81fp-41)
#define S17 0x1.952c77030ad4ap-49
#define C4 0x1.5555555555555p-5
#define C6 (-0x1.6c16c16c16c17p-10)
#define C8 0x1.a01a01a01a01ap-16
#define C10 (-0x1.27e4fb7789f5cp-22)
#define C12 0x1.1eed8eff8d898p-29
#define C14 (-0x1.93974a8c07c9dp-37)
#define C16 0x1.ae7f3e733b81fp-45
/* ln 2 = LN2_HI + LN2_LO - 1.3e-27, LN2_HI of 32 significant bits: k LN2_HI exact for |k| < 2^21 */
#define LN2_HI 0x1.62e42ffp-1
#define LN2_LO (-0x1.718432a1b0e26p-35)
#define INV_LN2 0x1.71547652b82fep+0
#define EXP_OVERFLOW 710.0     /* exp(x) > DBL_MAX above 709.79: +inf */
#define EXP_UNDERFLOW (-746.0) /* exp(x) < 2^-1075 below -745.14: +0 */
#define MANTISSA_BITS 53
#define OVERFLOW_RESULT HUGE_VAL
/* 1/n! rounded to double: expm1(r) to r^13 */
#define E3 0x1.5555555555555p-3
#define E4 0x1.5555555555555p-5
#define E5 0x1.1111111111111p-7
#define E6 0x1.6c16c16c16c17p-10
#define E7 0x1.a01a01a01a01ap-13
#define E8 0x1.a01a01a01a01ap-16
#define E9 0x1.71de3a556c734p-19
#define E10 0x1.27e4fb7789f5cp-22
#define E11 0x1.ae64567f544e4p-26
#define E12 0x1.1eed8eff8d898p-29
#define E13 0x1.6124613a86d09p-33
#endif

/* fmod(x, y) for finite x and y > 0, exactly (as C's fmod, without the C library, whose fmod sets errno
 * and so brings its reentrancy data, 1 KB of RAM with newlib): binary long division by y 2^k, largest
 * first. Each a - b with b <= a < 2 b is exact (Sterbenz), and so is halving b = y 2^k. */
static mprc_real fmod_exact(mprc_real x, mprc_real y)
{
    mprc_real a = mprc_fabs(x), b = y;
    while (b <= MPRC_R(0.5) * a) b = MPRC_R(2.0) * b; /* the largest y 2^k <= a: a < 2 b */
    for (; b >= y; b = MPRC_R(0.5) * b)
        if (a >= b) a = a - b;
    return x < MPRC_R(0.0) ? -a : a;
}

void mprc_sincos(mprc_real x_rad, mprc_real *sin_x, mprc_real *cos_x)
{
    mprc_real x = x_rad, k, t, r2, e2, w3, r, rl, z, s, c, hz, w;
    long q;
    if (!(mprc_fabs(x) <= SINCOS_LIMIT)) {
        if (!isfinite(x)) { /* NaN, +-inf */
            *sin_x = *cos_x = x - x;
            return;
        }
        x = fmod_exact(x, TWO_PI); /* exact: |x| < 2 pi, the same angle up to |x_rad| ulp(2 pi) */
    }
    if (x == MPRC_R(0.0)) { /* +-0: sin keeps the sign, which the sums below would not */
        *sin_x = x;
        *cos_x = MPRC_R(1.0);
        return;
    }
    if (mprc_fabs(x) < MPRC_R(0.75)) {
        /* k = 0 (|x 2/pi| < 0.48): the reduction below would give r = x, rl = +0 exactly (the retune's
         * half angles are all here: w0 Ts / 2 < pi / 2 below Nyquist) */
        r = x;
        rl = MPRC_R(0.0);
        q = 0;
    } else {
        k = mprc_floor(x * TWO_OVER_PI + MPRC_R(0.5));
        t = x - k * PIO2_1; /* exact */
        r2 = t - k * PIO2_2;
        e2 = (t - r2) - k * PIO2_2; /* the rounding of r2 */
        w3 = k * PIO2_3 - e2;
        r = r2 - w3;
        rl = (r2 - r) - w3; /* x - k pi/2 = r + rl to about 2^-53 |r| + |k P3| 2^-53 */
        q = (long)k % 4;
        if (q < 0) q += 4;
    }
    z = r * r;
    hz = MPRC_R(0.5) * z;
    w = MPRC_R(1.0) - hz;
#ifdef MPRC_USE_FLOAT
    s = r + (r * z * (S3 + z * (S5 + z * (S7 + z * S9))) + rl * w);
    c = z * z * (C4 + z * (C6 + z * (C8 + z * C10)));
#else
    s = r + (r * z * (S3 + z * (S5 + z * (S7 + z * (S9 + z * (S11 + z * (S13 + z * (S15 + z * S17))))))) + rl * w);
    c = z * z * (C4 + z * (C6 + z * (C8 + z * (C10 + z * (C12 + z * (C14 + z * C16))))));
#endif
    /* sin(r + rl) = sin r + rl cos r, cos(r + rl) = cos r - rl sin r (to rl^2); 1 - z/2 + c with the
     * rounding of 1 - z/2 added back */
    c = w + (((MPRC_R(1.0) - w) - hz) + (c - r * rl));
    switch (q) {
    case 0: *sin_x = s; *cos_x = c; break;
    case 1: *sin_x = c; *cos_x = -s; break;
    case 2: *sin_x = -s; *cos_x = -c; break;
    default: *sin_x = -c; *cos_x = s; break;
    }
}

/* expm1(r + rl) = *hi + *lo for x = k ln 2 + r + rl, |r| <= ln 2 / 2 (up to rounding),
 * EXP_UNDERFLOW <= x <= EXP_OVERFLOW; returns k */
static long expm1_reduced(mprc_real x, mprc_real *hi, mprc_real *lo)
{
    const mprc_real k = mprc_floor(x * INV_LN2 + MPRC_R(0.5));
    const mprc_real t = x - k * LN2_HI; /* exact */
    const mprc_real u = k * LN2_LO;
    const mprc_real r = t - u;
    const mprc_real rl = (t - r) - u; /* the rounding of r */
#ifdef MPRC_USE_FLOAT
    const mprc_real q = MPRC_R(0.5) + r * (E3 + r * (E4 + r * (E5 + r * (E6 + r * (E7 + r * E8)))));
#else
    const mprc_real q = MPRC_R(0.5) +
        r * (E3 + r * (E4 + r * (E5 + r * (E6 + r * (E7 + r * (E8 + r * (E9 + r * (E10 + r * (E11 +
        r * (E12 + r * E13))))))))));
#endif
    const mprc_real s = r * r * q + (rl + r * rl); /* expm1(r + rl) = expm1 r + rl e^r (to rl^2) */
    *hi = r + s;
    *lo = (r - *hi) + s; /* the rounding of *hi: |s| < |r| / 5 */
    return (long)k;
}

/* a + b + c rounded once up to c's own contribution: the rounding of a + b (Knuth's two-sum) added to c */
static mprc_real sum3(mprc_real a, mprc_real b, mprc_real c)
{
    const mprc_real s = a + b, bb = s - a;
    return s + (((a - (s - bb)) + (b - bb)) + c);
}

/* 2^n by exact products (|n| <= 538 in double, 75 in float, and 2^-n of expm1's k > MANTISSA_BITS,
 * subnormal there) */
static mprc_real pow2(long n)
{
    mprc_real b = n < 0 ? MPRC_R(0.5) : MPRC_R(2.0), t = MPRC_R(1.0);
    long m = n < 0 ? -n : n;
    while (m > 0) {
        if (m % 2 == 1) t *= b;
        m /= 2;
        if (m > 0) b *= b;
    }
    return t;
}

/* y 2^k for the k of expm1_reduced: two exact factors, so only the last product rounds (overflow to
 * +inf, gradual underflow) */
static mprc_real scale(mprc_real y, long k)
{
    const long k1 = k / 2;
    return y * pow2(k1) * pow2(k - k1);
}

mprc_real mprc_exp(mprc_real x)
{
    long k;
    mprc_real p, pl;
    if (x != x) return x + x;
    if (x > EXP_OVERFLOW) return OVERFLOW_RESULT;
    if (x < EXP_UNDERFLOW) return MPRC_R(0.0);
    k = expm1_reduced(x, &p, &pl);
    return scale(sum3(MPRC_R(1.0), p, pl), k);
}

mprc_real mprc_expm1(mprc_real x)
{
    long k;
    mprc_real p, pl, t;
    if (x != x || x == MPRC_R(0.0)) return x + x; /* NaN; +-0 keeps its sign */
    if (x > EXP_OVERFLOW) return OVERFLOW_RESULT;
    if (x < EXP_UNDERFLOW) return MPRC_R(-1.0);
    k = expm1_reduced(x, &p, &pl);
    if (k == 0) return p; /* r = x exactly, pl below half an ulp of p */
    if (k > MANTISSA_BITS) return scale(sum3(MPRC_R(1.0), p, pl - pow2(-k)), k); /* 2^k (1 + p - 2^-k) */
    if (k < -MANTISSA_BITS) return scale(sum3(MPRC_R(1.0), p, pl), k) - MPRC_R(1.0);
    t = pow2(k); /* 2^k - 1 is exact for |k| <= MANTISSA_BITS, so are 2^k p and 2^k pl */
    return sum3(t - MPRC_R(1.0), t * p, t * pl);
}
