/* The fuzz harnesses' reading of their input (fuzz_servo.c, fuzz_excitation.c): bytes as numbers,
 * each drawn from a plausible range or as a special value (NaN, +-Inf, +-0, the largest and smallest
 * normal, a subnormal, a raw bit pattern), and CHECK, which aborts (a crash for libFuzzer). */
#ifndef MPRC_FUZZ_STREAM_H
#define MPRC_FUZZ_STREAM_H

#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mprc/real.h"

#ifdef MPRC_USE_FLOAT
#define REAL_MAX FLT_MAX
#define REAL_MIN FLT_MIN
#define REAL_TRUE_MIN 1e-45f
#else
#define REAL_MAX DBL_MAX
#define REAL_MIN DBL_MIN
#define REAL_TRUE_MIN 4.9406564584124654e-324
#endif

typedef struct {
    const uint8_t *p;
    size_t n;
    int sane;    /* every value so far came from its plausible range */
    int special; /* special values may be drawn (the first input byte chooses) */
} stream;

static inline uint8_t u8(stream *s)
{
    uint8_t v = 0;
    if (s->n > 0) {
        v = *s->p++;
        s->n--;
    }
    return v;
}

static inline uint32_t u32(stream *s)
{
    uint32_t v = 0;
    int i;
    for (i = 0; i < 4; ++i) v = (v << 8) | u8(s);
    return v;
}

static inline mprc_real special(stream *s)
{
    switch (u8(s) % 10) {
    case 0: return (mprc_real)NAN;
    case 1: return (mprc_real)INFINITY;
    case 2: return -(mprc_real)INFINITY;
    case 3: return MPRC_R(0.0);
    case 4: return -MPRC_R(0.0);
    case 5: return REAL_MAX;
    case 6: return -REAL_MAX;
    case 7: return REAL_MIN;
    case 8: return (mprc_real)REAL_TRUE_MIN;
    default: {
        mprc_real v;
        unsigned char b[sizeof(mprc_real)];
        size_t i;
        for (i = 0; i < sizeof b; ++i) b[i] = u8(s);
        memcpy(&v, b, sizeof v);
        return v;
    }
    }
}

/* A value in [lo, hi] (3 in 4) or a special one (1 in 4). */
static inline mprc_real value(stream *s, double lo, double hi)
{
    const uint8_t sel = u8(s);
    if (s->special && sel % 4 == 3) {
        const mprc_real v = special(s);
        s->sane = 0;
        return v;
    }
    return (mprc_real)(lo + (hi - lo) * ((double)u32(s) / 4294967295.0));
}

static inline int finite_pos(mprc_real v) { return isfinite(v) && v > MPRC_R(0.0); }
static inline int finite_nonneg(mprc_real v) { return isfinite(v) && v >= MPRC_R(0.0); }

static inline void fail(const char *file, int line, const char *what)
{
    fprintf(stderr, "%s:%d: check failed: %s\n", file, line, what);
    abort();
}

#define CHECK(c)                                                                                  \
    do {                                                                                          \
        if (!(c)) fail(__FILE__, __LINE__, #c);                                                             \
    } while (0)

#endif
