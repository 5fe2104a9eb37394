/* The servo controller: speed PI (speed-loop rate) over d/q current PI (current-loop rate), with
 * a bank of phase-shift resonant controllers (eqs. (14) and (24) of the paper, any number, any
 * orders) beside each PI.
 *
 * Use (the two tasks of a drive):
 *   mprc_servo_init(&s, &params);                        once; checks every parameter
 *   every speed period:   iq_ref = mprc_servo_speed_step(&s, omega_ref, omega_meas);
 *   every current period: mprc_servo_current_step(&s, iq_ref, id_meas, iq_meas, &u);
 * The external (e.g. high-speed rotor) speed comes from its own drive: mprc_servo_set_rotor_speed.
 * Nothing reads a clock: the periods are parameters. Nothing allocates.
 *
 * The bank: rows mprc_resonator_def, each a resonator of one loop at an order of one angle:
 *   electrical  w0 = order p |omega|      mechanical  w0 = order |omega|
 *   external    w0 = order |Omega|        (omega: measured gimbal speed, Omega: set_rotor_speed)
 * retuned to the measured speeds of every speed step. A resonator whose w0 Ts reaches pi (its
 * loop's Nyquist frequency) is switched off and cleared until it comes back below.
 * The retune is spread over the speed period, so that no interrupt carries all of it: the speed step
 * computes each angle source's rotation from the measured speeds, and the current steps of the next
 * ticks retune the rows from it in bank order after their outputs, k = ceil(rows / (M - 1)) a step
 * (M = ts_speed_s / ts_current_s, rounded; M = 1: all of them in the speed step's own tick). Row r's
 * new coefficients (r from 0) thus take effect floor(r / k) + 2 current ticks after the speed step: a
 * speed-loop row's at the next speed step (its frequency follows the speed one speed period late). A
 * speed step that finds rows not yet retuned (fewer current steps than M since the last) retunes them
 * first.
 * Cost of a retune: one sin/cos pair per angle source and loop (each row's rotation is a power of
 * its group's base rotation, the base order being the gcd of the group's orders), and the
 * phase's cos/sin only when its schedule gives a new phase (never, between breakpoints, for a
 * piecewise-constant schedule), without libm: the cos/sin of the nearest table point (computed at
 * init) turned by the rest of the phase (mprc_rotation_of_series).
 * Low gimbal speed, with f = clamp((|omega| - fade_low) / (fade_high - fade_low), 0, 1) per row:
 *   MPRC_LOW_SPEED_NONE  f is not used (the paper's rotor resonator: it adapts at every omega).
 *   MPRC_LOW_SPEED_FADE  input and output weighted by f (gain eps f^2); cleared at f = 0 (the
 *                        paper's rule that below 0.1 rad/s the current resonators stop).
 *   MPRC_LOW_SPEED_HOLD  a handover, not a fade: its output is never weighted, only its input
 *                        (gain eps f), so the cancelling current is not dumped. Its phasor turns
 *                        with the signed angle (w0 Ts per sample, omega signed), so that below
 *                        fade_low, where it no longer adapts, it keeps giving the cancelling current
 *                        as a function of the angle, through a reversal too; there it decays with
 *                        the time constant hold_decay_s. */
#ifndef MPRC_SERVO_H
#define MPRC_SERVO_H

#include <stdbool.h>
#include <stdint.h>
#include "mprc/enums.h"
#include "mprc/eso.h"
#include "mprc/ff.h"
#include "mprc/pi.h"
#include "mprc/rc.h"
#include "mprc/resonator.h"

/* link names carry the precision (MPRC_SYMBOL in mprc/real.h) */
#define mprc_servo_init MPRC_SYMBOL(mprc_servo_init)
#define mprc_servo_reset MPRC_SYMBOL(mprc_servo_reset)
#define mprc_servo_preload MPRC_SYMBOL(mprc_servo_preload)
#define mprc_servo_enable MPRC_SYMBOL(mprc_servo_enable)
#define mprc_servo_set_rotor_speed MPRC_SYMBOL(mprc_servo_set_rotor_speed)
#define mprc_servo_speed_step MPRC_SYMBOL(mprc_servo_speed_step)
#define mprc_servo_current_step MPRC_SYMBOL(mprc_servo_current_step)
#define mprc_servo_fault MPRC_SYMBOL(mprc_servo_fault)
#define mprc_servo_set_angle MPRC_SYMBOL(mprc_servo_set_angle)

