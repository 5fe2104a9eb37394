/* C unit tests of the core: analytical checks that fail when the arithmetic is wrong.
 * Prints one line per failure and "N passed, N failed" at the end; exit code 1 on failure. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "mprc/pi.h"
#include "mprc/plant.h"
#include "mprc/resonator.h"
#include "mprc/servo.h"
#include "mprc/sim.h"

static int passed, failed;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        if (cond) {                                                             \
            ++passed;                                                           \
        } else {                                                                \
            ++failed;                                                           \
            printf("FAIL %s:%d: ", __FILE__, __LINE__);                         \
            printf(__VA_ARGS__);                                                \
            printf("\n");                                                       \
        }                                                                       \
    } while (0)

#ifdef MPRC_USE_FLOAT
static const double TOL = 1e-5;
#else
static const double TOL = 1e-12;
#endif

static void test_pi(void)
{
    mprc_pi pi;
    mprc_real u;
    CHECK(mprc_pi_init(&pi, MPRC_R(-1.0), MPRC_R(1.0), MPRC_R(1e-3), MPRC_PI_BACKWARD) == MPRC_ERR_GAIN,
          "negative kp");
    CHECK(mprc_pi_init(&pi, MPRC_R(1.0), MPRC_R(1.0), MPRC_R(0.0), MPRC_PI_BACKWARD) == MPRC_ERR_PERIOD,
          "zero period");
    CHECK(mprc_pi_init(&pi, MPRC_R(1.0), MPRC_R(1.0), MPRC_R(1e-3), (mprc_pi_form)3) == MPRC_ERR_PARAM,
          "unknown form");
    CHECK(mprc_pi_init(&pi, MPRC_R(2.0), MPRC_R(100.0), MPRC_R(1e-3), MPRC_PI_BACKWARD) == MPRC_OK, "init");
    /* constant error 1 for 10 samples: u[n] = 2 + 0.1 n (backward Euler includes sample n) */
    for (int n = 1; n <= 10; ++n) u = mprc_pi_step(&pi, MPRC_R(1.0));
    CHECK(fabs((double)u - 3.0) < TOL, "PI ramp: u = %g, expected 3", (double)u);
    mprc_pi_undo(&pi);
    CHECK(fabs((double)pi.x - 0.9) < TOL, "undo restores x[n-1] = 0.9, got %g", (double)pi.x);
}

/* The three forms on a unit step e[n] = 1 (n >= 1; e[0] = 0) with kp = 2, ki Ts = 0.1:
 *   backward  u[n] = 2 + 0.1 n        forward  u[n] = 2 + 0.1 (n - 1)
 *   Tustin    u[n] = 2 + 0.1 (n - 1/2)  (the first trapezoid is (0 + 1)/2) */
static void test_pi_forms(void)
{
    const mprc_pi_form forms[3] = {MPRC_PI_BACKWARD, MPRC_PI_FORWARD, MPRC_PI_TUSTIN};
    const double lag[3] = {0.0, 1.0, 0.5};
    for (int f = 0; f < 3; ++f) {
        mprc_pi pi;
        mprc_real u = MPRC_R(0.0);
        CHECK(mprc_pi_init(&pi, MPRC_R(2.0), MPRC_R(100.0), MPRC_R(1e-3), forms[f]) == MPRC_OK, "init form %d", f);
        (void)mprc_pi_step(&pi, MPRC_R(0.0));
        for (int n = 1; n <= 10; ++n) u = mprc_pi_step(&pi, MPRC_R(1.0));
        CHECK(fabs((double)u - (2.0 + 0.1 * (10.0 - lag[f]))) < TOL, "form %d step: u[10] = %g", f, (double)u);
        mprc_pi_undo(&pi);
        u = mprc_pi_step(&pi, MPRC_R(1.0)); /* the undone step again: the same output */
        CHECK(fabs((double)u - (2.0 + 0.1 * (10.0 - lag[f]))) < TOL, "form %d after undo: u = %g", f, (double)u);
        mprc_pi_reset(&pi);
        CHECK(pi.x == MPRC_R(0.0) && pi.e_prev == MPRC_R(0.0), "form %d reset", f);
    }
}

static void table2_params(mprc_servo_params *par);

