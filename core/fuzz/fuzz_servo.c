/* libFuzzer harness over the controller's API (mprc_servo_*), for ASan + UBSan builds.
 *
 *   clang -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all [-DMPRC_USE_FLOAT] \
 *       -Icore/control/include core/fuzz/fuzz_servo.c core/control/src/pi.c core/control/src/eso.c core/control/src/rc.c core/control/src/resonator.c core/control/src/servo.c core/control/src/trig.c -lm \
 *       -o fuzz_servo
 *   ./fuzz_servo -max_total_time=600 corpus/          (see core/fuzz/README.md)
 *
 * The input bytes are read as a program: first the parameters of mprc_servo_init, then up to
 * MAX_OPS calls (rotor speed, speed step, current step, enable, preload, reset, re-init, and the
 * building blocks alone: rotation, resonator tune/step, PI init/step/undo, schedule eval). Every
 * number is drawn either from a plausible range for its field or as a special value (NaN, +-Inf,
 * +-0, the largest and smallest normal, a subnormal, a raw bit pattern), so parameters, inputs and
 * resonant frequencies jump anywhere. Schedules get 0..MPRC_SCHEDULE_MAX+1 points, mostly
 * increasing. Checked, besides what the sanitizers check (memory, undefined behaviour):
 *   1. init returns MPRC_OK exactly when the parameters pass the checks servo.h documents, and
 *      otherwise a status among mprc_status's; a rejected init leaves a running servo untouched
 *      only in the sense that the harness stops using it (init is all or nothing for the caller).
 *   2. a non-finite input raises its fault bit; a current step with one writes u = (0, 0); a
 *      speed step with one returns the last iq_ref.
 *   3. |iq_ref| <= iq_max_A after a speed step with finite inputs, and |u_dq| <= v_max_V (when
 *      VMAX_MIN < v_max_V < VMAX_MAX), up to rounding.
 *   4. when every parameter and input came from the plausible ranges (the "sane" runs: what a
 *      drive sees), every output is finite.
 *   5. the PI forms (pi.h; current_form and speed_form drawn among the three, and with specials
 *      sometimes an unknown value that init must refuse): a PI undo restores x[n-1]; forward
 *      Euler outputs kp e[n] + x[n-1]; Tustin keeps e[n] for the next step; a preload leaves
 *      e[n-1] = 0 in every PI.
 * A failed check aborts (a crash for libFuzzer, with the input saved). */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mprc/servo.h"
#include "fuzz_stream.h"

#define MAX_OPS 4000

/* The voltage limit compares squares, u_d^2 + u_q^2 > v_max^2: below about sqrt(smallest
 * normal) v_max^2 underflows, above sqrt(largest) it overflows, and the limit cannot be
 * enforced. The check of |u| <= v_max is made between (core/fuzz/README.md, finding 2). */
#define VMAX_MIN ((mprc_real)(16.0 * sqrt((double)REAL_MIN)))
#define VMAX_MAX ((mprc_real)(sqrt((double)REAL_MAX) / 16.0))


/* The PI forms pi.h documents (written out here, not mprc_pi_form_valid: the check is the test). */
static int form_known(int f) { return f == MPRC_PI_BACKWARD || f == MPRC_PI_FORWARD || f == MPRC_PI_TUSTIN; }

/* A PI form: one of the three, or (with specials, 1 in 16) an unknown value, which init refuses. */
static mprc_pi_form draw_form(stream *s)
{
    const uint8_t b = u8(s);
    if (s->special && b % 16 == 15) return (mprc_pi_form)(3 + b % 7);
    return (mprc_pi_form)(b % 3);
}

static int schedule_valid(const mprc_schedule *sc)
{
    int j;
    if (sc->n < 1 || sc->n > MPRC_SCHEDULE_MAX) return 0;
    for (j = 0; j < sc->n; ++j) {
        if (!isfinite(sc->w_rad_s[j]) || !isfinite(sc->theta_rad[j])) return 0;
        if (j > 0 && !(sc->w_rad_s[j] > sc->w_rad_s[j - 1])) return 0;
    }
    return 1;
}

