#include "mprc/servo.h"

#define MPRC_PI_R MPRC_R(3.14159265358979323846)

static bool finite_pos(mprc_real v) { return isfinite(v) && v > MPRC_R(0.0); }
static bool finite_nonneg(mprc_real v) { return isfinite(v) && v >= MPRC_R(0.0); }

static mprc_real clamp01(mprc_real v)
{
    return v < MPRC_R(0.0) ? MPRC_R(0.0) : (v > MPRC_R(1.0) ? MPRC_R(1.0) : v);
}

/* The per-sample steps are the inline bodies of pi.h and resonator.h (benchmarks/controller_cost.py:
 * inlining saves about a third of a tick). A resonator whose fade is 0 has a zero state (tune
 * clears it) that its step keeps zero, and returns fade * x = +0: skipping it gives the same +0
 * without the arithmetic. */
static inline mprc_real res_step(mprc_resonator *r, mprc_real e, bool hold)
{
    return r->fade == MPRC_R(0.0) ? MPRC_R(0.0) : mprc_resonator_step_inline(r, e, hold);
}

mprc_status mprc_servo_init(mprc_servo *s, const mprc_servo_params *p)
{
    mprc_status st;
    int i;
    if (!s || !p) return MPRC_ERR_NULL;
    if (!finite_pos(p->ts_current_s) || !finite_pos(p->ts_speed_s)) return MPRC_ERR_PERIOD;
    if (!finite_nonneg(p->eps_i) || !finite_nonneg(p->eps_v) || !finite_nonneg(p->eps_rotor) ||
        !finite_nonneg(p->kp_current_V_per_A) || !finite_nonneg(p->ki_current_V_per_As) ||
        !finite_nonneg(p->kp_speed_As_per_rad) || !finite_nonneg(p->ki_speed_A_per_rad))
        return MPRC_ERR_GAIN; /* every check comes before any write: a failed init changes nothing */
    if (!finite_pos(p->iq_max_A) || !isfinite(p->v_max_V)) return MPRC_ERR_LIMIT;
    if (!finite_pos(p->pole_pairs) || !finite_nonneg(p->fade_low_rad_s) ||
        !isfinite(p->fade_high_rad_s) || !(p->fade_high_rad_s > p->fade_low_rad_s) ||
        !(p->hold_decay_s > MPRC_R(0.0))) /* > 0 or +inf; NaN fails */
        return MPRC_ERR_PARAM;
    if (!mprc_pi_form_valid((int)p->current_form) || !mprc_pi_form_valid((int)p->speed_form))
        return MPRC_ERR_PARAM;
    for (i = 0; i < MPRC_N_RES; ++i) {
        st = mprc_schedule_check(&p->schedule[i]);
        if (st != MPRC_OK) return st;
    }
    (void)mprc_pi_init(&s->pi_d, p->kp_current_V_per_A, p->ki_current_V_per_As, p->ts_current_s,
                       p->current_form);
    (void)mprc_pi_init(&s->pi_q, p->kp_current_V_per_A, p->ki_current_V_per_As, p->ts_current_s,
                       p->current_form);
    (void)mprc_pi_init(&s->pi_speed, p->kp_speed_As_per_rad, p->ki_speed_A_per_rad, p->ts_speed_s, p->speed_form);
    s->par = *p;
    /* decay of the held phasor per speed sample: |z[n]| = exp(-Ts / tau) |z[n-1]| */
    s->hold_rm1 = mprc_expm1(-p->ts_speed_s / p->hold_decay_s);
    mprc_servo_reset(s);
    return MPRC_OK;
}

