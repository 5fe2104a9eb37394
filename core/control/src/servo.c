#include "mprc/servo.h"
#include "mprc/trig.h"

#define MPRC_PI_R MPRC_R(3.14159265358979323846)

static bool finite_pos(mprc_real v) { return isfinite(v) && v > MPRC_R(0.0); }
static bool finite_nonneg(mprc_real v) { return isfinite(v) && v >= MPRC_R(0.0); }

static mprc_real clamp01(mprc_real v)
{
    return v < MPRC_R(0.0) ? MPRC_R(0.0) : (v > MPRC_R(1.0) ? MPRC_R(1.0) : v);
}

/* The per-sample steps are the inline bodies of pi.h and resonator.h (benchmarks/controller_cost.py:
 * inlining saves about a third of a tick). A speed-loop resonator whose fade is 0 has a zero state
 * (tune clears it) that its step keeps zero, and returns fade * x = +0: skipping it gives the same
 * +0 without the arithmetic. (The current loop updates every lane instead, a silent one being all
 * zeros: no test in the 20 kHz loop; current_resonators.) */
static inline mprc_real res_step(mprc_resonator *r, mprc_real e, bool hold)
{
    return r->fade == MPRC_R(0.0) ? MPRC_R(0.0) : mprc_resonator_step_inline(r, e, hold);
}

static int gcd(int a, int b)
{
    while (b != 0) {
        const int t = a % b;
        a = b;
        b = t;
    }
    return a;
}

/* One of the three angles a resonator or an ESO harmonic may follow (mprc_angle). */
static bool valid_angle(int a)
{
    return a == MPRC_ANGLE_ELECTRICAL || a == MPRC_ANGLE_MECHANICAL || a == MPRC_ANGLE_EXTERNAL;
}

/* The row's check (every one comes before any write: a failed init changes nothing). */
static mprc_status check_row(const mprc_resonator_def *d, mprc_real pole_pairs)
{
    if (d->loop != MPRC_LOOP_CURRENT && d->loop != MPRC_LOOP_SPEED) return MPRC_ERR_PARAM;
    if (!valid_angle((int)d->angle)) return MPRC_ERR_PARAM;
    if (d->order < 1 ||
        (d->angle == MPRC_ANGLE_ELECTRICAL && (mprc_real)d->order * pole_pairs > (mprc_real)MPRC_ELECTRICAL_ORDER_MAX))
        return MPRC_ERR_PARAM;
    if (d->loop == MPRC_LOOP_CURRENT ? (d->axes == 0u || (d->axes & ~(MPRC_AXIS_D | MPRC_AXIS_Q)) != 0u)
                                      : d->axes != 0u)
        return MPRC_ERR_PARAM;
    if (d->low_speed != MPRC_LOW_SPEED_NONE && d->low_speed != MPRC_LOW_SPEED_FADE &&
        d->low_speed != MPRC_LOW_SPEED_HOLD)
        return MPRC_ERR_PARAM;
    if (!finite_nonneg(d->gain)) return MPRC_ERR_GAIN;
    if (d->low_speed != MPRC_LOW_SPEED_NONE &&
        (!finite_nonneg(d->fade_low_rad_s) || !isfinite(d->fade_high_rad_s) ||
         !(d->fade_high_rad_s > d->fade_low_rad_s)))
        return MPRC_ERR_PARAM;
    return mprc_schedule_check(&d->schedule);
}