/* The checks servo.h and resonator.h document for mprc_servo_init. */
static int params_valid(const mprc_servo_params *p)
{
    int i;
    if (!finite_pos(p->ts_current_s) || !finite_pos(p->ts_speed_s)) return 0;
    if (!finite_nonneg(p->kp_current_V_per_A) || !finite_nonneg(p->ki_current_V_per_As) ||
        !finite_nonneg(p->kp_speed_As_per_rad) || !finite_nonneg(p->ki_speed_A_per_rad))
        return 0;
    if (!finite_pos(p->iq_max_A) || !isfinite(p->v_max_V)) return 0;
    if (!finite_pos(p->pole_pairs) || p->pole_pairs > (mprc_real)MPRC_POLE_PAIRS_MAX ||
        p->pole_pairs != (mprc_real)(int)p->pole_pairs ||
        !(p->hold_decay_s > MPRC_R(0.0)))
        return 0;
    if (!form_known((int)p->current_form) || !form_known((int)p->speed_form)) return 0;
    if (p->n_resonators < 0 || p->n_resonators > MPRC_RES_MAX) return 0;
    for (i = 0; i < p->n_resonators; ++i) {
        const mprc_resonator_def *d = &p->resonator[i];
        if ((int)d->loop < 0 || (int)d->loop > 1 || (int)d->angle < 0 || (int)d->angle > 2) return 0;
        if (d->order < 1 || (d->angle == MPRC_ANGLE_ELECTRICAL && (mprc_real)d->order * p->pole_pairs >
                                                               (mprc_real)MPRC_ELECTRICAL_ORDER_MAX))
            return 0;
        if (d->loop == MPRC_LOOP_CURRENT ? (d->axes < 1u || d->axes > 3u) : d->axes != 0u) return 0;
        if ((int)d->low_speed < 0 || (int)d->low_speed > 2 || !finite_nonneg(d->gain)) return 0;
        if (d->low_speed != MPRC_LOW_SPEED_NONE &&
            (!finite_nonneg(d->fade_low_rad_s) || !isfinite(d->fade_high_rad_s) ||
             !(d->fade_high_rad_s > d->fade_low_rad_s)))
            return 0;
        if (!schedule_valid(&d->schedule)) return 0;
    }
    if (p->n_rc < 0 || p->n_rc > MPRC_RC_MAX) return 0;
    for (i = 0; i < p->n_rc; ++i) { /* rc.h and servo.h */
        const mprc_rc_def *r = &p->rc[i];
        if ((r->angle != MPRC_ANGLE_MECHANICAL && r->angle != MPRC_ANGLE_EXTERNAL) || r->order < 1 ||
            r->order > MPRC_RC_ORDER_MAX)
            return 0;
        if (r->n_bins < MPRC_RC_BINS_MIN || r->n_bins > MPRC_RC_BINS_MAX || (r->n_bins & (r->n_bins - 1)) != 0)
            return 0;
        if (!isfinite(r->gain) || r->gain < MPRC_R(0.0) || r->gain > (mprc_real)MPRC_RC_GAIN_MAX || !isfinite(r->q) ||
            !(r->q > MPRC_R(0.0)) || r->q > MPRC_R(1.0) || !isfinite(r->lead_samples) ||
            mprc_fabs(r->lead_samples) > (mprc_real)MPRC_RC_LEAD_MAX)
            return 0;
    }
    if (p->ff.n_bins != 0) { /* ff.h mprc_ff_def */
        if (p->ff.n_bins < MPRC_FF_BINS_MIN || p->ff.n_bins > MPRC_FF_BINS_MAX ||
            (p->ff.n_bins & (p->ff.n_bins - 1)) != 0 ||
            p->ff.order < 1 || p->ff.order > MPRC_FF_ORDER_MAX)
            return 0;
        for (i = 0; i < p->ff.n_bins; ++i)
            if (!isfinite(p->ff.table_A[i])) return 0;
    }
    if (p->eso.on && (!finite_pos(p->eso.bandwidth_rad_s) ||
                      !(p->eso.bandwidth_rad_s * p->ts_speed_s < (mprc_real)MPRC_ESO_BANDWIDTH_TS_MAX) ||
                      !finite_pos(p->eso.b0_rad_s2_per_A)))
        return 0;
    if (p->eso.on) { /* eso.h: k_c >= 0; 0..MPRC_ESO_HARMONICS_MAX harmonics, w_h Ts < MPRC_ESO_BANDWIDTH_TS_MAX */
        if (!isfinite(p->eso.gain_As_per_rad) || p->eso.gain_As_per_rad < MPRC_R(0.0)) return 0;
        if (p->eso.n_harmonics < 0 || p->eso.n_harmonics > MPRC_ESO_HARMONICS_MAX) return 0;
        if (p->eso.n_harmonics > 0 &&
            (!finite_pos(p->eso.harmonic_bandwidth_rad_s) ||
             !(p->eso.harmonic_bandwidth_rad_s * p->ts_speed_s < (mprc_real)MPRC_ESO_BANDWIDTH_TS_MAX) ||
             !finite_pos(p->eso.harmonic_min_rad_s)))
            return 0;
        for (i = 0; i < p->eso.n_harmonics; ++i) {
            const mprc_eso_harmonic *h = &p->eso.harmonic[i];
            if ((h->angle != MPRC_ANGLE_ELECTRICAL && h->angle != MPRC_ANGLE_MECHANICAL &&
                 h->angle != MPRC_ANGLE_EXTERNAL) || h->order < 1 || h->order > MPRC_ESO_ORDER_MAX)
                return 0;
        }
    }
    return 1;
}

