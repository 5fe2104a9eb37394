#include "mprc/sim.h"

#include <math.h>

static const double TWO_PI = 6.283185307179586;
static const double SQRT3 = 1.7320508075688772;

size_t mprc_sim_size(void) { return sizeof(mprc_sim); }
size_t mprc_servo_size(void) { return sizeof(mprc_servo); }
size_t mprc_real_size(void) { return sizeof(mprc_real); }
uint32_t mprc_sim_fault(const mprc_sim *sim) { return mprc_servo_fault(&sim->servo); }

static double wrap(double a) { return a - TWO_PI * nearbyint(a / TWO_PI); }

static double quantize(double v, double lsb) { return lsb > 0.0 ? lsb * nearbyint(v / lsb) : v; }

static double resolver(const mprc_sim_config *c, double theta)
{
    return c->resolver_lsb_rad > 0.0 ? quantize(theta - TWO_PI * floor(theta / TWO_PI), c->resolver_lsb_rad)
                                     : theta;
}

static double adc(const mprc_sim_config *c, double i)
{
    const double r = c->current_range_A;
    const double q = quantize(i, c->current_lsb_A);
    return q > r ? r : (q < -r ? -r : q);
}

mprc_status mprc_sim_init(mprc_sim *sim, const mprc_sim_config *cfg, const mprc_plant_state *x0,
                          double iq0_A, double ud0_V, double uq0_V)
{
    const double tv = cfg->ts_s * cfg->speed_divider;
    mprc_status st;
    int i;
    sim->cfg = *cfg; /* the servo reads its parameters in place: the sim's own copy */
    st = mprc_servo_init(&sim->servo, &sim->cfg.servo);
    if (st == MPRC_OK) st = mprc_servo_preload(&sim->servo, (mprc_real)iq0_A, (mprc_real)ud0_V, (mprc_real)uq0_V);
    if (st == MPRC_OK) st = mprc_excitation_init(&sim->excitation, &cfg->excitation);
    if (st == MPRC_OK && cfg->excitation.kind != MPRC_EXCITE_OFF && (cfg->excitation_at < MPRC_INJECT_SPEED_REF || cfg->excitation_at > MPRC_INJECT_TORQUE ||
                          !(cfg->excitation_start_s >= 0.0)))
        st = MPRC_ERR_PARAM;
    if (st != MPRC_OK) return st;
    sim->excitation_value = 0.0;
    sim->load_torque_Nm = cfg->plant.T_load_Nm;
    sim->x = *x0;
    sim->tick = 0;
    for (i = 0; i < 3; ++i) {
        sim->u_cmd[i][0] = ud0_V;
        sim->u_cmd[i][1] = uq0_V;
    }
    sim->iq_ref_A = sim->iq_ref_pending_A = iq0_A;
    sim->pending_ticks = 0;
    sim->theta_m_prev_rad = resolver(cfg, x0->theta_rad - x0->omega_rad_s * tv);
    sim->theta_hat_rad = resolver(cfg, x0->theta_rad);
    sim->omega_hat_rad_s = x0->omega_rad_s;
    sim->omega_meas_rad_s = x0->omega_rad_s;
    sim->voltage_limited_ticks = sim->current_limited_samples = 0;
    return MPRC_OK;
}

/* Measured dq currents: phase currents at the true angle, ADC, back to dq at the measured angle. */
static void measure_currents(const mprc_sim *sim, double theta_e, double theta_e_m, double i_m[2])
{
    const double c = cos(theta_e), s = sin(theta_e);
    const double i_al = c * sim->x.i_d_A - s * sim->x.i_q_A;
    const double i_be = s * sim->x.i_d_A + c * sim->x.i_q_A;
    const double ia = adc(&sim->cfg, i_al);
    const double ib = adc(&sim->cfg, -0.5 * i_al + 0.5 * SQRT3 * i_be);
    const double al = ia, be = (ia + 2.0 * ib) / SQRT3;
    const double cm = cos(theta_e_m), sm = sin(theta_e_m);
    i_m[0] = cm * al + sm * be;
    i_m[1] = -sm * al + cm * be;
}