mprc_status mprc_servo_init(mprc_servo *s, const mprc_servo_params *p)
{
    mprc_eso eso = {0}; /* all zeros without the ESO */
    mprc_status st;
    int i, g;
    if (!s || !p) return MPRC_ERR_NULL;
    if (!finite_pos(p->ts_current_s) || !finite_pos(p->ts_speed_s)) return MPRC_ERR_PERIOD;
    if (!finite_nonneg(p->kp_current_V_per_A) || !finite_nonneg(p->ki_current_V_per_As) ||
        !finite_nonneg(p->kp_speed_As_per_rad) || !finite_nonneg(p->ki_speed_A_per_rad))
        return MPRC_ERR_GAIN;
    if (!finite_pos(p->iq_max_A) || !isfinite(p->v_max_V)) return MPRC_ERR_LIMIT;
    if (!finite_pos(p->pole_pairs) || p->pole_pairs > (mprc_real)MPRC_POLE_PAIRS_MAX ||
        p->pole_pairs != (mprc_real)(int)p->pole_pairs || !(p->hold_decay_s > MPRC_R(0.0)))
        return MPRC_ERR_PARAM; /* hold_decay_s > 0 or +inf; NaN fails */
    if (!mprc_pi_form_valid((int)p->current_form) || !mprc_pi_form_valid((int)p->speed_form))
        return MPRC_ERR_PARAM;
    if (p->n_resonators < 0 || p->n_resonators > MPRC_RES_MAX) return MPRC_ERR_PARAM;
    for (i = 0; i < p->n_resonators; ++i) {
        st = check_row(&p->resonator[i], p->pole_pairs);
        if (st != MPRC_OK) return st;
    }
    if (p->eso.on) { /* its checks, before any write */
        st = mprc_eso_init(&eso, p->eso.bandwidth_rad_s, p->eso.b0_rad_s2_per_A, p->ts_speed_s);
        if (st == MPRC_OK && !finite_nonneg(p->eso.gain_As_per_rad)) st = MPRC_ERR_GAIN;
        if (st == MPRC_OK)
            st = mprc_eso_init_harmonics(&eso, p->eso.n_harmonics, p->eso.harmonic_bandwidth_rad_s,
                                         p->eso.harmonic_min_rad_s);
        for (i = 0; st == MPRC_OK && i < p->eso.n_harmonics; ++i) {
            const mprc_eso_harmonic *h = &p->eso.harmonic[i];
            if (!valid_angle((int)h->angle) || h->order < 1 || h->order > MPRC_ESO_ORDER_MAX)
                st = MPRC_ERR_PARAM;
        }
        if (st != MPRC_OK) return st;
    }
    if (p->n_rc < 0 || p->n_rc > MPRC_RC_MAX) return MPRC_ERR_PARAM;
    for (i = 0; i < p->n_rc; ++i) {
        const mprc_rc_def *d = &p->rc[i];
        mprc_rc probe;
        if ((d->angle != MPRC_ANGLE_MECHANICAL && d->angle != MPRC_ANGLE_EXTERNAL) || d->order < 1 ||
            d->order > MPRC_RC_ORDER_MAX)
            return MPRC_ERR_PARAM;
        st = mprc_rc_init(&probe, d->n_bins, d->gain, d->q, d->lead_samples);
        if (st != MPRC_OK) return st;
    }
    if (p->ff.n_bins != 0) {
        if (p->ff.n_bins < MPRC_FF_BINS_MIN || p->ff.n_bins > MPRC_FF_BINS_MAX ||
            (p->ff.n_bins & (p->ff.n_bins - 1)) != 0 ||
            p->ff.order < 1 || p->ff.order > MPRC_FF_ORDER_MAX)
            return MPRC_ERR_PARAM;
        for (i = 0; i < p->ff.n_bins; ++i)
            if (!isfinite(p->ff.table_A[i])) return MPRC_ERR_PARAM;
    }
    s->ff_bins_per_rad = (mprc_real)(p->ff.order * p->ff.n_bins) / MPRC_R(6.283185307179586);
    s->eso = eso;
    /* exp(-w_c Ts), w_c = k_c b0: the decay of the ADRC switch's difference */
    s->eso_bump_decay = p->eso.on ? mprc_exp(-p->eso.gain_As_per_rad * p->eso.b0_rad_s2_per_A * p->ts_speed_s)
                                  : MPRC_R(0.0);
    for (i = 0; i < p->n_rc; ++i) { /* c = order N / 2 pi: order N is exact in either precision */
        (void)mprc_rc_init(&s->rc[i], p->rc[i].n_bins, p->rc[i].gain, p->rc[i].q, p->rc[i].lead_samples);
        s->rc_bins_per_rad[i] = (mprc_real)(p->rc[i].order * p->rc[i].n_bins) / MPRC_R(6.283185307179586);
    }
    (void)mprc_pi_init(&s->pi_d, p->kp_current_V_per_A, p->ki_current_V_per_As, p->ts_current_s,
                       p->current_form);
    (void)mprc_pi_init(&s->pi_q, p->kp_current_V_per_A, p->ki_current_V_per_As, p->ts_current_s,
                       p->current_form);
    (void)mprc_pi_init(&s->pi_speed, p->kp_speed_As_per_rad, p->ki_speed_A_per_rad, p->ts_speed_s, p->speed_form);
    s->par = p;
    /* the voltage limit's square, +inf without a limit (v_max_V <= 0) */
    s->v_max2_V2 = p->v_max_V > MPRC_R(0.0) ? p->v_max_V * p->v_max_V : (mprc_real)INFINITY;
    /* the groups: loop x (gimbal, external); each row at an integer multiple m of its source
     * speed (electrical: order p), the group's base the gcd of its rows' multiples */
    {
        int base[4] = {0, 0, 0, 0}, mult[MPRC_RES_MAX];
        s->n_current = s->n_speed = 0;
        for (i = 0; i < p->n_resonators; ++i) {
            const mprc_resonator_def *d = &p->resonator[i];
            g = 2 * (int)d->loop + (d->angle == MPRC_ANGLE_EXTERNAL);
            mult[i] = d->angle == MPRC_ANGLE_ELECTRICAL ? d->order * (int)p->pole_pairs : d->order;
            base[g] = gcd(base[g], mult[i]);
            s->row[i].group = g;
            s->row[i].multiple = (mprc_real)mult[i];
            s->row[i].slot = d->loop == MPRC_LOOP_CURRENT ? s->n_current++ : s->n_speed++;
        }
        for (g = 0; g < 4; ++g) {
            s->group[g].base = (mprc_real)base[g];
            s->group[g].ts_s = g < 2 ? p->ts_current_s : p->ts_speed_s;
            /* decay of a held phasor per sample of its loop: |z[n]| = exp(-Ts / tau) |z[n-1]| */
            s->group[g].hold_rm1 = mprc_expm1(-s->group[g].ts_s / p->hold_decay_s);
        }
        for (i = 0; i < p->n_resonators; ++i) s->row[i].power = mult[i] / base[s->row[i].group];
    }
    { /* rows a current step retunes: ceil(rows / (M - 1)), M = ts_speed / ts_current rounded: every
       * current step of the speed period but the speed step's own (M = 1: all rows in that one) */
        const mprc_real m = p->ts_speed_s / p->ts_current_s + MPRC_R(0.5);
        const int steps = m < MPRC_R(2.0) ? 1 : (m > (mprc_real)(MPRC_RES_MAX + 1) ? MPRC_RES_MAX : (int)m - 1);
        s->retune_per_step = (p->n_resonators + steps - 1) / steps;
        s->retune_start = m < MPRC_R(2.0) ? 0 : -s->retune_per_step;
        s->n_rows = p->n_resonators;
    }
    for (i = 0; i < p->n_resonators; ++i) { /* the phases' cos and sin at the schedule points */
        int j;
        for (j = 0; j < p->resonator[i].schedule.n; ++j)
            mprc_sincos(p->resonator[i].schedule.theta_rad[j], &s->sin_point[i][j], &s->cos_point[i][j]);
    }
    mprc_servo_reset(s);
    return MPRC_OK;
}