/* A preload holds its outputs at zero error in every form, and an unknown form is refused. */
static void test_servo_forms(void)
{
    for (int f = 0; f < 3; ++f) {
        mprc_servo_params par;
        mprc_servo s;
        mprc_real u[2], iq = MPRC_R(0.0);
        table2_params(&par);
        par.current_form = par.speed_form = (mprc_pi_form)f;
        CHECK(mprc_servo_init(&s, &par) == MPRC_OK, "form %d init", f);
        (void)mprc_servo_speed_step(&s, MPRC_R(0.5), MPRC_R(0.0)); /* leaves e[n-1] != 0 */
        mprc_servo_current_step(&s, MPRC_R(0.5), MPRC_R(0.2), MPRC_R(0.0), u);
        CHECK(mprc_servo_preload(&s, MPRC_R(1.25), MPRC_R(-2.0), MPRC_R(3.5)) == MPRC_OK, "form %d preload", f);
        for (int k = 0; k < 3; ++k) {
            iq = mprc_servo_speed_step(&s, MPRC_R(1.0), MPRC_R(1.0));
            mprc_servo_current_step(&s, iq, MPRC_R(0.0), iq, u);
        }
        CHECK(iq == MPRC_R(1.25) && u[0] == MPRC_R(-2.0) && u[1] == MPRC_R(3.5),
              "form %d preload holds: iq %g, u %g %g", f, (double)iq, (double)u[0], (double)u[1]);
    }
    {
        mprc_servo_params par;
        mprc_servo s;
        table2_params(&par);
        CHECK(mprc_servo_init(&s, &par) == MPRC_OK, "backward init");
        s.pi_d.x = MPRC_R(1.5);
        par.speed_form = (mprc_pi_form)7;
        CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM && s.pi_d.x == MPRC_R(1.5), "unknown speed form refused");
        par.speed_form = MPRC_PI_BACKWARD;
        par.current_form = (mprc_pi_form)-1;
        CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM, "unknown current form refused");
    }
}

static void test_rotation(void)
{
    const double phis[] = {1e-4, 2.4e-3, 0.3, 1.05, 2.0};
    for (int i = 0; i < 5; ++i) {
        const mprc_rotation r = mprc_rotation_of((mprc_real)phis[i]);
        const mprc_rotation d = mprc_rotation_double(r);
        CHECK(fabs((double)r.sn - sin(phis[i])) < TOL, "sin of %g", phis[i]);
        CHECK(fabs((double)r.cm1 - (cos(phis[i]) - 1.0)) < TOL * (1.0 - cos(phis[i])) + 1e-15,
              "cos - 1 of %g relative to itself", phis[i]);
        CHECK(fabs((double)d.sn - sin(2.0 * phis[i])) < 4 * TOL, "sin of 2 x %g", phis[i]);
    }
    /* powers: n = 2 is the doubling exactly; n = 7 and 12 against sin/cos of n phi */
    for (int i = 0; i < 3; ++i) {
        const mprc_rotation r = mprc_rotation_of((mprc_real)phis[i]);
        const mprc_rotation d = mprc_rotation_double(r);
        const mprc_rotation p2 = mprc_rotation_power(r, 2);
        CHECK(p2.cm1 == d.cm1 && p2.sn == d.sn, "power 2 = doubling, bit for bit (%g)", phis[i]);
        for (int n = 7; n <= 12; n += 5) {
            const mprc_rotation pn = mprc_rotation_power(r, n);
            CHECK(fabs((double)pn.sn - sin(n * phis[i])) < 4 * n * TOL, "sin of %d x %g", n, phis[i]);
            CHECK(fabs((double)pn.cm1 - (cos(n * phis[i]) - 1.0)) < 4 * n * TOL, "cos - 1 of %d x %g", n, phis[i]);
        }
        CHECK(mprc_rotation_power(r, 1).sn == r.sn, "power 1 is itself");
    }
    /* the series rotation (no libm) against libm, small and large angles, both signs */
    {
        const double angles[] = {1e-7, 0.01, -0.05, 0.3, 1.0, -2.5, 3.1};
        for (int i = 0; i < 7; ++i) {
            const mprc_rotation r = mprc_rotation_of_series((mprc_real)angles[i]);
            CHECK(fabs((double)r.sn - sin(angles[i])) < TOL * (1.0 + fabs(sin(angles[i]))), "series sin of %g", angles[i]);
            CHECK(fabs((double)r.cm1 - (cos(angles[i]) - 1.0)) < TOL * (1.0 - cos(angles[i])) + 1e-15,
                  "series cos - 1 of %g", angles[i]);
        }
    }
}

