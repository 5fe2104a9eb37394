#include "mprc/excitation.h"

#include "mprc/trig.h"

#ifdef MPRC_USE_FLOAT
#define LN2 0x1.62e430p-1f
#define LN10 0x1.26bb1cp+1f
#define TWO_PI 0x1.921fb6p+2f
#else
#define LN2 0x1.62e42fefa39efp-1
#define LN10 0x1.26bb1bbb55516p+1
#define TWO_PI 0x1.921fb54442d18p+2
#endif
#define PI_R (MPRC_R(0.5) * TWO_PI)
#define TURN MPRC_R(4294967296.0)    /* 2^32: units of phase in a turn */
#define BAND_TOLERANCE MPRC_R(1e-6)  /* a step at w2 (1 + this) still counts as the band's edge */

/* feedback masks of maximal-length LFSRs (Xilinx XAPP052's taps t as bits order - t), orders 2..31 */
static const uint32_t prbs_taps[] = {
    0x3u, 0x3u, 0x3u, 0x5u, 0x3u, 0x3u, 0x1Du, 0x11u, 0x9u, 0x5u, 0x941u, 0x1601u, 0x2A01u, 0x3u, 0x100Bu,
    0x9u, 0x81u, 0x62001u, 0x9u, 0x5u, 0x3u, 0x21u, 0x87u, 0x9u, 0x3100001u, 0x6400001u, 0x9u, 0x5u,
    0x25000001u, 0x9u};

/* ln x for x >= 1 without libm: x = m 2^k with m in [1, 2) by exact halvings, then
 * ln m = 2 atanh(s), s = (m - 1) / (m + 1) <= 1/3, by its series to s^41 (below 1e-21 left out) */
static mprc_real log_ge1(mprc_real x)
{
    mprc_real m = x, s, s2, term, sum = MPRC_R(0.0);
    int k = 0, j;
    while (m >= MPRC_R(2.0)) {
        m = MPRC_R(0.5) * m;
        ++k;
    }
    s = (m - MPRC_R(1.0)) / (m + MPRC_R(1.0));
    s2 = s * s;
    term = s;
    for (j = 1; j <= 41; j += 2) {
        sum += term / (mprc_real)j;
        term *= s2;
    }
    return (mprc_real)k * LN2 + MPRC_R(2.0) * sum;
}

/* the phase increment of w ts [rad] (0 <= w ts < pi) in 2^-32 turn */
static uint32_t increment(mprc_real w_ts)
{
    return (uint32_t)(w_ts * (TURN / TWO_PI) + MPRC_R(0.5));
}

/* sin of a phase in 2^-32 turn, through the angle in [-pi, pi) */
static mprc_real sin_turn(uint32_t phase)
{
    const mprc_real a = phase < 0x80000000u ? (mprc_real)phase : (mprc_real)phase - TURN;
    mprc_real s, c;
    mprc_sincos(a * (TWO_PI / TURN), &s, &c);
    return s;
}

/* samples of stepped-sine step i (a whole number, possibly huge or infinite: init casts it only once it
 * fits in the duration), and its frequency *w_rad_s */
static mprc_real step_samples(const mprc_excitation_params *p, mprc_real ratio, int i, mprc_real *w_rad_s)
{
    const mprc_real w = p->f_low_rad_s * mprc_exp((mprc_real)i * ratio);
    const mprc_real x = (mprc_real)(p->settle_periods + p->dwell_periods) * TWO_PI / (w * p->ts_s);
    *w_rad_s = w;
    return -mprc_floor(-x); /* ceil */
}

static int finite_positive(mprc_real x) { return isfinite(x) && x > MPRC_R(0.0); }