/* A current-loop lane takes the coefficients of c; absent (its axis not in the row) or faded out
 * (f = 0) it is silent: every field 0 (its state forgotten, and no coefficient left that could turn
 * its zero state non-zero) */
static void lane_set(mprc_resonator_dq *r, int lane, const mprc_resonator *c, bool present)
{
    if (present && c->fade != MPRC_R(0.0)) {
        r->cm1[lane] = c->rot.cm1;
        r->sn[lane] = c->rot.sn;
        r->gc[lane] = c->gc;
        r->gs[lane] = c->gs;
        r->fade[lane] = c->fade;
    } else {
        r->cm1[lane] = r->sn[lane] = r->gc[lane] = r->gs[lane] = r->fade[lane] = MPRC_R(0.0);
        r->x[lane] = r->y[lane] = MPRC_R(0.0);
    }
}

/* f in [0, 1]: the row's low-speed weight at |omega| */
static mprc_real row_fade(const mprc_resonator_def *d, mprc_real omega_abs_rad_s)
{
    return clamp01((omega_abs_rad_s - d->fade_low_rad_s) / (d->fade_high_rad_s - d->fade_low_rad_s));
}

/* The speed step's part of the retune: each angle source's rotation for the measured gimbal speed
 * omega [rad/s] (signed) and the external speed |Omega|, kept with those speeds for the rows' retune
 * (tune_row), which the current steps that follow make (mprc_servo.retune_next). Per group one sin/cos:
 * the base rotation e^{j b omega Ts} for the signed speed (its mirror, sn -> -sn, for |omega|: sin is
 * odd and cos even, and powers keep the mirror). */
static void tune_groups(mprc_servo *s, mprc_real omega_rad_s)
{
    int g;
    for (g = 0; g < 4; ++g) { /* a new speed: a new base rotation (the rotor's seldom changes) */
        mprc_servo_group *gr = &s->group[g];
        const mprc_real speed = (g & 1) ? s->rotor_speed_rad_s : omega_rad_s;
        if (gr->base != MPRC_R(0.0) && speed != gr->speed_rad_s) {
            gr->speed_rad_s = speed;
            gr->rot = mprc_rotation_of(gr->base * speed * gr->ts_s);
        }
    }
    s->retune_omega_rad_s = omega_rad_s;
    s->retune_rotor_rad_s = s->rotor_speed_rad_s;
    s->retune_next = s->retune_start; /* negative: the speed step's own tick retunes no row */
}

/* Retune row i to the speeds of the last tune_groups: its rotation a power of its group's, the phase's
 * cos/sin only when the schedule gives another phase. */