static void test_resonator_gain(void)
{
    /* Driven at its own frequency with theta = 0, eq. (12) integrates: the amplitude of u
     * grows by Ts eps / 2 per sample (the resonant mode is a pole on the unit circle). */
    const double w0 = 60.0, ts = 1e-3, eps = 1.0;
    mprc_resonator r;
    double amp;
    const int n = 20000;
    mprc_resonator_reset(&r);
    mprc_resonator_tune(&r, mprc_rotation_of((mprc_real)(w0 * ts)), MPRC_R(0.0), (mprc_real)eps,
                        (mprc_real)ts, MPRC_R(1.0));
    for (int k = 0; k < n; ++k) mprc_resonator_step(&r, (mprc_real)cos(w0 * ts * k), false);
    /* |z[n]| = Ts eps n / 2 + a bounded term below Ts eps / (2 sin(w0 Ts)) */
    amp = hypot((double)r.x, (double)r.y);
    CHECK(fabs(amp - 0.5 * eps * ts * n) < 1e-3 * 0.5 * eps * ts * n,
          "resonant growth: |z| = %g, expected %g", amp, 0.5 * eps * ts * n);
}

static void test_schedule(void)
{
    mprc_schedule s;
    memset(&s, 0, sizeof s);
    s.n = 3;
    s.w_rad_s[0] = MPRC_R(1.0);
    s.w_rad_s[1] = MPRC_R(382.0);
    s.w_rad_s[2] = MPRC_R(910.0);
    s.theta_rad[0] = MPRC_R(-1.5);
    s.theta_rad[1] = MPRC_R(0.0);
    s.theta_rad[2] = MPRC_R(1.5);
    CHECK(mprc_schedule_check(&s) == MPRC_OK, "valid schedule");
    CHECK(mprc_schedule_eval(&s, MPRC_R(0.5)) == MPRC_R(-1.5), "below the table");
    CHECK(mprc_schedule_eval(&s, MPRC_R(381.0)) == MPRC_R(-1.5), "first segment");
    CHECK(mprc_schedule_eval(&s, MPRC_R(382.0)) == MPRC_R(0.0), "breakpoint belongs right");
    CHECK(mprc_schedule_eval(&s, MPRC_R(2000.0)) == MPRC_R(1.5), "above the table");
    s.interpolate = 1;
    CHECK(fabs((double)mprc_schedule_eval(&s, MPRC_R(646.0)) - 0.75) < 1e-6, "interpolated midpoint");
    {
        int near = -1;
        (void)mprc_schedule_eval_near(&s, MPRC_R(500.0), &near);
        CHECK(near == 1, "nearer the segment's start: its start");
        (void)mprc_schedule_eval_near(&s, MPRC_R(800.0), &near);
        CHECK(near == 2, "nearer the segment's end: its end");
        (void)mprc_schedule_eval_near(&s, MPRC_R(0.5), &near);
        CHECK(near == 0, "below the table: the first point");
    }
    s.w_rad_s[2] = MPRC_R(100.0);
    CHECK(mprc_schedule_check(&s) == MPRC_ERR_SCHEDULE, "unsorted schedule rejected");
}

static mprc_plant_params paper_plant(void)
{
    mprc_plant_params p;
    memset(&p, 0, sizeof p);
    p.pole_pairs = 10;
    p.R_s_ohm = 7.4;
    p.L_d_H = p.L_q_H = 6e-3;
    p.psi_f_Wb = 1.1 / 15.0;
    p.J_kgm2 = 0.024;
    p.omega_coulomb_rad_s = 1e-3;
    p.n_cogging = 60;
    return p;
}

static void test_plant_balance(void)
{
    /* Torque balance: with no disturbance and u_q = R i_q + p omega psi_f, the steady state
     * i_q = B omega / K_T holds (all derivatives zero). */
    mprc_plant_params p = paper_plant();
    mprc_plant_state x = {0.0, 0.0, 1.0, 0.0, 0.0}, dx;
    p.B_Nms_per_rad = 0.011;
    x.i_q_A = 0.011 * 1.0 / 1.1;
    mprc_plant_derivative(&p, &x, -10.0 * 1.0 * 6e-3 * x.i_q_A, 7.4 * x.i_q_A + 10.0 * 1.0 * p.psi_f_Wb,
                          0.0, &dx);
    CHECK(fabs(dx.i_d_A) < 1e-12 && fabs(dx.i_q_A) < 1e-12 && fabs(dx.omega_rad_s) < 1e-12,
          "steady state: di_d %g di_q %g domega %g", dx.i_d_A, dx.i_q_A, dx.omega_rad_s);
    /* the gyro torque is -J_r A_r Omega^2 sin(phi_r): at phi_r = pi/2 it is -J_r A_r Omega^2 */
    p.n_rotor_torque = 1;
    p.rotor_torque_order[0] = 1.0;
    p.rotor_torque_JrAr_kgm2[0] = 1.5e-7;
    x.rotor_angle_rad = 0.5 * 3.141592653589793;
    CHECK(fabs(mprc_plant_torques_at(&p, &x, 1047.0).T_d_Nm + 1.5e-7 * 1047.0 * 1047.0) < 1e-12,
          "gyro torque amplitude");
}

