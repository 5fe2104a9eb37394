/* The gimbal servo controller: speed PI (1 kHz) over d/q current PI (20 kHz), with the
 * multiple phase-shift resonant controllers of eqs. (14) and (24) beside each PI.
 *
 * Use (the two tasks of a drive):
 *   mprc_servo_init(&s, &params);                        once; checks every parameter
 *   every speed period:   iq_ref = mprc_servo_speed_step(&s, omega_ref, omega_meas);
 *   every current period: mprc_servo_current_step(&s, iq_ref, id_meas, iq_meas, &u);
 * The rotor (high-speed motor) speed comes from its own drive: mprc_servo_set_rotor_speed.
 * Nothing reads a clock: the periods are parameters. Nothing allocates.
 *
 * Resonant frequencies follow the measured speeds at the speed-loop rate:
 *   current loop  6p|omega| and 12p|omega| (electrical 6th and 12th),
 *   speed loop    6p|omega| (60 omega for p = 10) and |Omega|.
 * Low gimbal speed (the paper's rule that below 0.1 rad/s only the rotor-speed resonator
 * adapts), with f = clamp((|omega| - fade_low) / (fade_high - fade_low), 0, 1):
 *   current resonators   input and output weighted by f (gain eps_i f^2); cleared at f = 0.
 *   6p omega speed       a handover, not a fade: its output is never weighted, only its
 *                        input (gain eps_v f), so the cancelling current is not dumped. Its
 *                        phasor turns with the signed gimbal angle (6p omega Ts per sample,
 *                        omega signed), so that below fade_low, where it no longer adapts, it
 *                        keeps giving the cancelling current of the cogging and flux-harmonic
 *                        torque as a function of the angle, through a reversal too; there it
 *                        decays with the time constant hold_decay_s. */
#ifndef MPRC_SERVO_H
#define MPRC_SERVO_H

#include <stdbool.h>
#include <stdint.h>
#include "mprc/pi.h"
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

/* Resonator indices (also the schedule indices). */
enum {
    MPRC_RES_CURRENT_6P = 0, /* current loop, 6p omega */
    MPRC_RES_CURRENT_12P = 1, /* current loop, 12p omega */
    MPRC_RES_SPEED_60 = 2,   /* speed loop, 6p omega */
    MPRC_RES_SPEED_ROTOR = 3, /* speed loop, Omega */
    MPRC_N_RES = 4
};

/* Fault flags (bits of mprc_servo.fault). */
#define MPRC_FAULT_CURRENT_INPUT 1u /* a non-finite current or iq_ref was given */
#define MPRC_FAULT_SPEED_INPUT 2u   /* a non-finite speed or speed reference was given */
#define MPRC_FAULT_ROTOR_INPUT 4u   /* a non-finite rotor speed was given */

typedef struct {
    mprc_real ts_current_s;         /* current-loop period [s] (paper: 50e-6) */
    mprc_real ts_speed_s;           /* speed-loop period [s] (paper: 1e-3) */
    mprc_real kp_current_V_per_A;   /* K_qp = K_dp [V/A] */
    mprc_real ki_current_V_per_As;  /* K_qi = K_di [V/(A s)] */
    mprc_real kp_speed_As_per_rad;  /* K_vp [A s/rad] */
    mprc_real ki_speed_A_per_rad;   /* K_vi [A/rad] */
    mprc_real v_max_V;              /* circular voltage limit |u_dq| [V]; <= 0: none */
    mprc_real iq_max_A;             /* limit on |iq_ref| [A], > 0 */
    mprc_real pole_pairs;           /* p */
    mprc_real eps_i;                /* current resonator gain [V/(A s)] */
    mprc_real eps_v;                /* speed resonator gain [A/rad] */
    mprc_real eps_rotor;            /* eps_Omega: the rotor resonator runs at eps_v eps_Omega */
    mprc_real fade_low_rad_s;       /* |omega| below which gimbal-speed resonators stop adapting
                                       (current: off; 6p omega speed: held) [rad/s], >= 0 */
    mprc_real fade_high_rad_s;      /* |omega| above which they run fully [rad/s], > fade_low */
    mprc_real hold_decay_s;         /* time constant of the held 6p omega speed phasor below
                                       fade_low [s], > 0; +inf: no decay */
    mprc_pi_form current_form;      /* discretization of the d/q current PIs (mprc/pi.h) */
    mprc_pi_form speed_form;        /* discretization of the speed PI (mprc/pi.h) */
    uint32_t enable_mask;           /* bit MPRC_RES_* set: that resonator exists */
    bool current_q;                 /* current resonators on the q axis */
    bool current_d;                 /* current resonators on the d axis */
    mprc_schedule schedule[MPRC_N_RES]; /* theta(w0) for each resonator */
} mprc_servo_params;

typedef struct {
    mprc_servo_params par;
    mprc_pi pi_d, pi_q, pi_speed;
    mprc_resonator res_d[2], res_q[2]; /* current loop: [0] 6p, [1] 12p */
    mprc_resonator res_speed[2];       /* speed loop: [0] 6p omega, [1] Omega */
    mprc_real hold_rm1;                /* exp(-ts_speed / hold_decay) - 1, from init */
    mprc_real rotor_speed_rad_s;       /* last |Omega| set */
    mprc_real iq_ref_A;                /* last iq_ref output */
    bool current_on, speed_on;         /* resonators switched on (runtime) */
    bool current_saturated;            /* last current output hit the voltage limit */
    bool speed_saturated;              /* last iq_ref hit the current limit */
    uint32_t fault;                    /* MPRC_FAULT_* bits, sticky until reset */
} mprc_servo;

/* Check p, copy it and reset. MPRC_OK or the first error found. */
mprc_status mprc_servo_init(mprc_servo *s, const mprc_servo_params *p);

/* Clear every state, the fault flags and the saturation flags; parameters stay. */
void mprc_servo_reset(mprc_servo *s);

/* Start from a steady state: the speed integrator holds iq_A, the current integrators
 * hold ud_V and uq_V and e[n-1] = 0 (so that zero error gives those outputs in every PI form:
 * backward and Tustin x[n] = x[n-1] + 0, forward u[n] = x[n-1]). MPRC_ERR_PARAM, and nothing
 * changes, when a value is not finite, |iq_A| exceeds iq_max_A or |u| exceeds v_max_V. */
mprc_status mprc_servo_preload(mprc_servo *s, mprc_real iq_A, mprc_real ud_V, mprc_real uq_V);

/* Switch the current-loop and speed-loop resonators on or off. Switching on starts from
 * a cleared state (no bump); switching off clears it. */
void mprc_servo_enable(mprc_servo *s, bool current_on, bool speed_on);

/* Rotor speed Omega [rad/s] for the rotor resonator, used from the next speed step. */
void mprc_servo_set_rotor_speed(mprc_servo *s, mprc_real rotor_speed_rad_s);

/* Speed task: returns iq_ref [A] from the reference and measured gimbal speeds [rad/s],
 * and retunes every resonator to the measured speeds. */
mprc_real mprc_servo_speed_step(mprc_servo *s, mprc_real omega_ref_rad_s,
                                mprc_real omega_meas_rad_s);

/* Current task: writes u[0] = u_d, u[1] = u_q [V] from iq_ref [A] (id_ref = 0) and the
 * measured currents [A]. */
void mprc_servo_current_step(mprc_servo *s, mprc_real iq_ref_A, mprc_real id_A,
                             mprc_real iq_A, mprc_real u_V[2]);

/* Fault flags (MPRC_FAULT_* bits) raised since the last reset. */
uint32_t mprc_servo_fault(const mprc_servo *s);

#endif