static void tune_row(mprc_servo *s, int i)
{
    const mprc_real omega_rad_s = s->retune_omega_rad_s;
    const mprc_real omega_abs_rad_s = mprc_fabs(omega_rad_s);
    const mprc_resonator_def *d = &s->par->resonator[i];
    mprc_servo_row *sr = &s->row[i];
    const mprc_servo_group *gr = &s->group[sr->group];
    const bool current = d->loop == MPRC_LOOP_CURRENT;
    const bool external = (sr->group & 1) != 0;
    const mprc_real w_rad_s = sr->multiple * (external ? s->retune_rotor_rad_s : omega_abs_rad_s);
    const bool loop_on = current ? s->current_on : s->speed_on;
    const bool on = loop_on && w_rad_s * gr->ts_s < MPRC_PI_R; /* else off: above Nyquist */
    const mprc_real fade = d->low_speed == MPRC_LOW_SPEED_NONE ? MPRC_R(1.0) : row_fade(d, omega_abs_rad_s);
    int near;
    const mprc_real th = mprc_schedule_eval_near_inline(&d->schedule, w_rad_s, &near);
    /* signed rotation (the source's sign: omega for gimbal angles, |Omega| external) */
    mprc_rotation rot = sr->power == 1 ? gr->rot : mprc_rotation_power_inline(gr->rot, sr->power);
    mprc_resonator c; /* the row's coefficients, those of each of its axes (below) */
    if (th != sr->theta_rad) { /* a new phase (NaN after reset: always) */
        /* e^{j th} = e^{j th_near} e^{j (th - th_near)}: the point's cos/sin (init), turned by the
         * rest, |th - th_near| <= half the segment's change (exactly the point's at a point) */
        const mprc_real c0 = s->cos_point[i][near], s0 = s->sin_point[i][near];
        const mprc_real rest = th - d->schedule.theta_rad[near];
        sr->theta_rad = th;
        if (rest == MPRC_R(0.0)) {
            sr->cos_theta = c0;
            sr->sin_theta = s0;
        } else {
            const mprc_rotation t = mprc_rotation_of_series(rest);
            sr->cos_theta = c0 + (t.cm1 * c0 - t.sn * s0);
            sr->sin_theta = s0 + (t.sn * c0 + t.cm1 * s0);
        }
    }
    if (d->low_speed == MPRC_LOW_SPEED_HOLD) {
        /* the handover. z is the phasor of the cancelling output in the angle: it turns by
         * the signed angle, phi = w0 Ts sign(omega). Re z is unchanged by the sign convention:
         * for omega < 0 the phase enters conjugated (e^{-j th}), which gives sample for sample
         * the real part of the |omega| form, z mirrored (y -> -y).
         *   f > 0:  z[n] = e^{j phi} z[n-1] + Ts eps f e^{+-j th} e[n],  u[n] = Re z[n]
         *           (the input fades, the output never: no cancelling output is dumped)
         *   f = 0:  z[n] = (1 + rm1) e^{j phi} z[n-1],  u[n] = Re z[n]   (held in angle)
         *           continuous form dz/dt = (j w0 sign(omega) - 1/tau) z, exact: 1 + rm1 =
         *           exp(-Ts/tau); (1 + rm1) e^{j phi} - 1 = cm1 + rm1 (1 + cm1) + j sn (1 + rm1). */
        const mprc_real sn_th = (!external && omega_rad_s < MPRC_R(0.0)) ? -sr->sin_theta : sr->sin_theta;
        if (!on) {
            mprc_resonator_tune_cs_inline(&c, rot, sr->cos_theta, sr->sin_theta, d->gain, gr->ts_s, MPRC_R(0.0));
        } else {
            if (fade == MPRC_R(0.0)) {
                rot.cm1 = rot.cm1 + gr->hold_rm1 * (MPRC_R(1.0) + rot.cm1);
                rot.sn = rot.sn * (MPRC_R(1.0) + gr->hold_rm1);
            }
            mprc_resonator_tune_cs_inline(&c, rot, sr->cos_theta, sn_th, d->gain * fade, gr->ts_s, MPRC_R(1.0));
        }
    } else {
        /* z[n] = e^{j w0 Ts} z[n-1] + Ts eps f e^{j th} e[n],  u[n] = f Re z[n]  (f = 1: NONE) */
        if (!external && omega_rad_s < MPRC_R(0.0)) rot.sn = -rot.sn; /* |omega| */
        mprc_resonator_tune_cs_inline(&c, rot, sr->cos_theta, sr->sin_theta, d->gain, gr->ts_s,
                                      on ? fade : MPRC_R(0.0));
    }
    /* a resonator faded out to zero (or off) forgets its state, so it restarts without a bump;
     * a held one keeps its output weight 1 and with it its state; an absent axis is silent */
    if (current) {
        lane_set(&s->current[sr->slot], 0, &c, (d->axes & MPRC_AXIS_D) != 0u);
        lane_set(&s->current[sr->slot], 1, &c, (d->axes & MPRC_AXIS_Q) != 0u);
    } else {
        mprc_resonator *r = &s->speed[sr->slot];
        r->rot = c.rot;
        r->gc = c.gc;
        r->gs = c.gs;
        r->fade = c.fade;
        if (r->fade == MPRC_R(0.0)) mprc_resonator_reset(r);
    }
}