static double measure_speed(mprc_sim *sim, double theta_m)
{
    const mprc_sim_config *c = &sim->cfg;
    double w = sim->x.omega_rad_s;
    if (c->speed_chain == MPRC_SPEED_POSITION_DIFFERENCE)
        w = wrap(theta_m - sim->theta_m_prev_rad) / (c->ts_s * c->speed_divider);
    else if (c->speed_chain == MPRC_SPEED_TRACKING_OBSERVER)
        w = sim->omega_hat_rad_s;
    sim->theta_m_prev_rad = theta_m;
    return w;
}

static void observe(mprc_sim *sim, double theta_m)
{
    /* type-II tracking loop, poles at -b:  e = wrap(th_m - th^)
     *   th^[n+1] = th^[n] + Ti (w^[n] + 2 b e[n]),   w^[n+1] = w^[n] + Ti b^2 e[n] */
    const double b = sim->cfg.observer_bw_rad_s, ti = sim->cfg.ts_s;
    const double e = wrap(theta_m - sim->theta_hat_rad);
    sim->theta_hat_rad = wrap(sim->theta_hat_rad + ti * (sim->omega_hat_rad_s + 2.0 * b * e));
    sim->omega_hat_rad_s += ti * b * b * e;
}

long mprc_sim_run(mprc_sim *sim, long n, const double *omega_ref_rad_s,
                  const double *rotor_speed_rad_s, double *out, long stride, long record_every)
{
    const mprc_sim_config *c = &sim->cfg;
    const mprc_plant_params *pp = &c->plant;
    const int quantized = c->current_lsb_A > 0.0 || c->resolver_lsb_rad > 0.0;
    const long first_record = (sim->tick + record_every - 1) / record_every; /* r = 0 of this call */
    const int excite = c->excitation.kind != MPRC_EXCITE_OFF;
    long i;
    for (i = 0; i < n; ++i) {
        const long k = sim->tick;
        const double t = (double)k * c->ts_s;
        const double theta_m = resolver(c, sim->x.theta_rad);
        double i_m[2] = {sim->x.i_d_A, sim->x.i_q_A};
        double th_err = 0.0, iq_ref;
        mprc_real u[2];
        const double *u_app;
        mprc_plant_torques tq;
        int rec;

        if (!isfinite(sim->x.omega_rad_s) || !isfinite(sim->x.i_q_A) || !isfinite(sim->x.i_d_A))
            return i;
        mprc_servo_enable(&sim->servo, t >= c->current_compensation_on_s,
                          t >= c->speed_compensation_on_s);
        if (quantized) {
            th_err = wrap(pp->pole_pairs * (theta_m - sim->x.theta_rad));
            measure_currents(sim, pp->pole_pairs * sim->x.theta_rad, pp->pole_pairs * theta_m, i_m);
        }
        /* 1. a delayed iq_ref comes into use */
        if (sim->pending_ticks > 0 && --sim->pending_ticks == 0) sim->iq_ref_A = sim->iq_ref_pending_A;
        /* 2. speed task */
        if (excite && c->excitation_at != MPRC_INJECT_SPEED_REF)
            sim->excitation_value = t >= c->excitation_start_s ? (double)mprc_excitation_step(&sim->excitation) : 0.0;
        if (k % c->speed_divider == 0) {
            double iq_new, omega_ref = omega_ref_rad_s[i];
            if (excite && c->excitation_at == MPRC_INJECT_SPEED_REF) {
                sim->excitation_value =
                    t >= c->excitation_start_s ? (double)mprc_excitation_step(&sim->excitation) : 0.0;
                omega_ref += sim->excitation_value;
            }
            sim->omega_meas_rad_s = measure_speed(sim, theta_m);
            mprc_servo_set_rotor_speed(&sim->servo, (mprc_real)rotor_speed_rad_s[i]);
            /* reduced here in double: a float servo would lose the angle's low bits at thousands of
             * rad (2.4e-4 rad at 3000 rad) before its own reduction (which then leaves it as it is) */
            mprc_servo_set_angle(&sim->servo, (mprc_real)(theta_m - TWO_PI * floor(theta_m / TWO_PI)));
            iq_new = (double)mprc_servo_speed_step(&sim->servo, (mprc_real)omega_ref,
                                                   (mprc_real)sim->omega_meas_rad_s);
            sim->current_limited_samples += sim->servo.speed_saturated;
            if (c->speed_delay_ticks == 0) {
                sim->iq_ref_A = iq_new;
            } else {
                sim->iq_ref_pending_A = iq_new;
                sim->pending_ticks = c->speed_delay_ticks;
            }
        }
        if (c->speed_chain == MPRC_SPEED_TRACKING_OBSERVER) observe(sim, theta_m);
        iq_ref = sim->iq_ref_A;
        /* 3. current task, the command rotated from the measured into the true frame */
        if (excite && c->excitation_at == MPRC_INJECT_CURRENT_REF) iq_ref += sim->excitation_value;
        if (excite && c->excitation_at == MPRC_INJECT_TORQUE)
            sim->cfg.plant.T_load_Nm = sim->load_torque_Nm + sim->excitation_value;
        mprc_servo_current_step(&sim->servo, (mprc_real)iq_ref, (mprc_real)i_m[0],
                                (mprc_real)i_m[1], u);
        sim->voltage_limited_ticks += sim->servo.current_saturated;
        sim->u_cmd[2][0] = sim->u_cmd[1][0];
        sim->u_cmd[2][1] = sim->u_cmd[1][1];
        sim->u_cmd[1][0] = sim->u_cmd[0][0];
        sim->u_cmd[1][1] = sim->u_cmd[0][1];
        if (quantized) {
            const double ce = cos(th_err), se = sin(th_err);
            sim->u_cmd[0][0] = ce * u[0] - se * u[1];
            sim->u_cmd[0][1] = se * u[0] + ce * u[1];
        } else {
            sim->u_cmd[0][0] = u[0];
            sim->u_cmd[0][1] = u[1];
        }
        /* 4. inverter: the command of tick k - delay */
        u_app = sim->u_cmd[c->inverter_delay];
        /* 6. record the state at t_k (T_e, T_d after step 5: from its first RK4 stage, at t_k) */
        rec = out && k % record_every == 0;
        if (rec) {
            const long j = k / record_every - first_record;
            out[MPRC_CH_T * stride + j] = t;
            out[MPRC_CH_OMEGA * stride + j] = sim->x.omega_rad_s;
            out[MPRC_CH_THETA * stride + j] = sim->x.theta_rad;
            out[MPRC_CH_ID * stride + j] = sim->x.i_d_A;
            out[MPRC_CH_IQ * stride + j] = sim->x.i_q_A;
            out[MPRC_CH_UD * stride + j] = u_app[0];
            out[MPRC_CH_UQ * stride + j] = u_app[1];
            out[MPRC_CH_IQ_REF * stride + j] = iq_ref;
            out[MPRC_CH_OMEGA_MEAS * stride + j] = sim->omega_meas_rad_s;
            out[MPRC_CH_OMEGA_REF * stride + j] = omega_ref_rad_s[i];
            out[MPRC_CH_ROTOR_SPEED * stride + j] = rotor_speed_rad_s[i];
            out[MPRC_CH_ROTOR_ANGLE * stride + j] = sim->x.rotor_angle_rad;
            out[MPRC_CH_EXCITATION * stride + j] = excite ? sim->excitation_value : 0.0;
        }
        /* 5. plant over [t_k, t_k+1) */
        mprc_plant_step_torques(pp, &sim->x, u_app[0], u_app[1], rotor_speed_rad_s[i],
                                rotor_speed_rad_s[i + 1], c->ts_s, c->rk4_substeps, rec ? &tq : NULL);
        if (rec) {
            out[MPRC_CH_TE * stride + k / record_every - first_record] = tq.T_e_Nm;
            out[MPRC_CH_TD * stride + k / record_every - first_record] = tq.T_d_Nm;
        }
        sim->tick = k + 1;
    }
    return n;
}