static void draw_schedule(stream *s, mprc_schedule *sc)
{
    int j;
    const uint8_t b = u8(s);
    mprc_real w = value(s, 0.0, 100.0);
    sc->n = b & 0x80 ? (int)(b % (MPRC_SCHEDULE_MAX + 2)) : 1 + (int)(b % 4); /* 0..49, mostly 1..4 */
    if (!s->special && (sc->n < 1 || sc->n > MPRC_SCHEDULE_MAX)) sc->n = 1 + (int)(b % MPRC_SCHEDULE_MAX);
    if (sc->n < 1 || sc->n > MPRC_SCHEDULE_MAX) s->sane = 0;
    sc->interpolate = (u8(s) & 1) != 0;
    for (j = 0; j < MPRC_SCHEDULE_MAX; ++j) {
        if (j < sc->n) {
            sc->w_rad_s[j] = w;
            sc->theta_rad[j] = value(s, -4.0, 4.0);
            w += (s->special && u8(s) == 0) ? -MPRC_R(1.0) : value(s, 1e-3, 1e4); /* sometimes not increasing */
        } else {
            sc->w_rad_s[j] = sc->theta_rad[j] = MPRC_R(0.0);
        }
    }
}

static void draw_params(stream *s, mprc_servo_params *p)
{
    int i;
    memset(p, 0, sizeof *p);
    p->ts_current_s = value(s, 1e-6, 1e-3);
    p->ts_speed_s = value(s, 1e-5, 1e-1);
    p->kp_current_V_per_A = value(s, 0.0, 1e3);
    p->ki_current_V_per_As = value(s, 0.0, 1e6);
    p->kp_speed_As_per_rad = value(s, 0.0, 1e3);
    p->ki_speed_A_per_rad = value(s, 0.0, 1e5);
    p->v_max_V = value(s, -1.0, 1e3);
    p->iq_max_A = value(s, 1e-3, 1e3);
    p->pole_pairs = (mprc_real)(1 + u8(s) % 50); /* an integer; a special: any value */
    if (s->special && u8(s) == 0) p->pole_pairs = value(s, 0.5, 100.0);
    p->hold_decay_s = value(s, -1.0, 100.0); /* <= 0 is refused; +inf (a special) is no decay */
    p->current_form = draw_form(s);
    p->speed_form = draw_form(s);
    p->n_resonators = (int)(u8(s) % (MPRC_RES_MAX + 1));
    if (s->special && u8(s) == 0) p->n_resonators = MPRC_RES_MAX + 1 + (int)(u8(s) % 3); /* refused */
    for (i = 0; i < MPRC_RES_MAX; ++i) {
        mprc_resonator_def *d = &p->resonator[i];
        const uint8_t b = u8(s);
        d->loop = (mprc_loop)(b & 1);
        d->angle = (mprc_angle)((b >> 1) % 3);
        d->order = 1 + (int)(u8(s) % 24);
        d->axes = d->loop == MPRC_LOOP_CURRENT ? 1u + (uint32_t)(u8(s) % 3) : 0u;
        d->low_speed = (mprc_low_speed)(u8(s) % 3);
        if (s->special && u8(s) == 0) { /* an invalid row, refused */
            d->order = -(int)(u8(s) % 3);
            d->loop = (mprc_loop)(2 + u8(s) % 3);
        }
        d->gain = value(s, 0.0, d->loop == MPRC_LOOP_CURRENT ? 1e6 : 1e5);
        d->fade_low_rad_s = value(s, 0.0, 10.0);
        d->fade_high_rad_s = d->fade_low_rad_s + value(s, 1e-6, 10.0);
        draw_schedule(s, &d->schedule);
    }
    {
        mprc_eso_params eo; /* the disturbance observer: on or off */
        eo.on = (u8(s) % 2) != 0;
        eo.bandwidth_rad_s = value(s, 0.0, 2e4);
        eo.b0_rad_s2_per_A = value(s, 0.0, 1e4);
        eo.gain_As_per_rad = (u8(s) & 1) ? value(s, 0.0, 100.0) : MPRC_R(0.0); /* ADRC, or beside the PI */
        /* its resonant terms: mostly 0..MPRC_ESO_HARMONICS_MAX valid ones at orders whose frequencies pass
         * 0, each other and Nyquist as the speeds jump; sometimes too many, an unknown angle or order 0 */
        eo.n_harmonics = (int)(u8(s) % (MPRC_ESO_HARMONICS_MAX + 1));
        if (s->special && u8(s) == 0) eo.n_harmonics = MPRC_ESO_HARMONICS_MAX + 1 + (int)(u8(s) % 3);
        for (i = 0; i < MPRC_ESO_HARMONICS_MAX; ++i) {
            eo.harmonic[i].angle = (mprc_angle)(u8(s) % 3);
            eo.harmonic[i].order = 1 + (int)(u8(s) % 120);
            if (s->special && u8(s) == 0) {
                eo.harmonic[i].angle = (mprc_angle)(3 + u8(s) % 3);
                eo.harmonic[i].order = -(int)(u8(s) % 2);
            }
        }
        eo.harmonic_bandwidth_rad_s = value(s, 0.0, 2e4);
        eo.harmonic_min_rad_s = value(s, 1.0, 100.0);
        p->eso = eo;
    }
    p->n_rc = (int)(u8(s) % (MPRC_RC_MAX + 1));
    if (s->special && u8(s) == 0) p->n_rc = MPRC_RC_MAX + 1 + (int)(u8(s) % 3); /* refused */
    for (i = 0; i < MPRC_RC_MAX; ++i) {
        mprc_rc_def rd; /* a repetitive controller: mostly valid, sometimes not (init refuses it) */
        const uint8_t b = u8(s);
        rd.angle = (b & 1) ? MPRC_ANGLE_EXTERNAL : MPRC_ANGLE_MECHANICAL;
        rd.order = 1 + (int)(u8(s) % 120);
        rd.n_bins = 4 << (u8(s) % 8);
        if (s->special && u8(s) == 0) {
            rd.n_bins = (int)(u8(s) % 700) - 10; /* not a power of two, or out of range */
            rd.angle = (mprc_angle)((b >> 1) % 4); /* electrical or unknown: refused */
        }
        rd.gain = value(s, 0.0, 1.25 * MPRC_RC_GAIN_MAX); /* beyond the limit too */
        rd.q = value(s, 0.0, 1.2);
        rd.lead_samples = value(s, -(MPRC_RC_LEAD_MAX + 6.0), MPRC_RC_LEAD_MAX + 6.0);
        p->rc[i] = rd;
    }
    {
        mprc_ff_def fd; /* the feedforward table: mostly none, sometimes one, sometimes invalid */
        int j;
        const uint8_t b = u8(s);
        fd.n_bins = (b & 3) == 0 ? (4 << (b >> 2) % 7) : 0;
        if (s->special && u8(s) == 0) fd.n_bins = (int)(u8(s) % 300) - 10; /* not a power of two, or out of range */
        fd.order = 1 + (int)(u8(s) % 120);
        for (j = 0; j < MPRC_FF_BINS_MAX; ++j) fd.table_A[j] = j < 8 ? value(s, -5.0, 5.0) : MPRC_R(0.1) * (mprc_real)(j % 7);
        p->ff = fd;
    }
}