/* Out of line where the compiler allows saying so: the current step calls it last, as a jump, and keeps
 * no register for it (inlined, its loop made every current step save and restore registers: 17 of the
 * x86-64 tick's 206 instructions, benchmarks/controller_cost.py). */
#if defined(__GNUC__)
#define MPRC_OUT_OF_LINE __attribute__((noinline))
#else
#define MPRC_OUT_OF_LINE
#endif

/* n steps of the pending retune, in bank order: a row each, none while retune_next is negative (the
 * speed step's own tick). */
MPRC_OUT_OF_LINE static void tune_rows(mprc_servo *s, int n)
{
    for (; n > 0 && s->retune_next < s->n_rows; --n, ++s->retune_next)
        if (s->retune_next >= 0) tune_row(s, s->retune_next);
}

/* Switched off at once: state and gains to zero, so that it stays silent until it is switched
 * on again and retuned (after the next speed step). */
static void silence(mprc_resonator *r)
{
    mprc_resonator_reset(r);
    r->gc = r->gs = r->fade = MPRC_R(0.0);
}

static void silence_dq(mprc_resonator_dq *r)
{
    int lane;
    for (lane = 0; lane < 2; ++lane)
        r->cm1[lane] = r->sn[lane] = r->gc[lane] = r->gs[lane] = r->fade[lane] = r->x[lane] = r->y[lane] =
            MPRC_R(0.0);
}

void mprc_servo_reset(mprc_servo *s)
{
    int i;
    mprc_pi_reset(&s->pi_d);
    mprc_pi_reset(&s->pi_q);
    mprc_pi_reset(&s->pi_speed);
    mprc_eso_reset(&s->eso);
    s->eso_engage = false;
    s->eso_bump_A = MPRC_R(0.0);
    for (i = 0; i < s->par->n_rc; ++i) mprc_rc_reset(&s->rc[i], s->rc_table[i]);
    s->rc_primed = false;
    s->gimbal_angle_rad = s->rotor_angle_rad = s->rc_gimbal_prev_rad = MPRC_R(0.0);
    s->rotor_speed_rad_s = MPRC_R(0.0);
    s->iq_ref_A = MPRC_R(0.0);
    s->current_on = s->speed_on = false;
    s->current_saturated = s->speed_saturated = false;
    s->fault = 0u;
    for (i = 0; i < MPRC_RES_MAX; ++i) {
        silence_dq(&s->current[i]);
        silence(&s->speed[i]);
        s->row[i].theta_rad = (mprc_real)NAN; /* no phase yet: the first retune takes cos and sin */
    }
    for (i = 0; i < 4; ++i) s->group[i].speed_rad_s = (mprc_real)NAN; /* no rotation yet */
    tune_groups(s, MPRC_R(0.0)); /* every row at once */
    tune_rows(s, s->n_rows - s->retune_next);
}

mprc_status mprc_servo_preload(mprc_servo *s, mprc_real iq_A, mprc_real ud_V, mprc_real uq_V)
{
    const mprc_real vmax = s->par->v_max_V;
    if (!isfinite(iq_A) || !isfinite(ud_V) || !isfinite(uq_V) || mprc_fabs(iq_A) > s->par->iq_max_A ||
        (vmax > MPRC_R(0.0) && ud_V * ud_V + uq_V * uq_V > vmax * vmax))
        return MPRC_ERR_PARAM; /* outside the limits the controller could hold: nothing changes */
    /* zero error then holds the outputs in every form (servo.h) */
    s->pi_speed.x = s->pi_speed.x_prev = iq_A;
    s->pi_d.x = s->pi_d.x_prev = ud_V;
    s->pi_q.x = s->pi_q.x_prev = uq_V;
    s->pi_speed.e_prev = s->pi_d.e_prev = s->pi_q.e_prev = MPRC_R(0.0);
    s->iq_ref_A = iq_A;
    return MPRC_OK;
}

void mprc_servo_enable(mprc_servo *s, bool current_on, bool speed_on)
{
    int i;
    for (i = 0; i < s->n_current && current_on != s->current_on; ++i) silence_dq(&s->current[i]);
    for (i = 0; i < s->n_speed && speed_on != s->speed_on; ++i) silence(&s->speed[i]);
    if (speed_on != s->speed_on) { /* the tables restart empty */
        for (i = 0; i < s->par->n_rc; ++i) mprc_rc_reset(&s->rc[i], s->rc_table[i]);
        s->rc_primed = false;
    }
    if (s->par->eso.on && speed_on != s->speed_on) {
        /* the observer runs on (from init); the switch to its law is bumpless: on, the next speed step
         * makes it (eso_engage); off, the PI's integrator takes the command the ESO law gave, so that
         * the PI goes on from it: the ADRC law's last command (as mprc_servo_preload), or beside the PI
         * its compensation -f^/b0 */
        s->eso_engage = speed_on;
        s->eso_bump_A = MPRC_R(0.0);
        if (!speed_on) {
            mprc_pi *pi = &s->pi_speed;
            if (s->par->eso.gain_As_per_rad > MPRC_R(0.0)) {
                pi->x = pi->x_prev = s->iq_ref_A;
                pi->e_prev = MPRC_R(0.0);
            } else {
                const mprc_real comp = -s->eso.inv_b0 * mprc_eso_estimate(&s->eso);
                pi->x = pi->x + comp;
                pi->x_prev = pi->x_prev + comp;
            }
        }
    }
    s->current_on = current_on;
    s->speed_on = speed_on;
}