/* The window statistics (MPRC_WIN_*) of ran ticks recorded in block (channel-major, stride),
 * dv and dc limited ticks and speed samples among them, M = divider ticks per speed sample. */
static void window_stats(const double *block, long stride, long ran, long dv, long dc, int divider, double *w)
{
    const double *t = block + MPRC_CH_T * stride, *omega = block + MPRC_CH_OMEGA * stride;
    const double *ref = block + MPRC_CH_OMEGA_REF * stride, *rotor = block + MPRC_CH_ROTOR_SPEED * stride;
    double lo = INFINITY, hi = -INFINITY, ref_lo = ref[0], ref_hi = ref[0], rot_lo = rotor[0], rot_hi = rotor[0];
    long j, samples = (ran + divider - 1) / divider;
    int finite = 0;
    for (j = 0; j < ran; ++j) {
        const double e = omega[j] - ref[j];
        if (isfinite(e)) {
            finite = 1;
            if (e < lo) lo = e;
            if (e > hi) hi = e;
        }
        if (ref[j] < ref_lo) ref_lo = ref[j];
        if (ref[j] > ref_hi) ref_hi = ref[j];
        if (rotor[j] < rot_lo) rot_lo = rotor[j];
        if (rotor[j] > rot_hi) rot_hi = rotor[j];
    }
    w[MPRC_WIN_T_START] = t[0];
    w[MPRC_WIN_T_END] = t[ran - 1];
    w[MPRC_WIN_ERROR_MIN] = finite ? lo : NAN;
    w[MPRC_WIN_ERROR_MAX] = finite ? hi : NAN;
    w[MPRC_WIN_VOLTAGE_LIMITED] = (double)dv / (double)ran;
    w[MPRC_WIN_CURRENT_LIMITED] = (double)dc / (double)(samples > 1 ? samples : 1);
    w[MPRC_WIN_INPUTS_SPAN] = (ref_hi - ref_lo) + (rot_hi - rot_lo);
}