/* One bank row: a resonator of loop at order of angle, gain eps, the paper's fade band, a one-point
 * schedule at theta = 0. */
static mprc_resonator_def row(mprc_loop loop, mprc_angle angle, int order, mprc_real eps, mprc_low_speed low)
{
    mprc_resonator_def d;
    memset(&d, 0, sizeof d);
    d.loop = loop;
    d.angle = angle;
    d.order = order;
    d.axes = loop == MPRC_LOOP_CURRENT ? (MPRC_AXIS_D | MPRC_AXIS_Q) : 0u;
    d.low_speed = low;
    d.gain = eps;
    d.fade_low_rad_s = MPRC_R(0.08);
    d.fade_high_rad_s = MPRC_R(0.1);
    d.schedule.n = 1;
    return d;
}

/* The paper's Table 2 loop gains and its bank of four resonators with zero gains. */
static void table2_params(mprc_servo_params *par)
{
    memset(par, 0, sizeof *par);
    par->ts_current_s = MPRC_R(5e-5);
    par->ts_speed_s = MPRC_R(1e-3);
    par->kp_current_V_per_A = MPRC_R(38.0);
    par->ki_current_V_per_As = MPRC_R(42000.0);
    par->kp_speed_As_per_rad = MPRC_R(13.0);
    par->ki_speed_A_per_rad = MPRC_R(8900.0);
    par->v_max_V = MPRC_R(16.0);
    par->iq_max_A = MPRC_R(3.0);
    par->pole_pairs = MPRC_R(10.0);
    par->hold_decay_s = MPRC_R(5.0);
    par->n_resonators = 4;
    par->resonator[0] = row(MPRC_LOOP_CURRENT, MPRC_ANGLE_ELECTRICAL, 6, MPRC_R(0.0), MPRC_LOW_SPEED_FADE);
    par->resonator[1] = row(MPRC_LOOP_CURRENT, MPRC_ANGLE_ELECTRICAL, 12, MPRC_R(0.0), MPRC_LOW_SPEED_FADE);
    par->resonator[2] = row(MPRC_LOOP_SPEED, MPRC_ANGLE_MECHANICAL, 60, MPRC_R(0.0), MPRC_LOW_SPEED_HOLD);
    par->resonator[3] = row(MPRC_LOOP_SPEED, MPRC_ANGLE_EXTERNAL, 1, MPRC_R(0.0), MPRC_LOW_SPEED_NONE);
}

static void test_servo_faults(void)
{
    mprc_servo_params par;
    mprc_servo s;
    mprc_real u[2];
    table2_params(&par);
    CHECK(mprc_servo_init(NULL, &par) == MPRC_ERR_NULL, "null instance");
    par.iq_max_A = MPRC_R(0.0);
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_LIMIT, "zero current limit");
    par.iq_max_A = MPRC_R(3.0);
    par.resonator[2].schedule.n = 0;
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_SCHEDULE, "empty schedule");
    par.resonator[2].schedule.n = 1;
    par.resonator[1].angle = (mprc_angle)7;
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM, "unknown angle");
    par.resonator[1].angle = MPRC_ANGLE_ELECTRICAL;
    par.resonator[1].order = 0;
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM, "order 0");
    par.resonator[1].order = 12;
    par.resonator[0].axes = 0u;
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM, "a current resonator on no axis");
    par.resonator[0].axes = MPRC_AXIS_Q;
    par.n_resonators = MPRC_RES_MAX + 1;
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM, "more resonators than MPRC_RES_MAX");
    par.n_resonators = 4;
    par.resonator[3].gain = MPRC_R(-1.0);
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_GAIN, "negative resonator gain");
    par.resonator[3].gain = MPRC_R(0.0);
    par.pole_pairs = MPRC_R(2.5);
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM, "non-integer pole pairs");
    par.pole_pairs = MPRC_R(10.0);
    CHECK(mprc_servo_init(&s, &par) == MPRC_OK, "valid parameters");
    s.pi_d.x = MPRC_R(1.5);
    par.ki_speed_A_per_rad = MPRC_R(-1.0);
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_GAIN && s.pi_d.x == MPRC_R(1.5),
          "a failed init leaves the running servo as it was");
    par.ki_speed_A_per_rad = MPRC_R(8900.0);
    par.hold_decay_s = MPRC_R(0.0);
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM && s.pi_d.x == MPRC_R(1.5), "zero hold decay refused");
    par.hold_decay_s = (mprc_real)NAN;
    CHECK(mprc_servo_init(&s, &par) == MPRC_ERR_PARAM, "NaN hold decay refused");
    par.hold_decay_s = (mprc_real)INFINITY;
    CHECK(mprc_servo_init(&s, &par) == MPRC_OK && s.group[2].hold_rm1 == MPRC_R(0.0) &&
          s.group[0].hold_rm1 == MPRC_R(0.0), "infinite hold decay: none");
    par.hold_decay_s = MPRC_R(5.0);
    CHECK(mprc_servo_init(&s, &par) == MPRC_OK, "valid parameters again");
    mprc_servo_current_step(&s, MPRC_R(0.1), (mprc_real)NAN, MPRC_R(0.0), u);
    CHECK(s.fault == MPRC_FAULT_CURRENT_INPUT && u[0] == MPRC_R(0.0), "NaN current raises a fault");
    CHECK(isfinite(s.pi_d.x) && isfinite(s.pi_q.x), "states stay finite");
    /* the circular voltage limit holds */
    mprc_servo_current_step(&s, MPRC_R(3.0), MPRC_R(0.0), MPRC_R(0.0), u);
    CHECK(sqrt((double)(u[0] * u[0] + u[1] * u[1])) <= 16.0 * (1 + 1e-6), "voltage limit");
}