/* Retune every resonator to the measured gimbal speed omega [rad/s] (signed) and rotor speed. */
static void tune(mprc_servo *s, mprc_real omega_rad_s)
{
    const mprc_servo_params *p = &s->par;
    const mprc_real omega_abs_rad_s = mprc_fabs(omega_rad_s);
    const mprc_real w6 = MPRC_R(6.0) * p->pole_pairs * omega_abs_rad_s;
    const mprc_real wr = s->rotor_speed_rad_s;
    const mprc_real fade = clamp01((omega_abs_rad_s - p->fade_low_rad_s) /
                                   (p->fade_high_rad_s - p->fade_low_rad_s));
    mprc_real f[MPRC_N_RES];
    mprc_rotation rot6 = mprc_rotation_of(w6 * p->ts_current_s);
    mprc_rotation rot12 = mprc_rotation_double(rot6);
    int i;
    /* f: the output weight of each resonator; 0 when switched off, absent or above Nyquist;
     * else the fade, except for the 6p omega speed resonator (1: its input fades instead) */
    f[MPRC_RES_CURRENT_6P] = (s->current_on && w6 * p->ts_current_s < MPRC_PI_R) ? fade : MPRC_R(0.0);
    f[MPRC_RES_CURRENT_12P] =
        (s->current_on && MPRC_R(2.0) * w6 * p->ts_current_s < MPRC_PI_R) ? fade : MPRC_R(0.0);
    f[MPRC_RES_SPEED_60] = (s->speed_on && w6 * p->ts_speed_s < MPRC_PI_R) ? MPRC_R(1.0) : MPRC_R(0.0);
    f[MPRC_RES_SPEED_ROTOR] = (s->speed_on && wr * p->ts_speed_s < MPRC_PI_R) ? MPRC_R(1.0) : MPRC_R(0.0);
    for (i = 0; i < MPRC_N_RES; ++i)
        if (!(p->enable_mask & (1u << i))) f[i] = MPRC_R(0.0);

    for (i = 0; i < 2; ++i) {
        const mprc_real w = (i == 0) ? w6 : MPRC_R(2.0) * w6;
        const mprc_real th = mprc_schedule_eval(&p->schedule[MPRC_RES_CURRENT_6P + i], w);
        const mprc_rotation r = (i == 0) ? rot6 : rot12;
        const mprc_real fi = f[MPRC_RES_CURRENT_6P + i];
        const mprc_real fq = p->current_q ? fi : MPRC_R(0.0);
        const mprc_real fd = p->current_d ? fi : MPRC_R(0.0);
        mprc_resonator_tune(&s->res_q[i], r, th, p->eps_i, p->ts_current_s, fq);
        if (fd == fq) { /* the same arguments: the same coefficients, without another sin/cos */
            s->res_d[i].rot = s->res_q[i].rot;
            s->res_d[i].gc = s->res_q[i].gc;
            s->res_d[i].gs = s->res_q[i].gs;
            s->res_d[i].fade = s->res_q[i].fade;
        } else {
            mprc_resonator_tune(&s->res_d[i], r, th, p->eps_i, p->ts_current_s, fd);
        }
    }
    /* 6p omega speed resonator: the low-speed handover. on60: it exists, is switched on and
     * is below the Nyquist frequency (else it is cleared). Its phasor turns by the
     * signed angle, phi = 6p omega Ts (omega < 0: phi < 0), so z is the phasor of the
     * cancelling current in the gimbal angle 6p theta. Re z is unchanged by the sign
     * convention: for omega < 0 the phase shift enters conjugated (e^{-j th}), which gives
     * sample for sample the real part of the |omega| form, z mirrored (y -> -y).
     *   fade > 0:  z[n] = e^{j phi} z[n-1] + Ts eps_v fade e^{+-j th} e[n],  u[n] = Re z[n]
     *              (the input fades, the output never: no cancelling current is dumped)
     *   fade = 0:  z[n] = (1 + rm1) e^{j phi} z[n-1],  u[n] = Re z[n]   (held in angle)
     *              continuous form dz/dt = (j 6p omega - 1/tau) z, exact: 1 + rm1 = exp(-Ts/tau);
     *              (1 + rm1) e^{j phi} - 1 = cm1 + rm1 (1 + cm1) + j sn (1 + rm1). */
    {
        const bool on60 = f[MPRC_RES_SPEED_60] != MPRC_R(0.0);
        const mprc_real th60 = mprc_schedule_eval(&p->schedule[MPRC_RES_SPEED_60], w6);
        mprc_rotation rot60 = mprc_rotation_of(MPRC_R(6.0) * p->pole_pairs * omega_rad_s * p->ts_speed_s);
        if (!on60) {
            mprc_resonator_tune(&s->res_speed[0], rot60, th60, p->eps_v, p->ts_speed_s, MPRC_R(0.0));
        } else {
            if (fade == MPRC_R(0.0)) {
                rot60.cm1 = rot60.cm1 + s->hold_rm1 * (MPRC_R(1.0) + rot60.cm1);
                rot60.sn = rot60.sn * (MPRC_R(1.0) + s->hold_rm1);
            }
            mprc_resonator_tune(&s->res_speed[0], rot60, omega_rad_s < MPRC_R(0.0) ? -th60 : th60,
                                p->eps_v * fade, p->ts_speed_s, MPRC_R(1.0));
        }
    }
    mprc_resonator_tune(&s->res_speed[1], mprc_rotation_of(wr * p->ts_speed_s),
                        mprc_schedule_eval(&p->schedule[MPRC_RES_SPEED_ROTOR], wr),
                        p->eps_v * p->eps_rotor, p->ts_speed_s, f[MPRC_RES_SPEED_ROTOR]);
    /* a resonator faded out to zero (or off) forgets its state, so it restarts without a bump;
     * the held 6p omega speed resonator keeps its output weight 1 and with it its state */
    for (i = 0; i < 2; ++i) {
        if (s->res_q[i].fade == MPRC_R(0.0)) mprc_resonator_reset(&s->res_q[i]);
        if (s->res_d[i].fade == MPRC_R(0.0)) mprc_resonator_reset(&s->res_d[i]);
        if (s->res_speed[i].fade == MPRC_R(0.0)) mprc_resonator_reset(&s->res_speed[i]);
    }
}