void mprc_servo_set_rotor_speed(mprc_servo *s, mprc_real rotor_speed_rad_s)
{
    if (!isfinite(rotor_speed_rad_s)) {
        s->fault |= MPRC_FAULT_ROTOR_INPUT;
        return;
    }
    s->rotor_speed_rad_s = mprc_fabs(rotor_speed_rad_s);
}

void mprc_servo_set_angle(mprc_servo *s, mprc_real theta_m_rad)
{
    if (!isfinite(theta_m_rad)) {
        s->fault |= MPRC_FAULT_SPEED_INPUT;
        return;
    }
    s->gimbal_angle_rad = theta_m_rad;
}

/* a mod 2 pi in [0, 2 pi); 0 where that fails (a non-finite angle: a finite but absurd rotor speed
 * integrated to inf; the rounding of a huge a), so that a table index is never cast from NaN */
static mprc_real mod_2pi(mprc_real a)
{
    const mprc_real two_pi = MPRC_R(6.283185307179586);
    const mprc_real r = a - two_pi * mprc_floor(a / two_pi);
    return (r >= MPRC_R(0.0) && r < two_pi) ? r : MPRC_R(0.0);
}

/* The ESO's harmonics' frequencies [rad/s] at the measured gimbal speed |omega| and |Omega|: order p |omega|
 * (electrical), order |omega| (mechanical), order |Omega| (external) */
static void eso_tune(mprc_servo *s, mprc_real omega_abs_rad_s)
{
    mprc_real w[MPRC_ESO_HARMONICS_MAX];
    int k;
    for (k = 0; k < s->par->eso.n_harmonics; ++k) {
        const mprc_eso_harmonic *h = &s->par->eso.harmonic[k];
        const mprc_real order = (mprc_real)h->order;
        w[k] = h->angle == MPRC_ANGLE_EXTERNAL ? order * s->rotor_speed_rad_s
               : h->angle == MPRC_ANGLE_ELECTRICAL ? (order * s->par->pole_pairs) * omega_abs_rad_s
                                                    : order * omega_abs_rad_s;
    }
    mprc_eso_tune(&s->eso, w);
}

/* d in (-2 pi, 2 pi) (a difference of two angles in [0, 2 pi)) wrapped into [-pi, pi] */
static mprc_real wrap_pi(mprc_real d)
{
    const mprc_real pi = MPRC_PI_R, two_pi = MPRC_R(6.283185307179586);
    return d > pi ? d - two_pi : (d < -pi ? d + two_pi : d);
}

/* The repetitive controllers of one speed sample at the gimbal angle theta in [0, 2 pi) (reduced once
 * per sample for every table) and the rotor angle phi_r[n] (phi_r[n-1] = rotor_prev):
 * e_PI = e + sum_r RC_r(x_r, e)  (plug-in repetitive control, mprc/rc.h), each table at x = c theta
 * (c = order N / 2 pi [bins/rad]; x in [0, order N), its index mod N: the order's reduction is the
 * mask), having moved dx = c wrap(theta[n] - theta[n-1]) into [-pi, pi] (the rotor's tables: c phi_r
 * and c wrap(phi_r[n] - phi_r[n-1])). Returns e_PI. */
static mprc_real rc_tables(mprc_servo *s, mprc_real theta, mprc_real e, bool hold, mprc_real rotor_prev)
{
    const bool learn = !hold && s->rc_primed;
    /* the two angle sources, [0] the gimbal's, [1] the rotor's (mprc_rc_def.angle), and their increments */
    const mprc_real angle[2] = {theta, s->rotor_angle_rad};
    const mprc_real d_angle[2] = {wrap_pi(theta - s->rc_gimbal_prev_rad), wrap_pi(s->rotor_angle_rad - rotor_prev)};
    mprc_real e_pi = e;
    int k;
    for (k = 0; k < s->par->n_rc; ++k) {
        const int src = s->par->rc[k].angle == MPRC_ANGLE_EXTERNAL;
        const mprc_real c = s->rc_bins_per_rad[k], x = c * angle[src];
        e_pi = e_pi + mprc_table_read_inline(s->rc_table[k], s->rc[k].mask, x);
        if (learn) mprc_rc_update_inline(&s->rc[k], s->rc_table[k], x, c * d_angle[src], e);
    }
    s->rc_gimbal_prev_rad = theta;
    s->rc_primed = true;
    return e_pi;
}

