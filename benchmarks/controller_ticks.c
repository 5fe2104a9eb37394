/* controller_ticks.c: N complete 20 kHz controller ticks, for counting instructions per tick.
 *
 *   mprc export-c --preset corrected --out build        (writes build/mprc_design.h)
 *   cc -O2 -ffp-contract=off [-DMPRC_USE_FLOAT] -Icore/control/include -Ibuild benchmarks/controller_ticks.c \
 *      core/control/src/pi.c core/control/src/eso.c core/control/src/rc.c core/control/src/resonator.c core/control/src/servo.c -lm -o ticks
 *   valgrind --tool=callgrind --callgrind-out-file=cg.N1 ./ticks N1     (and again with N2)
 *   instructions per tick = (Ir(N2) - Ir(N1)) / (N2 - N1)
 * benchmarks/controller_cost.py does all of it for float and double.
 *
 * One tick is what the drive's PWM interrupt runs (see the exported main.c): both current PIs
 * and all four current resonators (d and q axes, 6p and 12p omega) with the circular voltage
 * limit, and on every MPRC_DESIGN_SPEED_DIVIDER-th tick the speed task: mprc_servo_set_rotor_speed
 * and mprc_servo_speed_step (speed PI, both speed resonators, the retuning of all six
 * resonators: their rotations, phase schedules and sin/cos of the phases). The speed work is
 * thus amortized over the ticks of its period, as on the target.
 *
 * Operating point: the paper's case 2, omega = 1 rad/s and Omega = 10000 rpm, every resonator
 * on (the design's enable mask and mprc_servo_enable(true, true)). The inputs are a
 * precomputed table of one second of current and speed samples (the setup is the same for
 * every N, so it cancels in the difference): the measured q current is the reference plus a
 * small sinusoid, the d current and the speed small sinusoids about 0 and 1 rad/s, all off the
 * resonant frequencies, so the states stay bounded and the limits inactive, as in a settled
 * loop (the program prints the saturation flags: 0 0). The table walk adds a few loads and a counter per tick. The loop's outputs feed a
 * checksum printed at the end, so that the compiler cannot drop any of the work. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "mprc_design.h" /* the exported design: mprc export-c --out DIR, then -IDIR */

#define TABLE_TICKS 20000 /* one second at 20 kHz: a whole number of speed periods */
#define SPEED_ENTRIES (TABLE_TICKS / MPRC_DESIGN_SPEED_DIVIDER)

static mprc_servo servo;
static mprc_real id_table[TABLE_TICKS], iq_table[TABLE_TICKS];
static mprc_real omega_table[SPEED_ENTRIES];

int main(int argc, char **argv)
{
    const long n = argc > 1 ? atol(argv[1]) : 100000;
    /* ticks per speed task: the design's divider, or argv[2] (twice as often: the difference in
     * instructions is the speed task's own cost, for the worst tick) */
    const int divider = argc > 2 ? atoi(argv[2]) : MPRC_DESIGN_SPEED_DIVIDER;
    const double ts = 1.0 / MPRC_DESIGN_F_CURRENT_HZ;
    const double rotor_rad_s = 10000.0 * 2.0 * 3.14159265358979323846 / 60.0;
    mprc_real iq_ref = MPRC_R(0.2), u[2];
    double sum = 0.0;
    long k;
    int j = 0, m = 0, s = 0;
    for (k = 0; k < TABLE_TICKS; ++k) {
        const double t = (double)k * ts;
        id_table[k] = (mprc_real)(1e-3 * sin(2.0 * 3.14159265358979323846 * 230.0 * t));
        iq_table[k] = (mprc_real)(2e-3 * sin(2.0 * 3.14159265358979323846 * 170.0 * t));
        if (k % MPRC_DESIGN_SPEED_DIVIDER == 0)
            omega_table[k / MPRC_DESIGN_SPEED_DIVIDER] =
                (mprc_real)(1.0 + 1e-4 * sin(2.0 * 3.14159265358979323846 * 3.0 * t));
    }
    if (mprc_servo_init(&servo, &mprc_design_params) != MPRC_OK) {
        fprintf(stderr, "the design's parameters were rejected\n");
        return 1;
    }
    mprc_servo_preload(&servo, MPRC_R(0.2), MPRC_R(0.0), MPRC_R(7.3));
    mprc_servo_enable(&servo, true, true);

    for (k = 0; k < n; ++k) {
        if (m == 0) { /* 1 kHz speed task */
            mprc_servo_set_rotor_speed(&servo, (mprc_real)rotor_rad_s);
            iq_ref = mprc_servo_speed_step(&servo, MPRC_R(1.0), omega_table[s]);
            if (++s == SPEED_ENTRIES) s = 0;
        }
        if (++m == divider) m = 0;
        mprc_servo_current_step(&servo, iq_ref, id_table[j], iq_ref + iq_table[j], u);
        if (++j == TABLE_TICKS) j = 0;
        sum += (double)u[0] + (double)u[1];
    }
    printf("%ld ticks, mprc_real = %s, checksum %.17g, faults %u, saturated %d %d\n", n,
           sizeof(mprc_real) == sizeof(float) ? "float" : "double", sum,
           (unsigned)mprc_servo_fault(&servo), (int)servo.current_saturated, (int)servo.speed_saturated);
    return 0;
}