void mprc_servo_reset(mprc_servo *s)
{
    int i;
    mprc_pi_reset(&s->pi_d);
    mprc_pi_reset(&s->pi_q);
    mprc_pi_reset(&s->pi_speed);
    s->rotor_speed_rad_s = MPRC_R(0.0);
    s->iq_ref_A = MPRC_R(0.0);
    s->current_on = s->speed_on = false;
    s->current_saturated = s->speed_saturated = false;
    s->fault = 0u;
    for (i = 0; i < 2; ++i) {
        mprc_resonator_reset(&s->res_q[i]);
        mprc_resonator_reset(&s->res_d[i]);
        mprc_resonator_reset(&s->res_speed[i]);
    }
    tune(s, MPRC_R(0.0));
}

mprc_status mprc_servo_preload(mprc_servo *s, mprc_real iq_A, mprc_real ud_V, mprc_real uq_V)
{
    const mprc_real vmax = s->par.v_max_V;
    if (!isfinite(iq_A) || !isfinite(ud_V) || !isfinite(uq_V) || mprc_fabs(iq_A) > s->par.iq_max_A ||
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

/* Switched off at once: state and gains to zero, so that it stays silent until it is switched
 * on again and the next speed step retunes it. */
static void silence(mprc_resonator *r)
{
    mprc_resonator_reset(r);
    r->gc = r->gs = r->fade = MPRC_R(0.0);
}

void mprc_servo_enable(mprc_servo *s, bool current_on, bool speed_on)
{
    int i;
    for (i = 0; i < 2; ++i) {
        if (current_on != s->current_on) {
            silence(&s->res_q[i]);
            silence(&s->res_d[i]);
        }
        if (speed_on != s->speed_on) silence(&s->res_speed[i]);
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

mprc_real mprc_servo_speed_step(mprc_servo *s, mprc_real omega_ref_rad_s, mprc_real omega_meas_rad_s)
{
    const mprc_real lim = s->par.iq_max_A;
    mprc_real e, u, out;
    if (!isfinite(omega_ref_rad_s) || !isfinite(omega_meas_rad_s)) {
        s->fault |= MPRC_FAULT_SPEED_INPUT;
        return s->iq_ref_A; /* hold the last command */
    }
    tune(s, omega_meas_rad_s);
    e = omega_ref_rad_s - omega_meas_rad_s;
    /* iq_ref = (Kvp + Kvi/s) e + eps_v [R_60(s) + eps_Omega R_Omega(s)] e   (eq. 24) */
    u = mprc_pi_step_inline(&s->pi_speed, e) + res_step(&s->res_speed[0], e, s->speed_saturated) +
        res_step(&s->res_speed[1], e, s->speed_saturated);
    out = u > lim ? lim : (u < -lim ? -lim : u);
    s->speed_saturated = out != u;
    if (s->speed_saturated && e * u > MPRC_R(0.0)) mprc_pi_undo_inline(&s->pi_speed);
    s->iq_ref_A = out;
    return out;
}

void mprc_servo_current_step(mprc_servo *s, mprc_real iq_ref_A, mprc_real id_A, mprc_real iq_A,
                             mprc_real u_V[2])
{
    const mprc_real vmax = s->par.v_max_V;
    const bool hold = s->current_saturated;
    mprc_real ed, eq, ud, uq, mag2;
    if (!isfinite(iq_ref_A) || !isfinite(id_A) || !isfinite(iq_A)) {
        s->fault |= MPRC_FAULT_CURRENT_INPUT;
        u_V[0] = u_V[1] = MPRC_R(0.0); /* safe output: no voltage */
        return;
    }
    ed = -id_A; /* id_ref = 0 */
    eq = iq_ref_A - iq_A;
    /* u = (Kp + Ki/s) e + eps_i [R_6p(s) + R_12p(s)] e   (eq. 14), on each axis */
    /* the PI terms first, with one test of the form for both axes (init gives both the same) */
    if (s->pi_d.form == MPRC_PI_BACKWARD) {
        ud = mprc_pi_step_backward_inline(&s->pi_d, ed);
        uq = mprc_pi_step_backward_inline(&s->pi_q, eq);
    } else {
        ud = mprc_pi_step_inline(&s->pi_d, ed);
        uq = mprc_pi_step_inline(&s->pi_q, eq);
    }
    ud = ud + res_step(&s->res_d[0], ed, hold) + res_step(&s->res_d[1], ed, hold);
    uq = uq + res_step(&s->res_q[0], eq, hold) + res_step(&s->res_q[1], eq, hold);
    mag2 = ud * ud + uq * uq;
    s->current_saturated = vmax > MPRC_R(0.0) && mag2 > vmax * vmax;
    if (s->current_saturated) {
        const mprc_real k = vmax / mprc_sqrt(mag2);
        if (ed * ud > MPRC_R(0.0)) mprc_pi_undo_inline(&s->pi_d);
        if (eq * uq > MPRC_R(0.0)) mprc_pi_undo_inline(&s->pi_q);
        ud *= k;
        uq *= k;
    }
    u_V[0] = ud;
    u_V[1] = uq;
}

uint32_t mprc_servo_fault(const mprc_servo *s) { return s->fault; }
