/* libFuzzer harness over the excitation generator (mprc_excitation_*), for ASan + UBSan builds.
 *
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all [-DMPRC_USE_FLOAT] \
 *       -Icore/control/include core/fuzz/fuzz_excitation.c core/control/src/excitation.c core/control/src/trig.c -lm \
 *       -o fuzz_excitation
 *   ./fuzz_excitation -max_total_time=600 corpus/          (see core/fuzz/README.md)
 *
 * The input bytes are read as the parameters of mprc_excitation_init (any kind, sometimes an unknown
 * one; every number from a plausible range or special, fuzz_stream.h; durations of up to about
 * MAX_STEPS samples, sometimes longer), then how many samples to take before a reset. Checked, besides
 * what the sanitizers check:
 *   1. init returns MPRC_OK exactly when the parameters pass the checks excitation.h documents, else
 *      MPRC_ERR_PERIOD (ts_s), MPRC_ERR_GAIN (amplitude) or MPRC_ERR_PARAM, in that order, and writes
 *      nothing; a null pointer gives MPRC_ERR_NULL.
 *   2. every sample is finite and within its kind's bound: |y| <= A for the stepped sine and the chirp,
 *      y = +A or -A for the PRBS, |y| <= A up to the rounding of the sum for the multisine, 0 for OFF.
 *   3. a sample n with n ts_s >= duration_s, or n >= round(duration_s / ts_s), is 0 (+0 or -0).
 *   4. a reset, after any number of samples, gives the same samples again, bit for bit. */
#include "fuzz_stream.h"
#include "mprc/excitation.h"
#include "mprc/trig.h"

#define MAX_STEPS 1500

#define PI_REAL ((mprc_real)3.14159265358979323846)
#define LN10_REAL ((mprc_real)2.30258509299404568402)
/* excitation.h: a stepped-sine step at w2 (1 + this) still counts as the band's edge */
#define EDGE_TOLERANCE MPRC_R(1e-6)
/* excitation.h: the stepped sine's settle and dwell periods, at most */
#define PERIODS_MAX 1000000
/* the multisine's bound: A, up to the rounding of A / n_lines and of the product */
#define SUM_ROUNDING (MPRC_R(4.0) * REAL_EPSILON)

#ifdef MPRC_USE_FLOAT
#define REAL_EPSILON FLT_EPSILON
#else
#define REAL_EPSILON DBL_EPSILON
#endif

static int draw_int(stream *s, int lo, int hi) { return lo + (int)(u32(s) % (uint32_t)(hi - lo + 1)); }

static void draw_params(stream *s, mprc_excitation_params *p)
{
    const uint8_t k = u8(s);
    p->kind = (mprc_excitation_kind)(s->special && k % 16 == 15 ? 5 + k % 3 : k % 5);
    p->amplitude = value(s, 0.0, 10.0);
    p->ts_s = value(s, 1e-5, 1e-3);
    p->duration_s = value(s, 0.0, 1.2 * MAX_STEPS) * p->ts_s;
    p->f_low_rad_s = value(s, 0.0, 3.3) / p->ts_s;
    p->f_high_rad_s = u8(s) % 2 ? value(s, 0.0, 3.3) / p->ts_s : p->f_low_rad_s * value(s, 1.0, 100.0);
    p->points_per_decade = u8(s) % 8 ? draw_int(s, 1, 20) : draw_int(s, -1, 1001);
    p->settle_periods = u8(s) % 8 ? draw_int(s, 0, 4) : draw_int(s, -1, PERIODS_MAX + 1);
    p->dwell_periods = u8(s) % 8 ? draw_int(s, 1, 4) : draw_int(s, -1, PERIODS_MAX + 1);
    p->prbs_order = draw_int(s, MPRC_EXCITATION_PRBS_ORDER_MIN - 1, MPRC_EXCITATION_PRBS_ORDER_MAX + 1);
    p->prbs_divider = draw_int(s, -1, 8);
    p->n_lines = draw_int(s, 0, MPRC_EXCITATION_LINES_MAX + 1);
}

static int finite_positive(mprc_real x) { return isfinite(x) && x > MPRC_R(0.0); }

/* The stepped sine's steps, w_i = w1 10^(i / points_per_decade) up to w2 (1 + EDGE_TOLERANCE), each
 * settle + dwell periods rounded up to whole samples: they number at most MPRC_EXCITATION_STEPS_MAX,
 * stay below Nyquist and fit in n_samples. */
static int steps_fit(const mprc_excitation_params *p, mprc_real n_samples)
{
    mprc_real total = MPRC_R(0.0);
    int i;
    for (i = 0;; ++i) {
        const mprc_real w = p->f_low_rad_s * mprc_exp((mprc_real)i * (LN10_REAL / (mprc_real)p->points_per_decade));
        if (w > p->f_high_rad_s * (MPRC_R(1.0) + EDGE_TOLERANCE)) return 1;
        if (i >= MPRC_EXCITATION_STEPS_MAX || !(w * p->ts_s < PI_REAL)) return 0;
        total += -mprc_floor(-(mprc_real)(p->settle_periods + p->dwell_periods) * (MPRC_R(2.0) * PI_REAL) /
                           (w * p->ts_s)); /* ceil */
        if (total > n_samples) return 0;
    }
}

