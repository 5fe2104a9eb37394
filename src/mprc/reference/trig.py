"""sin, cos, exp and expm1 of ``mprc_sincos``, ``mprc_exp`` and ``mprc_expm1`` (core/control/include/mprc/trig.h)
in pure Python: the same operations in the same order in Python floats (IEEE double, no fused
multiply-add), so they equal the double build of the C core bit for bit. The reductions, polynomials and
measured accuracy are documented in trig.h."""

from __future__ import annotations

import math

__all__ = ["sincos", "exp", "expm1"]

_h = float.fromhex
#: pi/2 = PIO2_1 + PIO2_2 + PIO2_3: k PIO2_1 and k PIO2_2 exact for |k| < 2^20
PIO2_1, PIO2_2, PIO2_3 = _h("0x1.921fb544p+0"), _h("0x1.0b4611a6p-34"), _h("0x1.3198a2e037073p-69")
TWO_OVER_PI = _h("0x1.45f306dc9c883p-1")
TWO_PI = _h("0x1.921fb54442d18p+2")
#: |x| [rad] up to which the reduction is exact; beyond it x is first replaced by fmod(x, TWO_PI)
SINCOS_LIMIT_RAD = 2.0**20
#: sin r = r + r z (S3 + z (S5 + ...)), z = r^2: 1/n! rounded, to r^17
S = tuple(
    _h(c)
    for c in (
        "-0x1.5555555555555p-3",
        "0x1.1111111111111p-7",
        "-0x1.a01a01a01a01ap-13",
        "0x1.71de3a556c734p-19",
        "-0x1.ae64567f544e4p-26",
        "0x1.6124613a86d09p-33",
        "-0x1.ae7f3e733b81fp-41",
        "0x1.952c77030ad4ap-49",
    )
)
#: cos r = 1 - z/2 + z^2 (C4 + z (C6 + ...)): to r^16
C = tuple(
    _h(c)
    for c in (
        "0x1.5555555555555p-5",
        "-0x1.6c16c16c16c17p-10",
        "0x1.a01a01a01a01ap-16",
        "-0x1.27e4fb7789f5cp-22",
        "0x1.1eed8eff8d898p-29",
        "-0x1.93974a8c07c9dp-37",
        "0x1.ae7f3e733b81fp-45",
    )
)
#: ln 2 = LN2_HI + LN2_LO: k LN2_HI exact for |k| < 2^21
LN2_HI, LN2_LO = _h("0x1.62e42ffp-1"), _h("-0x1.718432a1b0e26p-35")
INV_LN2 = _h("0x1.71547652b82fep+0")
EXP_OVERFLOW, EXP_UNDERFLOW = 710.0, -746.0
MANTISSA_BITS = 53
#: expm1(r) = r + r^2 (1/2 + r (E3 + r (E4 + ...))): 1/n! rounded, to r^13
E = tuple(
    _h(c)
    for c in (
        "0x1.5555555555555p-3",
        "0x1.5555555555555p-5",
        "0x1.1111111111111p-7",
        "0x1.6c16c16c16c17p-10",
        "0x1.a01a01a01a01ap-13",
        "0x1.a01a01a01a01ap-16",
        "0x1.71de3a556c734p-19",
        "0x1.27e4fb7789f5cp-22",
        "0x1.ae64567f544e4p-26",
        "0x1.1eed8eff8d898p-29",
        "0x1.6124613a86d09p-33",
    )
)


def _horner(z: float, coefficients: tuple[float, ...]) -> float:
    """c0 + z (c1 + z (c2 + ...)), evaluated from the innermost term out as the C writes it."""
    acc = coefficients[-1]
    for c in reversed(coefficients[:-1]):
        acc = c + z * acc
    return acc


def sincos(x_rad: float) -> tuple[float, float]:
    """(sin x, cos x) of ``x_rad`` [rad] as ``mprc_sincos``; NaN and +-inf give (NaN, NaN)."""
    x = x_rad
    if not abs(x) <= SINCOS_LIMIT_RAD:
        if not math.isfinite(x):
            return math.nan, math.nan
        x = math.fmod(x, TWO_PI)
    if x == 0.0:
        return x, 1.0
    if abs(x) < 0.75:  # k = 0: the reduction would give r = x, rl = +0 exactly
        r, rl, q = x, 0.0, 0
    else:
        k = float(math.floor(x * TWO_OVER_PI + 0.5))
        t = x - k * PIO2_1
        r2 = t - k * PIO2_2
        e2 = (t - r2) - k * PIO2_2
        w3 = k * PIO2_3 - e2
        r = r2 - w3
        rl = (r2 - r) - w3
        q = int(k) % 4
    z = r * r
    hz = 0.5 * z
    w = 1.0 - hz
    s = r + (r * z * _horner(z, S) + rl * w)
    c = z * z * _horner(z, C)
    c = w + (((1.0 - w) - hz) + (c - r * rl))
    return {0: (s, c), 1: (c, -s), 2: (-s, -c), 3: (-c, s)}[q]


def _expm1_reduced(x: float) -> tuple[float, float, int]:
    """(hi, lo, k): expm1(r + rl) = hi + lo for x = k ln 2 + r + rl, as trig.c's ``expm1_reduced``."""
    k = float(math.floor(x * INV_LN2 + 0.5))
    t = x - k * LN2_HI
    u = k * LN2_LO
    r = t - u
    rl = (t - r) - u
    q = 0.5 + r * _horner(r, E)
    s = r * r * q + (rl + r * rl)
    hi = r + s
    return hi, (r - hi) + s, int(k)


def _sum3(a: float, b: float, c: float) -> float:
    """a + b + c with the rounding of a + b added to c, as trig.c's ``sum3``."""
    s = a + b
    bb = s - a
    return s + (((a - (s - bb)) + (b - bb)) + c)


def _pow2(n: int) -> float:
    """2^n by exact products of 2 or 1/2 squared, as trig.c's ``pow2``."""
    b, t, m = (0.5 if n < 0 else 2.0), 1.0, abs(n)
    while m > 0:
        if m % 2 == 1:
            t *= b
        m //= 2
        if m > 0:
            b *= b
    return t


def _scale(y: float, k: int) -> float:
    """y 2^k as two exact factors (C's k / 2 truncates toward zero)."""
    k1 = int(k / 2)
    return y * _pow2(k1) * _pow2(k - k1)


def exp(x: float) -> float:
    """e^x as ``mprc_exp``."""
    if x != x:
        return x + x
    if x > EXP_OVERFLOW:
        return math.inf
    if x < EXP_UNDERFLOW:
        return 0.0
    p, pl, k = _expm1_reduced(x)
    return _scale(_sum3(1.0, p, pl), k)


def expm1(x: float) -> float:
    """e^x - 1 as ``mprc_expm1``."""
    if x != x or x == 0.0:
        return x + x
    if x > EXP_OVERFLOW:
        return math.inf
    if x < EXP_UNDERFLOW:
        return -1.0
    p, pl, k = _expm1_reduced(x)
    if k == 0:
        return p
    if k > MANTISSA_BITS:
        return _scale(_sum3(1.0, p, pl - _pow2(-k)), k)
    if k < -MANTISSA_BITS:
        return _scale(_sum3(1.0, p, pl), k) - 1.0
    t = _pow2(k)
    return _sum3(t - 1.0, t * p, t * pl)