/* A speed period: the speed step and the current steps of its period (which retune the bank, mprc/servo.h). */
static void speed_tick(mprc_servo *s, mprc_real omega_ref_rad_s, mprc_real omega_rad_s)
{
    mprc_real u[2];
    const mprc_real iq = mprc_servo_speed_step(s, omega_ref_rad_s, omega_rad_s);
    const int m = (int)(s->par->ts_speed_s / s->par->ts_current_s + MPRC_R(0.5));
    for (int k = 0; k < m; ++k) mprc_servo_current_step(s, iq, MPRC_R(0.0), iq, u);
}

/* The 6p omega speed resonator's low-speed handover: below fade_low its phasor is held (no
 * input), turns with the signed angle and decays by exp(-Ts/tau) per sample; its output is
 * never weighted, so nothing is dumped when the speed enters the band. */
static void test_speed_handover(void)
{
    mprc_servo_params par;
    mprc_servo s;
    double mag0, mag1;
    int k;
    table2_params(&par);
    par.hold_decay_s = MPRC_R(0.5);
    par.n_resonators = 1;
    par.resonator[0] = row(MPRC_LOOP_SPEED, MPRC_ANGLE_MECHANICAL, 60, MPRC_R(8000.0), MPRC_LOW_SPEED_HOLD);
    par.resonator[0].schedule.theta_rad[0] = MPRC_R(-1.5707963267948966);
    CHECK(mprc_servo_init(&s, &par) == MPRC_OK, "handover parameters");
    mprc_servo_enable(&s, false, true);
    speed_tick(&s, MPRC_R(0.5), MPRC_R(0.5)); /* tuned at full weight */
    s.speed[0].x = MPRC_R(1.0);
    s.speed[0].y = MPRC_R(0.0);
    speed_tick(&s, MPRC_R(0.09), MPRC_R(0.09)); /* in the band: e = 0 */
    CHECK(s.speed[0].fade == MPRC_R(1.0), "output weight 1 in the band");
    mag0 = hypot((double)s.speed[0].x, (double)s.speed[0].y);
    CHECK(fabs(mag0 - 1.0) < 1e-6, "the band does not shrink the phasor");
    speed_tick(&s, MPRC_R(0.05), MPRC_R(-0.01)); /* below the band: held from the next step */
    mag0 = hypot((double)s.speed[0].x, (double)s.speed[0].y);
    for (k = 0; k < 500; ++k) speed_tick(&s, MPRC_R(0.05), MPRC_R(-0.01)); /* held */
    mag1 = hypot((double)s.speed[0].x, (double)s.speed[0].y);
    CHECK(s.speed[0].gc == MPRC_R(0.0) && s.speed[0].gs == MPRC_R(0.0), "held: no input");
    CHECK(fabs(mag1 / mag0 - exp(-1.0)) < 1e-4, "held: decays with tau (500 samples of 1 ms, tau 0.5 s)");
}

int main(void)
{
    test_pi();
    test_pi_forms();
    test_rotation();
    test_resonator_gain();
    test_schedule();
    test_plant_balance();
    test_servo_faults();
    test_servo_forms();
    test_speed_handover();
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