int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static mprc_servo servo;
    mprc_servo_params par;
    stream s;
    mprc_status st;
    mprc_real iq_ref = MPRC_R(0.0), u[2];
    int op;
    s.p = data;
    s.n = size;
    s.sane = 1;
    s.special = 1;
    s.special = (u8(&s) & 1) != 0; /* half the inputs: plausible values only (checks 4 apply) */

    draw_params(&s, &par);
    st = mprc_servo_init(&servo, &par);
    CHECK((int)st >= (int)MPRC_OK && (int)st <= (int)MPRC_ERR_PARAM);
    CHECK((st == MPRC_OK) == (params_valid(&par) != 0));
    CHECK(mprc_servo_init(NULL, &par) == MPRC_ERR_NULL && mprc_servo_init(&servo, NULL) == MPRC_ERR_NULL);
    if (st != MPRC_OK) return 0;
    CHECK(mprc_servo_fault(&servo) == 0u);

    for (op = 0; op < MAX_OPS && s.n > 0; ++op) {
        const uint8_t code = u8(&s);
        switch (code % 11) {
        case 0: { /* rotor speed, possibly a jump anywhere */
            const mprc_real w = value(&s, -3000.0, 3000.0);
            const mprc_real th = value(&s, -1e4, 1e4); /* and the gimbal angle of the repetitive controllers */
            mprc_servo_set_rotor_speed(&servo, w);
            if (!isfinite(w)) CHECK(mprc_servo_fault(&servo) & MPRC_FAULT_ROTOR_INPUT);
            mprc_servo_set_angle(&servo, th);
            if (!isfinite(th)) CHECK(mprc_servo_fault(&servo) & MPRC_FAULT_SPEED_INPUT);
            break;
        }
        case 1:
        case 2: { /* speed task */
            const mprc_real ref = value(&s, -50.0, 50.0), meas = value(&s, -50.0, 50.0);
            const mprc_real last = servo.iq_ref_A;
            const mprc_real out = mprc_servo_speed_step(&servo, ref, meas);
            if (!isfinite(ref) || !isfinite(meas)) {
                CHECK(mprc_servo_fault(&servo) & MPRC_FAULT_SPEED_INPUT);
                CHECK(memcmp(&out, &last, sizeof out) == 0);
            }
            else
                CHECK(!(mprc_fabs(out) > par.iq_max_A)); /* (a held value is the last one, or a preload's) */
            if (s.sane) CHECK(isfinite(out));
            iq_ref = out;
            break;
        }
        case 3: case 4: case 5: case 6: { /* current task, at the speed task's iq_ref or another */
            const mprc_real ref = (code & 0x80) ? value(&s, -100.0, 100.0) : iq_ref;
            const mprc_real id = value(&s, -100.0, 100.0), iq = value(&s, -100.0, 100.0);
            mprc_servo_current_step(&servo, ref, id, iq, u);
            if (!isfinite(ref) || !isfinite(id) || !isfinite(iq)) {
                CHECK(mprc_servo_fault(&servo) & MPRC_FAULT_CURRENT_INPUT);
                CHECK(u[0] == MPRC_R(0.0) && u[1] == MPRC_R(0.0));
            } else if (par.v_max_V > VMAX_MIN && par.v_max_V < VMAX_MAX && isfinite(u[0]) && isfinite(u[1])) {
                const double mag = sqrt((double)u[0] * (double)u[0] + (double)u[1] * (double)u[1]);
                CHECK(mag <= (double)par.v_max_V * (1.0 + 1e-5));
            }
            if (s.sane) CHECK(isfinite(u[0]) && isfinite(u[1]));
            break;
        }
        case 7: /* switch the resonators */
            mprc_servo_enable(&servo, (code & 0x10) != 0, (code & 0x20) != 0);
            break;
        case 8: /* preload or reset */
            if (code & 0x10) {
                if (mprc_servo_preload(&servo, value(&s, -10.0, 10.0), value(&s, -50.0, 50.0),
                                       value(&s, -50.0, 50.0)) == MPRC_OK) /* every form: e[n-1] = 0 */
                    CHECK(servo.pi_d.e_prev == MPRC_R(0.0) && servo.pi_q.e_prev == MPRC_R(0.0) &&
                          servo.pi_speed.e_prev == MPRC_R(0.0));
            } else {
                mprc_servo_reset(&servo);
                CHECK(mprc_servo_fault(&servo) == 0u);
            }
            break;
        case 9: { /* the building blocks on their own: rotation, resonator, PI, schedule */
            mprc_resonator r;
            mprc_pi pi;
            const mprc_real kp = value(&s, 0.0, 1e3), ki = value(&s, 0.0, 1e5), ts = value(&s, 1e-6, 1e-2);
            const mprc_real phi = value(&s, 0.0, 3.14159);
            const mprc_rotation rot = (code & 0x10) ? mprc_rotation_double(mprc_rotation_of(phi))
                                                    : mprc_rotation_of(phi);
            const mprc_pi_form form = draw_form(&s);
            const mprc_status pst = mprc_pi_init(&pi, kp, ki, ts, form);
            int k, n = 1 + (int)(u8(&s) % 64);
            CHECK((pst == MPRC_OK) ==
                  (finite_nonneg(kp) && finite_nonneg(ki) && finite_pos(ts) && form_known((int)form)));
            CHECK(mprc_pi_init(NULL, kp, ki, ts, form) == MPRC_ERR_NULL);
            mprc_resonator_reset(&r);
            mprc_resonator_tune(&r, rot, value(&s, -4.0, 4.0), value(&s, 0.0, 1e5), ts, value(&s, 0.0, 1.0));
            for (k = 0; k < n; ++k) {
                const mprc_real e = value(&s, -10.0, 10.0);
                const mprc_real y = mprc_resonator_step(&r, e, (u8(&s) & 1) != 0);
                if (s.sane) CHECK(isfinite(y));
                if (pst == MPRC_OK) {
                    const mprc_real x0 = pi.x;
                    const mprc_real v = mprc_pi_step(&pi, e);
                    if (s.sane) CHECK(isfinite(v));
                    /* forward Euler outputs before it integrates: u[n] = kp e[n] + x[n-1] */
                    if (form == MPRC_PI_FORWARD && s.sane) CHECK(v == pi.kp * e + x0);
                    if (form == MPRC_PI_TUSTIN) CHECK(memcmp(&pi.e_prev, &e, sizeof e) == 0);
                    if (u8(&s) & 1) {
                        mprc_pi_undo(&pi);
                        CHECK(memcmp(&pi.x, &pi.x_prev, sizeof pi.x) == 0);
                        CHECK(memcmp(&pi.x, &x0, sizeof x0) == 0);
                    }
                }
            }
            if (pst == MPRC_OK) mprc_pi_reset(&pi);
            if (par.n_resonators > 0) { /* a row the init checked (the rows past n_resonators are not) */
                const mprc_schedule *sc = &par.resonator[u8(&s) % par.n_resonators].schedule;
                const mprc_real th = mprc_schedule_eval(sc, value(&s, -10.0, 2e5));
                if (s.sane) CHECK(isfinite(th));
                CHECK(mprc_schedule_check(sc) == MPRC_OK && mprc_schedule_check(NULL) == MPRC_ERR_NULL);
            }
            { /* the series rotation of a retune's phase change: bounded, on the unit circle */
                const mprc_rotation r = mprc_rotation_of_series(value(&s, -100.0, 100.0));
                if (s.sane) {
                    const double m = (1.0 + (double)r.cm1) * (1.0 + (double)r.cm1) + (double)r.sn * (double)r.sn;
                    CHECK(isfinite(r.sn) && isfinite(r.cm1) && fabs(m - 1.0) < 1e-3);
                }
            }
            break;
        }
        default: { /* re-init with new parameters: all or nothing */
            mprc_servo_params p2;
            draw_params(&s, &p2);
            st = mprc_servo_init(&servo, &p2);
            CHECK((st == MPRC_OK) == (params_valid(&p2) != 0));
            if (st != MPRC_OK) return 0;
            par = p2; /* the servo reads its parameters in place: from par, which outlives p2 */
            CHECK(mprc_servo_init(&servo, &par) == MPRC_OK);
            iq_ref = MPRC_R(0.0);
            break;
        }
        }
    }
    return 0;
}