#ifdef __cplusplus
extern "C" {
#endif

/* Capacity of a bank: resonators in all, in any split between the two loops (a build may set its own). */
#ifndef MPRC_RES_MAX
#define MPRC_RES_MAX 16
#endif

/* The largest pole-pair count, and the largest electrical order (order p) of a resonator. */
#define MPRC_POLE_PAIRS_MAX 10000
#define MPRC_ELECTRICAL_ORDER_MAX 1000000

/* One resonator of the bank. */
typedef struct {
    mprc_loop loop;               /* its loop */
    mprc_angle angle;             /* the angle it follows */
    int order;                    /* harmonic of that angle, >= 1 (electrical: order p <= MPRC_ELECTRICAL_ORDER_MAX) */
    uint32_t axes;                /* current loop: MPRC_AXIS_* bits, at least one; speed loop: 0 */
    mprc_low_speed low_speed;     /* low-gimbal-speed behaviour */
    mprc_real gain;               /* eps: [V/(A s)] in the current loop, [A/rad] in the speed loop, >= 0 */
    mprc_real fade_low_rad_s;     /* |omega| below which f = 0 [rad/s], >= 0 (NONE: unused) */
    mprc_real fade_high_rad_s;    /* |omega| above which f = 1 [rad/s], > fade_low (NONE: unused) */
    mprc_schedule schedule;       /* theta(w0) */
} mprc_resonator_def;

/* Fault flags (bits of mprc_servo.fault). */
#define MPRC_FAULT_CURRENT_INPUT 1u /* a non-finite current or iq_ref was given */
#define MPRC_FAULT_SPEED_INPUT 2u   /* a non-finite speed, speed reference or gimbal angle was given */
#define MPRC_FAULT_ROTOR_INPUT 4u   /* a non-finite rotor speed was given */
#define MPRC_FAULT_SPEED_STATE 8u   /* the speed task's command came out non-finite (a state overflowed):
                                     * the last command is held until a reset */

typedef struct {
    mprc_real ts_current_s;         /* current-loop period [s] (paper: 50e-6) */
    mprc_real ts_speed_s;           /* speed-loop period [s] (paper: 1e-3) */
    mprc_real kp_current_V_per_A;   /* K_qp = K_dp [V/A] */
    mprc_real ki_current_V_per_As;  /* K_qi = K_di [V/(A s)] */
    mprc_real kp_speed_As_per_rad;  /* K_vp [A s/rad] */
    mprc_real ki_speed_A_per_rad;   /* K_vi [A/rad] */
    mprc_real v_max_V;              /* circular voltage limit |u_dq| [V]; <= 0: none */
    mprc_real iq_max_A;             /* limit on |iq_ref| [A], > 0 */
    mprc_real pole_pairs;           /* p, a positive integer, at most MPRC_POLE_PAIRS_MAX */
    mprc_real hold_decay_s;         /* time constant of a held (MPRC_LOW_SPEED_HOLD) phasor below
                                       its fade_low [s], > 0; +inf: no decay */
    mprc_pi_form current_form;      /* discretization of the d/q current PIs (mprc/pi.h) */
    mprc_pi_form speed_form;        /* discretization of the speed PI (mprc/pi.h) */
    int n_resonators;               /* rows of the bank used, 0..MPRC_RES_MAX */
    mprc_resonator_def resonator[MPRC_RES_MAX]; /* the bank, in the order their outputs are added */
    mprc_eso_params eso;            /* the disturbance observer's compensation of iq_ref (mprc/eso.h),
                                       switched with the speed resonators (mprc_servo_enable) */
    int n_rc;                       /* repetitive controllers used, 0..MPRC_RC_MAX (switched with the speed
                                       resonators; their outputs add to the speed PI's error) */
    mprc_rc_def rc[MPRC_RC_MAX];    /* their tables' angles and parameters */
    mprc_ff_def ff;                 /* the feedforward table (n_bins 0: none) */
} mprc_servo_params;

/* A group of the bank: the resonators of one loop on one angle source (gimbal: electrical and
 * mechanical; external), each at a multiple of the group's base (the gcd of their multiples of
 * the source speed). Derived by init. */
typedef struct {
    mprc_real base;                    /* base multiple of the source speed (0: group empty) */
    mprc_real ts_s;                    /* its loop's period [s] */
    mprc_real hold_rm1;                /* exp(-ts_s / hold_decay_s) - 1: a held phasor's decay per sample */
    mprc_real speed_rad_s;             /* the source speed of the last retune (NaN: none yet) */
    mprc_rotation rot;                 /* its base rotation e^{j base speed ts} */
} mprc_servo_group;

/* One row's derived data (its state lives in the loop's arrays of mprc_servo, at slot). */
typedef struct {
    int group;                         /* index into mprc_servo.group */
    int power;                         /* its rotation = the group's base rotation ^ power */
    int slot;                          /* its index in its loop's resonator arrays */
    mprc_real multiple;                /* w0 = multiple |source speed| */
    mprc_real theta_rad;               /* the phase of the last retune (NaN: none yet) */
    mprc_real cos_theta, sin_theta;    /* its cos and sin */
} mprc_servo_row;

/* The current loop's resonators of one row, structure of arrays: lane 0 its d axis, lane 1 its q
 * axis (the fields of mprc_resonator, one element per lane), so that the d and q updates of a sample
 * are the same operations on adjacent elements, which a compiler does as one vector operation
 * (benchmarks/CONTROLLER_COST.md). A silent lane (absent axis, off, faded out) is all zeros: its
 * update keeps it zero and its output is +0, as a skipped step's would be. */
typedef struct {
    mprc_real cm1[2];                  /* cos(w0 Ts) - 1 */
    mprc_real sn[2];                   /* sin(w0 Ts) */
    mprc_real gc[2], gs[2];            /* Ts eps f cos(th), Ts eps f sin(th) */
    mprc_real fade[2];                 /* output weight f */
    mprc_real x[2], y[2];              /* state z = x + j y [V] */
} mprc_resonator_dq;

typedef struct {
    const mprc_servo_params *par;      /* the parameters (mprc_servo_init's p, read in place) */
    mprc_real v_max2_V2;               /* v_max_V^2 [V^2], +inf without a voltage limit (from init) */
    mprc_pi pi_d, pi_q, pi_speed;
    mprc_servo_group group[4];         /* [loop * 2 + (angle == external)] */
    mprc_servo_row row[MPRC_RES_MAX];  /* row i of the bank */
    int n_current, n_speed;            /* rows in each loop */
    int n_rows;                        /* rows of the bank, par->n_resonators */
    int retune_next;                   /* the next row to retune (negative: the speed step's own tick, none;
                                          n_rows: none pending) */
    int retune_start;                  /* retune_next after a speed step: -retune_per_step, or 0 when M = 1 */
    int retune_per_step;               /* rows retuned per current step, ceil(rows / (M - 1)), from init */
    mprc_real retune_omega_rad_s;      /* the measured gimbal speed of the rows' retune (signed) [rad/s] */
    mprc_real retune_rotor_rad_s;      /* |Omega| of the rows' retune [rad/s] */
    /* the resonators, contiguous per loop in bank order (the per-tick loops walk them) */
    mprc_resonator_dq current[MPRC_RES_MAX];
    mprc_resonator speed[MPRC_RES_MAX];
    /* cos and sin of each schedule point's phase, from init (libm there, not in the retune) */
    mprc_real cos_point[MPRC_RES_MAX][MPRC_SCHEDULE_MAX], sin_point[MPRC_RES_MAX][MPRC_SCHEDULE_MAX];
    mprc_eso eso;                      /* the disturbance observer (par.eso.on) */
    bool eso_engage;                   /* the next speed step makes the bumpless switch to the ESO law */
    mprc_real eso_bump_A;              /* the ADRC switch's decaying difference b [A] */
    mprc_real eso_bump_decay;          /* exp(-w_c Ts), from init */
    mprc_rc rc[MPRC_RC_MAX];           /* the repetitive controllers (par.n_rc) */
    mprc_real rc_table[MPRC_RC_MAX][MPRC_RC_BINS_MAX]; /* their tables [rad/s] */
    mprc_real rc_bins_per_rad[MPRC_RC_MAX]; /* c = order N / 2 pi [bins/rad of the table's angle], from init */
    mprc_real rc_gimbal_prev_rad;      /* theta_m mod 2 pi at the tables' last step [rad] */
    bool rc_primed;                    /* false after reset and switching: the tables' next step only reads */
    mprc_real ff_bins_per_rad;         /* par.ff.order par.ff.n_bins / 2 pi [bins/rad of theta_m], from init */
    mprc_real gimbal_angle_rad;        /* last measured gimbal angle theta_m (mprc_servo_set_angle) */
    mprc_real rotor_angle_rad;         /* phi_r in [0, 2 pi), integrated from |Omega| at each speed step
                                          (with repetitive controllers; else 0) */
    mprc_real rotor_speed_rad_s;       /* last |Omega| set */
    mprc_real iq_ref_A;                /* last iq_ref output */
    bool current_on, speed_on;         /* resonators switched on (runtime) */
    bool current_saturated;            /* last current output hit the voltage limit */
    bool speed_saturated;              /* last iq_ref hit the current limit */
    uint32_t fault;                    /* MPRC_FAULT_* bits, sticky until reset */
} mprc_servo;

/* Check p, keep a pointer to it and reset. MPRC_OK or the first error found (and s unchanged).
 * *p is read in place at every step, not copied (on a microcontroller, const data in flash): it must
 * stay valid and unchanged while s is in use; to change parameters, init again. */
mprc_status mprc_servo_init(mprc_servo *s, const mprc_servo_params *p);

/* Clear every state, the fault flags and the saturation flags; parameters stay. */
void mprc_servo_reset(mprc_servo *s);

/* Start from a steady state: the speed integrator holds iq_A, the current integrators
 * hold ud_V and uq_V and e[n-1] = 0 (so that zero error gives those outputs in every PI form:
 * backward and Tustin x[n] = x[n-1] + 0, forward u[n] = x[n-1]). MPRC_ERR_PARAM, and nothing
 * changes, when a value is not finite, |iq_A| exceeds iq_max_A or |u| exceeds v_max_V. */
mprc_status mprc_servo_preload(mprc_servo *s, mprc_real iq_A, mprc_real ud_V, mprc_real uq_V);

/* Switch the current-loop and speed-loop resonators on or off. Switching on starts from
 * a cleared state (no bump); switching off clears it. The speed switch also switches the ESO's
 * compensation (eso.on): its observer runs from init whatever the switch; on, the next speed step
 * gives the PI law's command and the difference to the ESO law's decays at w_c (ADRC) or goes to the
 * PI's integrator (beside the PI); off, the PI's integrator takes the ESO law's last command. */
void mprc_servo_enable(mprc_servo *s, bool current_on, bool speed_on);

/* External (rotor) speed Omega [rad/s] for the external-angle resonators, used from the next
 * speed step (its magnitude: the external angle's resonators follow |Omega|). */
void mprc_servo_set_rotor_speed(mprc_servo *s, mprc_real rotor_speed_rad_s);

/* The measured mechanical gimbal angle theta_m [rad] for the mechanical-angle repetitive
 * controllers, used from the next speed step (any value: it is taken mod 2 pi). */
void mprc_servo_set_angle(mprc_servo *s, mprc_real theta_m_rad);

/* Speed task: returns iq_ref [A] from the reference and measured gimbal speeds [rad/s],
 * and starts the retune of every resonator to the measured speeds (the current steps that follow
 * make it, a few rows each: the header's comment):
 *   iq_ref = clamp(PI(e + sum_r RC_r(e)) + sum_k R_k(e) - [eso on] f^ / b0 + FF(phi), +-iq_max)
 *   (f^: mprc/eso.h, its input the measured speed and the last iq_ref output, running from init; with
 *   eso.gain_As_per_rad = k_c > 0 the PI term is k_c (e + sum_r RC_r(e)) while the ESO is on (ADRC);
 *   the switch on and off is bumpless (mprc_servo_enable, servo.c); RC_r: mprc/rc.h at
 *   phi_r[n] = phi_r[n-1] + |Omega| Ts (mod 2 pi) or order theta_m (mod 2 pi), learning while
 *   iq_ref was not limited; FF: the feedforward table at phi = ff.order theta_m (mod 2 pi)) */
mprc_real mprc_servo_speed_step(mprc_servo *s, mprc_real omega_ref_rad_s,
                                mprc_real omega_meas_rad_s);

/* Current task: writes u[0] = u_d, u[1] = u_q [V] from iq_ref [A] (id_ref = 0) and the
 * measured currents [A]. */
void mprc_servo_current_step(mprc_servo *s, mprc_real iq_ref_A, mprc_real id_A,
                             mprc_real iq_A, mprc_real u_V[2]);

/* Fault flags (MPRC_FAULT_* bits) raised since the last reset. */
uint32_t mprc_servo_fault(const mprc_servo *s);

#ifdef __cplusplus
}
#endif

#endif
