/* The alternatives' per-sample cost under callgrind (benchmarks/alternatives_cost.py):
 *   alternatives_ticks rc|rc_read|rc_update|eso|servo_pi|servo_rc N
 *       rc, rc_read, rc_update: N steps of mprc_rc_step (64 bins, learning, the angle advancing
 *       0.06 rad per sample: case 2's 60 theta at 1 rad/s), of its read alone (bench_rc_read) or of
 *       its table update alone (bench_rc_update: the update as the servo calls it, given the read's
 *       x = phi N / 2 pi and the bins dx moved since the last sample);
 *       eso: N steps of mprc_eso_step; eso_res: the same with the bank's two resonant terms (60 omega
 *       and Omega at 10000 rpm) retuned at every sample with omega varying, as in the servo
 *       (mprc_eso_tune, then mprc_eso_step; w_o 2500 and w_h 100 rad/s);
 *       servo_pi, servo_rc: N calls of mprc_servo_speed_step of a servo without resonators, with no
 *       table (servo_pi) or with the two tables of `--controller rc` (servo_rc: 60 theta_m and the
 *       rotor angle, 64 bins each, learning), the gimbal angle given unreduced (1 rad/s) and the
 *       rotor at 1047 rad/s: their difference is what the tables cost in the servo, the angle's
 *       reduction and increments (once per sample for every table) included.
 * Prints a checksum. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mprc/eso.h"
#include "mprc/rc.h"
#include "mprc/servo.h"

/* the test signals' sine: the C library's (a driver's input, not the controller's arithmetic) */
#ifdef MPRC_USE_FLOAT
#define signal_sin sinf
#else
#define signal_sin sin
#endif

/* Out of line so that callgrind counts each part apart (the step inlines both). */
__attribute__((noinline)) mprc_real bench_rc_read(const mprc_rc *rc, const mprc_real *table, mprc_real phi)
{
    return mprc_table_read_inline(table, rc->mask, phi * rc->bins_per_rad);
}

__attribute__((noinline)) void bench_rc_update(const mprc_rc *rc, mprc_real *table, mprc_real x, mprc_real dx,
                                               mprc_real e)
{
    mprc_rc_update_inline(rc, table, x, dx, e);
}

static mprc_servo servo;

static int run_servo(long n, int n_rc)
{
    mprc_servo_params p;
    mprc_real sum = MPRC_R(0.0), theta = MPRC_R(0.0);
    long i;
    memset(&p, 0, sizeof p);
    p.ts_current_s = MPRC_R(50e-6);
    p.ts_speed_s = MPRC_R(1e-3);
    p.kp_current_V_per_A = MPRC_R(38.0);
    p.ki_current_V_per_As = MPRC_R(42000.0);
    p.kp_speed_As_per_rad = MPRC_R(13.0);
    p.ki_speed_A_per_rad = MPRC_R(8900.0);
    p.v_max_V = MPRC_R(16.0);
    p.iq_max_A = MPRC_R(1e6); /* never reached: the limit's hold does not stop the learning */
    p.pole_pairs = MPRC_R(10.0);
    p.hold_decay_s = (mprc_real)INFINITY;
    p.current_form = p.speed_form = MPRC_PI_BACKWARD;
    p.n_rc = n_rc;
    p.rc[0] = (mprc_rc_def){MPRC_ANGLE_MECHANICAL, 60, 64, MPRC_R(0.3), MPRC_R(0.999), MPRC_R(1.0)};
    p.rc[1] = (mprc_rc_def){MPRC_ANGLE_EXTERNAL, 1, 64, MPRC_R(0.3), MPRC_R(0.999), MPRC_R(1.0)};
    if (mprc_servo_init(&servo, &p) != MPRC_OK) return 1;
    mprc_servo_enable(&servo, true, true);
    mprc_servo_set_rotor_speed(&servo, MPRC_R(1047.2));
    for (i = 0; i < n; ++i) {
        const mprc_real omega = MPRC_R(1.0) + MPRC_R(1e-3) * signal_sin(MPRC_R(60.0) * theta);
        theta = theta + MPRC_R(1e-3);
        mprc_servo_set_angle(&servo, theta);
        sum = sum + mprc_servo_speed_step(&servo, MPRC_R(1.0), omega);
    }
    printf("%g %d\n", (double)sum, (int)servo.speed_saturated);
    return 0;
}

int main(int argc, char **argv)
{
    const long n = argc > 2 ? atol(argv[2]) : 1000;
    mprc_real table[MPRC_RC_BINS_MAX], sum = MPRC_R(0.0), phi = MPRC_R(0.0);
    long i;
    if (argc < 3) return 2;
    if (strcmp(argv[1], "servo_pi") == 0 || strcmp(argv[1], "servo_rc") == 0)
        return run_servo(n, strcmp(argv[1], "servo_rc") == 0 ? 2 : 0);
    if (strncmp(argv[1], "rc", 2) == 0) {
        const int part = strcmp(argv[1], "rc_read") == 0 ? 1 : strcmp(argv[1], "rc_update") == 0 ? 2 : 0;
        const mprc_real step = MPRC_R(0.06);
        mprc_rc rc;
        if (mprc_rc_init(&rc, 64, MPRC_R(0.3), MPRC_R(0.999), MPRC_R(1.0)) != MPRC_OK) return 1;
        mprc_rc_reset(&rc, table);
        for (i = 0; i < n; ++i) {
            mprc_real e;
            phi = phi + step;
            if (phi >= MPRC_R(6.283185307179586)) phi = phi - MPRC_R(6.283185307179586);
            e = signal_sin(phi) * MPRC_R(1e-3);
            if (part == 0) sum = sum + mprc_rc_step(&rc, table, phi, e, true);
            else if (part == 1) sum = sum + bench_rc_read(&rc, table, phi);
            else bench_rc_update(&rc, table, phi * rc.bins_per_rad, step * rc.bins_per_rad, e);
        }
        if (part == 2) sum = table[0] + table[17];
    } else if (strcmp(argv[1], "eso_res") == 0) {
        mprc_eso eso;
        mprc_real w[2];
        if (mprc_eso_init(&eso, MPRC_R(2500.0), MPRC_R(45.8), MPRC_R(1e-3)) != MPRC_OK ||
            mprc_eso_init_harmonics(&eso, 2, MPRC_R(100.0), MPRC_R(20.0)) != MPRC_OK)
            return 1;
        for (i = 0; i < n; ++i) {
            const mprc_real omega = MPRC_R(1.0) + MPRC_R(1e-3) * (mprc_real)(i % 7); /* a new speed each sample */
            w[0] = MPRC_R(60.0) * omega;
            w[1] = MPRC_R(1047.1975511965977);
            mprc_eso_tune(&eso, w);
            sum = sum + mprc_eso_step(&eso, omega, MPRC_R(0.1));
        }
    } else {
        mprc_eso eso;
        if (mprc_eso_init(&eso, MPRC_R(250.0), MPRC_R(45.8), MPRC_R(1e-3)) != MPRC_OK) return 1;
        for (i = 0; i < n; ++i) sum = sum + mprc_eso_step(&eso, MPRC_R(1.0) + MPRC_R(1e-3) * (mprc_real)(i % 7), MPRC_R(0.1));
    }
    printf("%g\n", (double)sum);
    return 0;
}