mprc_status mprc_excitation_init(mprc_excitation *e, const mprc_excitation_params *p)
{
    mprc_excitation t;
    mprc_real samples;
    int i;
    if (!e || !p) return MPRC_ERR_NULL;
    t.p = *p;
    t.n_samples = 0;
    t.chirp_rate = t.step_ratio = MPRC_R(0.0);
    t.prbs_taps = 0u;
    for (i = 0; i < MPRC_EXCITATION_LINES_MAX; ++i) t.line_inc[i] = t.line_start[i] = 0u;
    if (p->kind == MPRC_EXCITE_OFF) { /* none: every other field ignored */
        *e = t;
        mprc_excitation_reset(e);
        return MPRC_OK;
    }
    if (!finite_positive(p->ts_s)) return MPRC_ERR_PERIOD;
    if (!(isfinite(p->amplitude) && p->amplitude >= MPRC_R(0.0))) return MPRC_ERR_GAIN;
    if (p->kind < MPRC_EXCITE_OFF || p->kind > MPRC_EXCITE_MULTISINE) return MPRC_ERR_PARAM;
    if (!finite_positive(p->duration_s)) return MPRC_ERR_PARAM;
    samples = mprc_floor(p->duration_s / p->ts_s + MPRC_R(0.5));
    if (!(samples >= MPRC_R(1.0) && samples <= (mprc_real)MPRC_EXCITATION_SAMPLES_MAX)) return MPRC_ERR_PARAM;
    if (p->kind != MPRC_EXCITE_PRBS && p->kind != MPRC_EXCITE_OFF &&
        !(finite_positive(p->f_low_rad_s) && isfinite(p->f_high_rad_s) && p->f_low_rad_s <= p->f_high_rad_s &&
          p->f_high_rad_s * p->ts_s < PI_R && isfinite(p->f_high_rad_s / p->f_low_rad_s)))
        return MPRC_ERR_PARAM;
    t.n_samples = (long)samples;
    if (p->kind == MPRC_EXCITE_STEPPED_SINE) {
        long total = 0;
        mprc_real w;
        if (p->points_per_decade < 1 || p->points_per_decade > 1000 || p->settle_periods < 0 ||
            p->dwell_periods < 1 || p->settle_periods > 1000000 || p->dwell_periods > 1000000)
            return MPRC_ERR_PARAM;
        t.step_ratio = LN10 / (mprc_real)p->points_per_decade;
        for (i = 0;; ++i) {
            const mprc_real m = step_samples(p, t.step_ratio, i, &w);
            if (w > p->f_high_rad_s * (MPRC_R(1.0) + BAND_TOLERANCE)) break;
            if (i >= MPRC_EXCITATION_STEPS_MAX || !(w * p->ts_s < PI_R)) return MPRC_ERR_PARAM;
            if (!(m <= (mprc_real)(t.n_samples - total))) return MPRC_ERR_PARAM; /* does not fit */
            total += (long)m;
        }
    } else if (p->kind == MPRC_EXCITE_CHIRP) {
        if (!(p->f_low_rad_s < p->f_high_rad_s)) return MPRC_ERR_PARAM;
        t.chirp_rate = log_ge1(p->f_high_rad_s / p->f_low_rad_s) / samples;
    } else if (p->kind == MPRC_EXCITE_PRBS) {
        if (p->prbs_order < MPRC_EXCITATION_PRBS_ORDER_MIN || p->prbs_order > MPRC_EXCITATION_PRBS_ORDER_MAX ||
            p->prbs_divider < 1)
            return MPRC_ERR_PARAM;
        t.prbs_taps = prbs_taps[p->prbs_order - MPRC_EXCITATION_PRBS_ORDER_MIN];
    } else if (p->kind == MPRC_EXCITE_MULTISINE) {
        const int nl = p->n_lines;
        mprc_real spacing;
        if (nl < 1 || nl > MPRC_EXCITATION_LINES_MAX) return MPRC_ERR_PARAM;
        spacing = nl > 1 ? log_ge1(p->f_high_rad_s / p->f_low_rad_s) / (mprc_real)(nl - 1) : MPRC_R(0.0);
        for (i = 0; i < nl; ++i) {
            /* -k (k + 1) / (2 N) turn, exactly: the remainder's share of 2^32, rounded down */
            const uint64_t r = (uint64_t)(((long)i * (i + 1)) % (2L * nl));
            t.line_inc[i] = increment(p->f_low_rad_s * mprc_exp((mprc_real)i * spacing) * p->ts_s);
            t.line_start[i] = 0u - (uint32_t)((r << 32) / (uint64_t)(2L * nl));
        }
    }
    *e = t;
    mprc_excitation_reset(e);
    return MPRC_OK;
}

void mprc_excitation_reset(mprc_excitation *e)
{
    int i;
    e->n = 0;
    e->phase = 0u;
    e->inc = 0u;
    e->step = -1;
    e->step_left = 0;
    e->prbs_reg = e->p.kind == MPRC_EXCITE_PRBS ? (uint32_t)((1ul << e->p.prbs_order) - 1ul) : 1u;
    e->prbs_count = 0;
    e->prbs_out = MPRC_R(0.0);
    for (i = 0; i < MPRC_EXCITATION_LINES_MAX; ++i) e->line_phase[i] = e->line_start[i];
}

static uint32_t parity(uint32_t x)
{
    x ^= x >> 16;
    x ^= x >> 8;
    x ^= x >> 4;
    x ^= x >> 2;
    x ^= x >> 1;
    return x & 1u;
}

mprc_real mprc_excitation_step(mprc_excitation *e)
{
    const mprc_excitation_params *p = &e->p;
    const long n = e->n;
    mprc_real y = MPRC_R(0.0);
    int i;
    if (p->kind == MPRC_EXCITE_OFF || n >= e->n_samples) return MPRC_R(0.0);
    e->n = n + 1;
    switch (p->kind) {
    case MPRC_EXCITE_STEPPED_SINE:
        if (e->step_left == 0) { /* the next step, from phase 0; none left: 0 */
            mprc_real w;
            const long m = (long)step_samples(p, e->step_ratio, e->step + 1, &w); /* fits: init */
            if (w > p->f_high_rad_s * (MPRC_R(1.0) + BAND_TOLERANCE)) {
                e->n = e->n_samples;
                return MPRC_R(0.0);
            }
            ++e->step;
            e->step_left = m;
            e->inc = increment(w * p->ts_s);
            e->phase = 0u;
        }
        --e->step_left;
        y = p->amplitude * sin_turn(e->phase);
        e->phase += e->inc;
        break;
    case MPRC_EXCITE_CHIRP:
        y = p->amplitude * sin_turn(e->phase);
        e->phase += increment(p->f_low_rad_s * mprc_exp((mprc_real)n * e->chirp_rate) * p->ts_s);
        break;
    case MPRC_EXCITE_PRBS:
        if (e->prbs_count == 0) {
            const uint32_t r = e->prbs_reg;
            e->prbs_out = (r & 1u) ? p->amplitude : -p->amplitude;
            e->prbs_reg = (r >> 1) | (parity(r & e->prbs_taps) << (p->prbs_order - 1));
            e->prbs_count = p->prbs_divider;
        }
        --e->prbs_count;
        y = e->prbs_out;
        break;
    case MPRC_EXCITE_MULTISINE:
        for (i = 0; i < p->n_lines; ++i) {
            y += sin_turn(e->line_phase[i]);
            e->line_phase[i] += e->line_inc[i];
        }
        y = p->amplitude / (mprc_real)p->n_lines * y;
        break;
    default:
        break;
    }
    return y;
}
