/* bare_loop.c: the simulated gimbal servo loop of docs/loop-structure.md, hand-written in one
 * file with no library (libm only), as the floor that mprc's C kernel is measured against.
 * It repeats the plant's equations of core/sim/src/plant.c on purpose (duplicates lists the pair):
 * written apart from the kernel, it is an independent check of its results as well as its floor.
 *
 *   cc -O2 -ffp-contract=off bare_loop.c -lm -o bare_loop
 *   ./bare_loop [N] [name=value ...]
 *
 * Runs 1 s of simulated time (20000 current-loop ticks at 20 kHz) N times (default 20), each
 * from the same initial state, and prints the seconds per run (best and median, measured with
 * clock_gettime(CLOCK_MONOTONIC)) and the final gimbal speed. benchmarks/bench_simulate.py
 * passes every parameter as name=value from the mprc configuration, so that the compiler
 * cannot fold the parameters into constants (mprc cannot either: it reads them at run time),
 * and compares the final speed with mprc's.
 *
 * The same work per tick as mprc's kernel (core/sim/src/sim.c, plant.c, servo.c, pi.c) for the
 * benchmark's configuration (PI only, ideal speed sample, no quantization):
 *   - plant: dq PMSM with 6th/12th flux harmonics, cogging (a loop over the harmonics, one
 *     sin each), gyro torque (one sin), viscous + tanh Coulomb friction; classic RK4, one step
 *     per 50 us, voltages held, rotor speed Omega linear over the tick. Per derivative
 *     evaluation: cos + sin of 6 theta_e (the 12th by the double-angle formulas, as mprc),
 *     one sin per cogging harmonic, one sin for the gyro torque, one tanh: 5 for the paper's
 *     one cogging harmonic, 20 per tick.
 *   - control: speed PI at 1 kHz (every 20th tick) with the |iq_ref| limit and conditional
 *     integration; d and q current PI at 20 kHz with the circular limit |u| <= V_dc/sqrt(3),
 *     each axis whose error pushes outward takes its integrator step back; one PWM period of
 *     voltage delay (the delay line of sim.c).
 * Not done here, and done by mprc: recording. mprc writes every channel of
 * mprc.sim.binding.CHANNELS (14 when this was written: t, the plant state, the applied voltages,
 * iq_ref, omega_m, omega_ref, Omega, T_e, T_d) per tick into its output array, T_e and T_d
 * from one more evaluation of the torques; this loop records nothing. mprc also runs the (switched-off) resonators' arithmetic, retunes
 * them at every speed sample, and checks its inputs for finiteness; this loop does not.
 *
 * The operations are written in mprc's order, so with the same flags (-ffp-contract=off) and
 * libm the final speed should agree with mprc's to the last bit. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* ---- parameters: the paper preset's values; any may be overridden by name=value ---------- */
static double p_pole_pairs = 10.0, p_R_s = 7.4, p_L_d = 6e-3, p_L_q = 6e-3;
static double p_psi_f = 1.1 / 15.0;
static double p_psi_d6 = 7.3e-4, p_psi_q6 = 7.3e-4, p_psi_d12 = 3.7e-4, p_psi_q12 = 3.7e-4;
static double p_J = 0.024, p_B = 1e-3, p_T_c = 0.02, p_omega_c = 1e-3, p_T_load = 0.0;
static double p_K_T = 1.1;
static double p_n_cogging = 60.0, p_n_cog_harm = 1.0;
static double p_cog_T[4] = {1.13, 0.0, 0.0, 0.0}, p_cog_phase[4] = {0.0, 0.0, 0.0, 0.0};
static double p_JrAr = 1.5e-7, p_rotor_phase = 0.0;
static double p_ts = 50e-6, p_speed_divider = 20.0, p_inverter_delay = 1.0, p_ticks = 20000.0;
static double p_kp_i = 38.0, p_ki_i = 42000.0, p_kp_v = 13.0, p_ki_v = 8900.0;
static double p_iq_max = 3.0, p_v_max = 16.165807537309522; /* 28 V / sqrt(3) */
static double p_omega_ref = 1.0, p_rotor_speed = 10000.0 * 6.283185307179586 / 60.0;