/* The samples the signal lasts: T / ts_s rounded (excitation.h). */
static mprc_real samples_of(const mprc_excitation_params *p) { return mprc_floor(p->duration_s / p->ts_s + MPRC_R(0.5)); }

/* The status excitation.h documents for p. */
static mprc_status expected_status(const mprc_excitation_params *p)
{
    mprc_real samples;
    if (p->kind == MPRC_EXCITE_OFF) return MPRC_OK;
    if (!finite_positive(p->ts_s)) return MPRC_ERR_PERIOD;
    if (!isfinite(p->amplitude) || p->amplitude < MPRC_R(0.0)) return MPRC_ERR_GAIN;
    if ((int)p->kind < 0 || (int)p->kind > (int)MPRC_EXCITE_MULTISINE || !finite_positive(p->duration_s))
        return MPRC_ERR_PARAM;
    samples = samples_of(p);
    if (samples < MPRC_R(1.0) || samples > (mprc_real)MPRC_EXCITATION_SAMPLES_MAX) return MPRC_ERR_PARAM;
    if (p->kind != MPRC_EXCITE_PRBS &&
        (!finite_positive(p->f_low_rad_s) || !isfinite(p->f_high_rad_s) || p->f_low_rad_s > p->f_high_rad_s ||
         !(p->f_high_rad_s * p->ts_s < PI_REAL) || !isfinite(p->f_high_rad_s / p->f_low_rad_s)))
        return MPRC_ERR_PARAM;
    switch (p->kind) {
    case MPRC_EXCITE_STEPPED_SINE:
        if (p->points_per_decade < 1 || p->points_per_decade > 1000 || p->settle_periods < 0 ||
            p->settle_periods > PERIODS_MAX || p->dwell_periods < 1 || p->dwell_periods > PERIODS_MAX)
            return MPRC_ERR_PARAM;
        return steps_fit(p, samples) ? MPRC_OK : MPRC_ERR_PARAM;
    case MPRC_EXCITE_CHIRP: return p->f_low_rad_s < p->f_high_rad_s ? MPRC_OK : MPRC_ERR_PARAM;
    case MPRC_EXCITE_PRBS:
        return p->prbs_order >= MPRC_EXCITATION_PRBS_ORDER_MIN && p->prbs_order <= MPRC_EXCITATION_PRBS_ORDER_MAX &&
                       p->prbs_divider >= 1
                   ? MPRC_OK
                   : MPRC_ERR_PARAM;
    default: return p->n_lines >= 1 && p->n_lines <= MPRC_EXCITATION_LINES_MAX ? MPRC_OK : MPRC_ERR_PARAM;
    }
}

/* Checks 2 and 3 for sample n. */
static void check_sample(const mprc_excitation_params *p, long n, mprc_real y)
{
    const mprc_real a = p->amplitude;
    CHECK(isfinite(y));
    if (p->kind == MPRC_EXCITE_OFF || (double)n * (double)p->ts_s >= (double)p->duration_s ||
        (mprc_real)n >= samples_of(p)) {
        CHECK(y == MPRC_R(0.0));
        return;
    }
    if (p->kind == MPRC_EXCITE_PRBS) CHECK(y == a || y == -a);
    else if (p->kind == MPRC_EXCITE_MULTISINE) CHECK(mprc_fabs(y) <= a * (MPRC_R(1.0) + SUM_ROUNDING));
    else CHECK(mprc_fabs(y) <= a);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static mprc_excitation e, before;
    static mprc_real first[MAX_STEPS];
    mprc_excitation_params par;
    stream s;
    mprc_status st;
    long n, steps, warm;
    s.p = data;
    s.n = size;
    s.sane = 1;
    s.special = 1;
    s.special = (u8(&s) & 1) != 0;
    memset(&par, 0, sizeof par);
    draw_params(&s, &par);
    steps = (long)(u32(&s) % (MAX_STEPS + 1));
    warm = (long)(u32(&s) % (MAX_STEPS + 1));

    CHECK(mprc_excitation_init(NULL, &par) == MPRC_ERR_NULL);
    CHECK(mprc_excitation_init(&e, NULL) == MPRC_ERR_NULL);
    memset(&e, 0xA5, sizeof e);
    before = e;
    st = mprc_excitation_init(&e, &par);
    CHECK(st == expected_status(&par)); /* 1 */
    if (st != MPRC_OK) {
        CHECK(memcmp(&e, &before, sizeof e) == 0); /* nothing written */
        return 0;
    }
    for (n = 0; n < warm; ++n) (void)mprc_excitation_step(&e); /* 4: from any state */
    mprc_excitation_reset(&e);
    for (n = 0; n < steps; ++n) {
        first[n] = mprc_excitation_step(&e);
        check_sample(&par, n, first[n]); /* 2, 3 */
    }
    mprc_excitation_reset(&e);
    for (n = 0; n < steps; ++n) {
        const mprc_real y = mprc_excitation_step(&e);
        CHECK(memcmp(&y, &first[n], sizeof y) == 0); /* 4 */
    }
    return 0;
}