mprc_real mprc_servo_speed_step(mprc_servo *s, mprc_real omega_ref_rad_s, mprc_real omega_meas_rad_s)
{
    const mprc_real lim = s->par->iq_max_A;
    const bool hold = s->speed_saturated;
    const bool eso = s->par->eso.on != 0;
    const bool adrc = eso && s->par->eso.gain_As_per_rad > MPRC_R(0.0);
    bool pi_stepped = true;
    mprc_real e, e_pi, u, u_pi = MPRC_R(0.0), f = MPRC_R(0.0), out, rotor_prev, ff = MPRC_R(0.0);
    int k;
    if (!isfinite(omega_ref_rad_s) || !isfinite(omega_meas_rad_s)) {
        s->fault |= MPRC_FAULT_SPEED_INPUT;
        return s->iq_ref_A; /* hold the last command */
    }
    if (s->retune_next < s->n_rows) /* the last period's rows not yet retuned */
        tune_rows(s, s->n_rows - s->retune_next);
    tune_groups(s, omega_meas_rad_s); /* the rows follow in the current steps */
    e = omega_ref_rad_s - omega_meas_rad_s;
    e_pi = e;
    /* d phi_r/dt = |Omega|; forward Euler: phi_r[n] = phi_r[n-1] + |Omega| Ts (mod 2 pi), for the
     * repetitive controllers only (without them it stays 0) */
    rotor_prev = s->rotor_angle_rad;
    if (s->par->n_rc != 0) s->rotor_angle_rad = mod_2pi(rotor_prev + s->rotor_speed_rad_s * s->par->ts_speed_s);
    if ((s->par->n_rc != 0 || s->par->ff.n_bins != 0) && s->speed_on) {
        const mprc_real theta = mod_2pi(s->gimbal_angle_rad); /* once per sample for every table */
        if (s->par->n_rc != 0) e_pi = rc_tables(s, theta, e, hold, rotor_prev);
        /* FF(x), x = c theta (c = order N / 2 pi): the calibrated feedforward [A] */
        if (s->par->ff.n_bins != 0)
            ff = mprc_table_read_inline(s->par->ff.table_A, (unsigned)(s->par->ff.n_bins - 1), s->ff_bins_per_rad * theta);
    }
    /* the observer runs at every step from init, its input the last command: f^[n] (mprc/eso.h) */
    if (eso) {
        if (s->par->eso.n_harmonics > 0) eso_tune(s, mprc_fabs(omega_meas_rad_s));
        f = mprc_eso_step(&s->eso, omega_meas_rad_s, s->iq_ref_A);
    }
    /* iq_ref = (Kvp + Kvi/s) e_PI + sum_k eps_k R_k(s) e   (eq. 24: eps_v [R_60(s) + eps_Omega R_Omega(s)]);
     * the ADRC law k_c e_PI in place of the PI once the ESO is on (the PI stepped once more at the switch) */
    if (adrc && s->speed_on && !s->eso_engage) {
        u = s->par->eso.gain_As_per_rad * e_pi;
        pi_stepped = false;
    } else {
        u = u_pi = mprc_pi_step_inline(&s->pi_speed, e_pi);
    }
    for (k = 0; k < s->n_speed; ++k) u = u + res_step(&s->speed[k], e, hold);
    if (s->par->ff.n_bins != 0 && s->speed_on) u = u + ff; /* u = u + FF(x) */
    /* u = u - f^[n] / b0 while the ESO is on */
    if (eso && s->speed_on) {
        if (s->eso_engage) {
            /* the bumpless switch: this step gives the PI law's command u; the ESO law's would be
             * u_eso = u - [adrc] (u_PI - k_c e_PI) - f^ / b0, and its difference delta = u_eso - u goes,
             * with the ADRC law, to a term b = -delta added to its command that decays at the loop's
             * bandwidth (below; shifting the estimate instead excites the observer's slow harmonic
             * modes), beside the PI to its integrator (x -= delta, for good) */
            const mprc_real delta = (adrc ? s->par->eso.gain_As_per_rad * e_pi - u_pi : MPRC_R(0.0)) -
                                    s->eso.inv_b0 * f;
            s->eso_engage = false;
            if (adrc) {
                s->eso_bump_A = -delta;
            } else {
                s->pi_speed.x = s->pi_speed.x - delta;
                s->pi_speed.x_prev = s->pi_speed.x_prev - delta;
            }
        } else {
            /* ADRC: the switch's difference b decays at the loop's bandwidth w_c = k_c b0 (db/dt = -w_c b,
             * exact: b[n] = exp(-w_c Ts) b[n-1]), an input of the loop, not a state of it */
            u = u - s->eso.inv_b0 * f;
            if (adrc) {
                s->eso_bump_A = s->eso_bump_decay * s->eso_bump_A;
                u = u + s->eso_bump_A;
            }
        }
    }
    if (!isfinite(u)) { /* a state overflowed (an ESO whose resonant terms crowd, say): hold, raise the fault */
        s->fault |= MPRC_FAULT_SPEED_STATE;
        return s->iq_ref_A;
    }
    out = u > lim ? lim : (u < -lim ? -lim : u);
    s->speed_saturated = out != u;
    if (s->speed_saturated && e_pi * u > MPRC_R(0.0) && pi_stepped) mprc_pi_undo_inline(&s->pi_speed);
    s->iq_ref_A = out;
    return out;
}