static const struct {
    const char *name;
    double *value;
} PARAMS[] = {
    {"pole_pairs", &p_pole_pairs}, {"R_s", &p_R_s}, {"L_d", &p_L_d}, {"L_q", &p_L_q},
    {"psi_f", &p_psi_f}, {"psi_d6", &p_psi_d6}, {"psi_q6", &p_psi_q6}, {"psi_d12", &p_psi_d12},
    {"psi_q12", &p_psi_q12}, {"J", &p_J}, {"B", &p_B}, {"T_c", &p_T_c}, {"omega_c", &p_omega_c},
    {"T_load", &p_T_load}, {"K_T", &p_K_T}, {"n_cogging", &p_n_cogging},
    {"n_cog_harm", &p_n_cog_harm}, {"cog_T0", &p_cog_T[0]}, {"cog_T1", &p_cog_T[1]},
    {"cog_T2", &p_cog_T[2]}, {"cog_T3", &p_cog_T[3]}, {"cog_phase0", &p_cog_phase[0]},
    {"cog_phase1", &p_cog_phase[1]}, {"cog_phase2", &p_cog_phase[2]},
    {"cog_phase3", &p_cog_phase[3]}, {"JrAr", &p_JrAr}, {"rotor_phase", &p_rotor_phase},
    {"ts", &p_ts}, {"speed_divider", &p_speed_divider}, {"inverter_delay", &p_inverter_delay},
    {"ticks", &p_ticks}, {"kp_i", &p_kp_i}, {"ki_i", &p_ki_i}, {"kp_v", &p_kp_v},
    {"ki_v", &p_ki_v}, {"iq_max", &p_iq_max}, {"v_max", &p_v_max}, {"omega_ref", &p_omega_ref},
    {"rotor_speed", &p_rotor_speed},
};

/* the parameters as the loop uses them (locals of run(), read once per run) */
typedef struct {
    double p, R, Ld, Lq, psi_f, d6, q6, d12, q12, J, B, Tc, wc, TL, Nco, JrAr, rph;
    int ncog;
    double cogT[4], cogph[4];
} plant_t;

typedef struct { double id, iq, w, th, phr; } state_t;

static void deriv(const plant_t *P, const state_t *x, double ud, double uq, double W, state_t *dx)
{
    const double we = P->p * x->w;
    const double the = P->p * x->th;
    /* flux: cos/sin of 6 theta_e, the 12th from the double angle */
    const double c6 = cos(6.0 * the), s6 = sin(6.0 * the);
    const double c12 = 2.0 * c6 * c6 - 1.0, s12 = 2.0 * s6 * c6;
    const double pd = P->psi_f + P->d6 * c6 + P->d12 * c12;
    const double pq = P->q6 * s6 + P->q12 * s12;
    const double dpd = -6.0 * P->d6 * s6 - 12.0 * P->d12 * s12;
    const double dpq = 6.0 * P->q6 * c6 + 12.0 * P->q12 * c12;
    double cog = 0.0, Te, Td, Tf;
    int n;
    for (n = 0; n < P->ncog; ++n)
        cog += P->cogT[n] * sin((double)(n + 1) * P->Nco * x->th + P->cogph[n]);
    Te = 1.5 * P->p * ((dpd - pq) * x->id + (dpq + pd) * x->iq + (P->Ld - P->Lq) * x->id * x->iq);
    Td = cog - P->JrAr * W * W * sin(x->phr + P->rph);
    Tf = P->B * x->w + P->Tc * tanh(x->w / P->wc);
    dx->id = (ud - P->R * x->id + we * P->Lq * x->iq - we * (dpd - pq)) / P->Ld;
    dx->iq = (uq - P->R * x->iq - we * P->Ld * x->id - we * (dpq + pd)) / P->Lq;
    dx->w = (Te - P->TL - Td - Tf) / P->J;
    dx->th = x->w;
    dx->phr = W;
}

