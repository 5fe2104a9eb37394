/* The feedforward (anticogging) table of the servo's speed loop: its parameters and limits. */
#ifndef MPRC_FF_H
#define MPRC_FF_H

#include "mprc/real.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Capacity of the feedforward table (a build may set its own, a power of two >= MPRC_FF_BINS_MIN). */
#ifndef MPRC_FF_BINS_MAX
#define MPRC_FF_BINS_MAX 256
#endif
/* The smallest table, and the most periods per mechanical turn. */
#define MPRC_FF_BINS_MIN 4
#define MPRC_FF_ORDER_MAX 10000

/* A calibrated feedforward (anticogging) table: the current [A] that cancels a torque periodic in the
 * mechanical angle, over one period of phi = order theta_m (mod 2 pi), read with interpolation at the
 * measured angle (mprc_servo_set_angle) and added to iq_ref while the speed compensation is on. From
 * `mprc calibrate`. */
typedef struct {
    int n_bins;                   /* N, a power of two in [MPRC_FF_BINS_MIN, MPRC_FF_BINS_MAX]; 0: no feedforward */
    int order;                    /* periods per mechanical turn, 1..MPRC_FF_ORDER_MAX (the cogging's: Nco) */
    mprc_real table_A[MPRC_FF_BINS_MAX]; /* the table [A], N entries used, finite */
} mprc_ff_def;

#ifdef __cplusplus
}
#endif

#endif