long mprc_sim_windows(mprc_sim *sim, long n, const double *omega_ref_rad_s, const double *rotor_speed_rad_s,
                      long window_ticks, double *out, long stride, double *windows, long *windows_run)
{
    long done = 0, nw = 0;
    while (done < n) {
        const long m = n - done < window_ticks ? n - done : window_ticks;
        const long v_prev = sim->voltage_limited_ticks, c_prev = sim->current_limited_samples;
        const long ran = mprc_sim_run(sim, m, omega_ref_rad_s + done, rotor_speed_rad_s + done, out + done, stride, 1);
        if (ran > 0) {
            window_stats(out + done, stride, ran, sim->voltage_limited_ticks - v_prev,
                         sim->current_limited_samples - c_prev, sim->cfg.speed_divider, windows + nw * MPRC_WIN_STATS);
            ++nw;
        }
        done += ran;
        if (ran < m) break;
    }
    *windows_run = nw;
    return done;
}

long mprc_sim_batch(mprc_sim *sim, long n_runs, const mprc_sim_config *cfg, const mprc_plant_state *x0,
                    const double *preload, const long *n_ticks, const double *const *omega_ref_rad_s,
                    const double *const *rotor_speed_rad_s, long window_ticks, double *block,
                    double *const *windows, const double *record_from_s, const long *record_capacity,
                    double *const *record, int *status, long *ticks_run, long *windows_run, long *recorded,
                    uint32_t *fault)
{
    long r;
    for (r = 0; r < n_runs; ++r) {
        const long n = n_ticks[r], cap = record_capacity[r];
        long done = 0, nw = 0, nrec = 0;
        ticks_run[r] = windows_run[r] = recorded[r] = 0;
        fault[r] = 0;
        status[r] = mprc_sim_init(sim, &cfg[r], &x0[r], preload[3 * r], preload[3 * r + 1], preload[3 * r + 2]);
        if (status[r] != MPRC_OK) continue;
        while (done < n) { /* a window at a time through the block */
            const long m = n - done < window_ticks ? n - done : window_ticks;
            long w, j;
            const long ran = mprc_sim_windows(sim, m, omega_ref_rad_s[r] + done, rotor_speed_rad_s[r] + done,
                                              window_ticks, block, window_ticks, windows[r] + nw * MPRC_WIN_STATS, &w);
            nw += w;
            for (j = 0; j < ran && nrec < cap; ++j) {
                if (block[MPRC_CH_T * window_ticks + j] < record_from_s[r]) continue;
                record[r][nrec] = block[MPRC_CH_T * window_ticks + j];
                record[r][cap + nrec] = block[MPRC_CH_OMEGA * window_ticks + j];
                record[r][2 * cap + nrec] = block[MPRC_CH_OMEGA_REF * window_ticks + j];
                ++nrec;
            }
            done += ran;
            if (ran < m) break;
        }
        ticks_run[r] = done;
        windows_run[r] = nw;
        recorded[r] = nrec;
        fault[r] = mprc_sim_fault(sim);
    }
    return n_runs;
}