static void axpy(state_t *o, const state_t *x, double a, const state_t *d)
{
    o->id = x->id + a * d->id;
    o->iq = x->iq + a * d->iq;
    o->w = x->w + a * d->w;
    o->th = x->th + a * d->th;
    o->phr = x->phr + a * d->phr;
}

/* One run of `ticks` ticks from the PI steady state; returns the final speed [rad/s] and
 * writes the speed at the start of the last tick (mprc's last record) to *w_last. */
static double run(double *w_last)
{
    plant_t P;
    const double ts = p_ts, kp_i = p_kp_i, ki_ts_i = p_ki_i * p_ts, kp_v = p_kp_v;
    const double ki_ts_v = p_ki_v * (p_ts * p_speed_divider), iq_max = p_iq_max, vmax = p_v_max;
    const double W0 = p_rotor_speed, W1 = p_rotor_speed, wref = p_omega_ref;
    const long ticks = (long)p_ticks, M = (long)p_speed_divider;
    const int delay = (int)p_inverter_delay;
    state_t x, k1, k2, k3, k4, tmp;
    double xd, xq, xv, xd_prev, xq_prev, xv_prev; /* PI integrators and their last values */
    double iq_ref, ucmd[3][2];
    double iq0, we0, ud0, uq0, w_at_tk = 0.0;
    int i;
    long k;

    P.p = p_pole_pairs; P.R = p_R_s; P.Ld = p_L_d; P.Lq = p_L_q; P.psi_f = p_psi_f;
    P.d6 = p_psi_d6; P.q6 = p_psi_q6; P.d12 = p_psi_d12; P.q12 = p_psi_q12;
    P.J = p_J; P.B = p_B; P.Tc = p_T_c; P.wc = p_omega_c; P.TL = p_T_load; P.Nco = p_n_cogging;
    P.JrAr = p_JrAr; P.rph = p_rotor_phase; P.ncog = (int)p_n_cog_harm;
    for (i = 0; i < 4; ++i) { P.cogT[i] = p_cog_T[i]; P.cogph[i] = p_cog_phase[i]; }

    /* initial state: the PI loop's steady state at omega_ref (mprc.controllers.steady_state.steady_state) */
    iq0 = (p_T_load + (p_B * wref + p_T_c * tanh(wref / p_omega_c))) / p_K_T;
    we0 = p_pole_pairs * wref;
    ud0 = -we0 * p_L_q * iq0;
    uq0 = p_R_s * iq0 + we0 * p_psi_f;
    x.id = 0.0; x.iq = iq0; x.w = wref; x.th = 0.0; x.phr = 0.0;
    xv = xv_prev = iq0; xd = xd_prev = ud0; xq = xq_prev = uq0;
    iq_ref = iq0;
    for (i = 0; i < 3; ++i) { ucmd[i][0] = ud0; ucmd[i][1] = uq0; }

    for (k = 0; k < ticks; ++k) {
        double ed, eq, ud, uq, mag2;
        const double *u;
        w_at_tk = x.w;
        /* speed task: ideal speed sample, PI with the |iq_ref| limit, used at once */
        if (k % M == 0) {
            const double e = wref - x.w;
            double uv, out;
            xv_prev = xv;
            xv += ki_ts_v * e;
            uv = kp_v * e + xv;
            out = uv > iq_max ? iq_max : (uv < -iq_max ? -iq_max : uv);
            if (out != uv && e * uv > 0.0) xv = xv_prev;
            iq_ref = out;
        }
        /* current task: d and q PI, id_ref = 0, circular voltage limit */
        ed = -x.id;
        eq = iq_ref - x.iq;
        xd_prev = xd; xd += ki_ts_i * ed; ud = kp_i * ed + xd;
        xq_prev = xq; xq += ki_ts_i * eq; uq = kp_i * eq + xq;
        mag2 = ud * ud + uq * uq;
        if (vmax > 0.0 && mag2 > vmax * vmax) {
            const double s = vmax / sqrt(mag2);
            if (ed * ud > 0.0) xd = xd_prev;
            if (eq * uq > 0.0) xq = xq_prev;
            ud *= s;
            uq *= s;
        }
        /* inverter: the command of tick k - delay */
        ucmd[2][0] = ucmd[1][0]; ucmd[2][1] = ucmd[1][1];
        ucmd[1][0] = ucmd[0][0]; ucmd[1][1] = ucmd[0][1];
        ucmd[0][0] = ud; ucmd[0][1] = uq;
        u = ucmd[delay];
        /* plant: one RK4 step over [t_k, t_k+1), Omega linear from W0 to W1 */
        {
            const double h = ts, dW = W1 - W0;
            deriv(&P, &x, u[0], u[1], W0, &k1);
            axpy(&tmp, &x, 0.5 * h, &k1);
            deriv(&P, &tmp, u[0], u[1], W0 + 0.5 * dW, &k2);
            axpy(&tmp, &x, 0.5 * h, &k2);
            deriv(&P, &tmp, u[0], u[1], W0 + 0.5 * dW, &k3);
            axpy(&tmp, &x, h, &k3);
            deriv(&P, &tmp, u[0], u[1], W0 + dW, &k4);
            axpy(&x, &x, h / 6.0, &k1);
            axpy(&x, &x, h / 3.0, &k2);
            axpy(&x, &x, h / 3.0, &k3);
            axpy(&x, &x, h / 6.0, &k4);
        }
    }
    *w_last = w_at_tk;
    return x.w;
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static volatile double sink; /* every run's result goes here: no run can be dropped */

int main(int argc, char **argv)
{
    int n_runs = 20, i, j;
    double *sec, w = 0.0, w_last = 0.0;
    for (i = 1; i < argc; ++i) {
        const char *eq = strchr(argv[i], '=');
        if (!eq) {
            n_runs = atoi(argv[i]);
            continue;
        }
        for (j = 0; j < (int)(sizeof PARAMS / sizeof PARAMS[0]); ++j)
            if (strlen(PARAMS[j].name) == (size_t)(eq - argv[i]) &&
                strncmp(PARAMS[j].name, argv[i], (size_t)(eq - argv[i])) == 0)
                break;
        if (j == (int)(sizeof PARAMS / sizeof PARAMS[0])) {
            fprintf(stderr, "bare_loop: unknown parameter %s\n", argv[i]);
            return 2;
        }
        *PARAMS[j].value = strtod(eq + 1, NULL);
    }
    if (n_runs < 1 || p_n_cog_harm < 0 || p_n_cog_harm > 4 || p_speed_divider < 1 ||
        p_inverter_delay < 0 || p_inverter_delay > 2) {
        fprintf(stderr, "usage: bare_loop [N >= 1] [name=value ...]\n");
        return 2;
    }
    sec = malloc(sizeof *sec * (size_t)n_runs);
    if (!sec) return 1;
    for (i = 0; i < n_runs; ++i) {
        const double t0 = now_s();
        w = run(&w_last);
        sink = w + w_last;
        sec[i] = now_s() - t0;
    }
    qsort(sec, (size_t)n_runs, sizeof *sec, cmp);
    printf("ticks %ld\n", (long)p_ticks);
    printf("runs %d\n", n_runs);
    printf("best_s %.9f\n", sec[0]);
    printf("median_s %.9f\n", sec[n_runs / 2]);
    printf("omega_last_tick_rad_s %.17g\n", w_last); /* at t = (ticks - 1) ts */
    printf("final_omega_rad_s %.17g\n", w);           /* at t = ticks ts */
    free(sec);
    return 0;
}