/* ud += sum_k R_k,d(ed), uq += sum_k R_k,q(eq) in bank order, both axes of a row in one lane-wise
 * update; every lane is updated (a silent one stays zero and adds +0, as a skipped one would) */
static inline void current_resonators(mprc_servo *s, mprc_real ed, mprc_real eq, mprc_real *ud, mprc_real *uq,
                                      bool hold)
{
    mprc_real sd = *ud, sq = *uq;
    int k;
    for (k = 0; k < s->n_current; ++k) {
        mprc_resonator_dq *r = &s->current[k];
        mprc_resonator_advance(r->cm1[0], r->sn[0], r->gc[0], r->gs[0], &r->x[0], &r->y[0], ed, hold);
        mprc_resonator_advance(r->cm1[1], r->sn[1], r->gc[1], r->gs[1], &r->x[1], &r->y[1], eq, hold);
        sd = sd + r->fade[0] * r->x[0];
        sq = sq + r->fade[1] * r->x[1];
    }
    *ud = sd;
    *uq = sq;
}

/* The current step's control law (mprc_servo_current_step without the retune) */
static inline void current_control(mprc_servo *s, mprc_real iq_ref_A, mprc_real id_A, mprc_real iq_A,
                                   mprc_real u_V[2])
{
    const mprc_real vmax = s->par->v_max_V;
    const bool hold = s->current_saturated;
    /* a non-finite input: x - x is NaN for x = +-inf or NaN and +0 else (one test for the three) */
    const mprc_real probe = (iq_ref_A - iq_ref_A) + (id_A - id_A) + (iq_A - iq_A);
    mprc_real ed, eq, ud, uq, mag2;
    if (probe != probe) {
        s->fault |= MPRC_FAULT_CURRENT_INPUT;
        u_V[0] = u_V[1] = MPRC_R(0.0); /* safe output: no voltage */
        return;
    }
    ed = -id_A; /* id_ref = 0 */
    eq = iq_ref_A - iq_A;
    /* u = (Kp + Ki/s) e + sum_k eps_k R_k(s) e   (eq. 14: eps_i [R_6p(s) + R_12p(s)]), on each axis */
    /* the PI terms first, with one test of the form for both axes (init gives both the same) */
    if (s->pi_d.form == MPRC_PI_BACKWARD) {
        ud = mprc_pi_step_backward_inline(&s->pi_d, ed);
        uq = mprc_pi_step_backward_inline(&s->pi_q, eq);
    } else {
        ud = mprc_pi_step_inline(&s->pi_d, ed);
        uq = mprc_pi_step_inline(&s->pi_q, eq);
    }
    /* the resonators, hold a constant in each call (the anti-windup test only while saturated) */
    if (hold)
        current_resonators(s, ed, eq, &ud, &uq, true);
    else
        current_resonators(s, ed, eq, &ud, &uq, false);
    mag2 = ud * ud + uq * uq;
    s->current_saturated = mag2 > s->v_max2_V2;
    if (s->current_saturated) {
        const mprc_real k2 = vmax / mprc_sqrt(mag2);
        if (ed * ud > MPRC_R(0.0)) mprc_pi_undo_inline(&s->pi_d);
        if (eq * uq > MPRC_R(0.0)) mprc_pi_undo_inline(&s->pi_q);
        ud *= k2;
        uq *= k2;
    }
    u_V[0] = ud;
    u_V[1] = uq;
}

void mprc_servo_current_step(mprc_servo *s, mprc_real iq_ref_A, mprc_real id_A, mprc_real iq_A,
                             mprc_real u_V[2])
{
    current_control(s, iq_ref_A, id_A, iq_A, u_V);
    /* after the outputs, the speed step's retune, spread (servo.h): none in the speed step's own tick,
     * then retune_per_step rows a tick; nothing of the control law is kept across the call, and a tick
     * with no row pending pays one comparison */
    if (s->retune_next < s->n_rows) tune_rows(s, s->retune_per_step);
}

uint32_t mprc_servo_fault(const mprc_servo *s) { return s->fault; }
