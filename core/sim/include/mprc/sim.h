/* Closed-loop simulation kernel: plant, sensors, inverter and the servo controller,
 * multirate, for a whole run in C. The structure and timing are those of
 * docs/loop-structure.md. Deterministic: the same inputs give the same bits. */
#ifndef MPRC_SIM_H
#define MPRC_SIM_H

#include <stddef.h>
#include "mprc/plant.h"
#include "mprc/servo.h"
#include "mprc/excitation.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    MPRC_SPEED_SAMPLE = 0,              /* omega(t_k) itself */
    MPRC_SPEED_POSITION_DIFFERENCE = 1, /* (theta_m[k] - theta_m[k-M]) / Tv */
    MPRC_SPEED_TRACKING_OBSERVER = 2    /* type-II tracking loop on theta_m at the current rate */
} mprc_speed_chain;

/* Recorded channels, in this order in the output array (channel-major). */
enum {
    MPRC_CH_T = 0,          /* t_k [s] */
    MPRC_CH_OMEGA,          /* true gimbal speed [rad/s] */
    MPRC_CH_THETA,          /* true gimbal angle [rad] */
    MPRC_CH_ID,             /* true i_d [A] */
    MPRC_CH_IQ,             /* true i_q [A] */
    MPRC_CH_UD,             /* applied u_d over [t_k, t_k+1) [V] */
    MPRC_CH_UQ,             /* applied u_q [V] */
    MPRC_CH_IQ_REF,         /* iq_ref used at tick k [A] */
    MPRC_CH_OMEGA_MEAS,     /* last measured speed [rad/s] */
    MPRC_CH_OMEGA_REF,      /* speed reference [rad/s] */
    MPRC_CH_ROTOR_SPEED,    /* high-speed rotor speed Omega [rad/s] */
    MPRC_CH_TE,             /* electromagnetic torque [N m] */
    MPRC_CH_TD,             /* periodic disturbance torque [N m] */
    MPRC_CH_ROTOR_ANGLE,    /* high-speed rotor angle phi_r [rad] */
    MPRC_CH_EXCITATION,     /* excitation injected at tick k [rad/s, A or N m: mprc_sim_config's excitation_at] */
    MPRC_N_CH
};

/* Where the excitation (mprc/excitation.h) enters the loop. */
typedef enum {
    MPRC_INJECT_SPEED_REF = 0,   /* added to the speed reference at each speed sample [rad/s] (the
                                    generator steps at the speed-loop period, its value held between) */
    MPRC_INJECT_CURRENT_REF = 1, /* added to iq_ref, after the speed loop, each current tick [A] */
    MPRC_INJECT_TORQUE = 2       /* added to the plant's load torque each current tick, held over the
                                    tick [N m] (it opposes T_e, as T_load and T_d do) */
} mprc_injection;

typedef struct {
    mprc_plant_params plant;
    mprc_servo_params servo;
    double ts_s;                 /* current-loop period Ti [s] */
    int speed_divider;           /* M: current ticks per speed sample, >= 1 */
    int speed_delay_ticks;       /* iq_ref is used from tick k + this, 0..M */
    int rk4_substeps;            /* >= 1 */
    int inverter_delay;          /* PWM periods of voltage delay, 0..2 */
    double current_lsb_A;        /* ADC step [A]; <= 0: no quantization */
    double current_range_A;      /* ADC full scale +-[A] */
    double resolver_lsb_rad;     /* resolver step [rad]; <= 0: no quantization */
    mprc_speed_chain speed_chain; /* how the speed is measured */
    double observer_bw_rad_s;    /* tracking observer bandwidth [rad/s] */
    double current_compensation_on_s; /* time the current loop's compensation (its resonators) switches
                                         on [s] (INFINITY: never; before it: PI alone) */
    double speed_compensation_on_s;   /* time the speed loop's compensation (its resonators, repetitive
                                         controllers, feedforward and the ESO's compensation) switches
                                         on [s] (INFINITY: never; mprc_servo_enable) */
    mprc_excitation_params excitation; /* MPRC_EXCITE_OFF (all zero): none; its ts_s that of the loop it
                                          enters (the speed period at MPRC_INJECT_SPEED_REF, else ts_s) */
    mprc_injection excitation_at;     /* where it is added (with excitation_start_s: not read when it is off) */
    double excitation_start_s;        /* its sample 0 is the first tick (speed sample) at or after this [s] */
} mprc_sim_config;

typedef struct {
    mprc_sim_config cfg;
    mprc_servo servo;
    mprc_plant_state x;
    long tick;                   /* next tick to run */
    double u_cmd[3][2];          /* voltage commands of ticks k, k-1, k-2 [V] */
    double iq_ref_A;             /* iq_ref in use */
    double iq_ref_pending_A;     /* iq_ref waiting for its delay */
    int pending_ticks;           /* ticks until iq_ref_pending is used; 0: none */
    double theta_m_prev_rad;     /* resolver angle one speed period ago */
    double theta_hat_rad, omega_hat_rad_s; /* tracking observer */
    double omega_meas_rad_s;     /* last speed measurement */
    long voltage_limited_ticks;  /* current-loop ticks whose voltage command the limit V_dc/sqrt(3) cut */
    long current_limited_samples; /* speed samples whose iq_ref the limit iq_max cut */
    mprc_excitation excitation;  /* the generator of cfg.excitation */
    double excitation_value;     /* its value in use (held between speed samples at the speed reference) */
    double load_torque_Nm;       /* cfg.plant.T_load_Nm, to which a torque excitation is added */
} mprc_sim;

/* Sizes of the structs, so that bindings can allocate and check their mirrors. */
size_t mprc_sim_size(void);
size_t mprc_servo_size(void);
size_t mprc_real_size(void);

/* Set up a run from the plant state x0 with the controller preloaded to iq0_A, ud0_V, uq0_V
 * (the voltage delay line holds ud0, uq0). Returns the servo's init status, then the excitation's
 * (mprc_excitation_init; MPRC_ERR_PARAM for an unknown excitation_at). */
mprc_status mprc_sim_init(mprc_sim *sim, const mprc_sim_config *cfg, const mprc_plant_state *x0,
                          double iq0_A, double ud0_V, double uq0_V);

/* Run n ticks from sim->tick. omega_ref[i] is the speed reference at tick sim->tick + i,
 * rotor_speed[i] the rotor speed at that tick's start (n + 1 entries).
 * The ticks k (global) with k % record_every == 0 are recorded, the r-th of this call at
 * out[ch * stride + r] (so a run in chunks fills one buffer per chunk; from tick 0 in one call,
 * r = k / record_every). Returns the ticks run: fewer than n when the plant state stopped
 * being finite. */
long mprc_sim_run(mprc_sim *sim, long n, const double *omega_ref_rad_s,
                  const double *rotor_speed_rad_s, double *out, long stride, long record_every);

/* The controller's fault flags (MPRC_FAULT_* bits) after a run. */
uint32_t mprc_sim_fault(const mprc_sim *sim);

/* The statistics of each window of a batch run (mprc_sim_batch), in this order: what the
 * verdict reads (mprc.sim.verdict.Windows). */
enum {
    MPRC_WIN_T_START = 0,        /* first tick's time [s] */
    MPRC_WIN_T_END,              /* last tick's time [s] */
    MPRC_WIN_ERROR_MIN,          /* least finite omega - omega_ref [rad/s] (NAN: none finite) */
    MPRC_WIN_ERROR_MAX,          /* largest finite omega - omega_ref [rad/s] */
    MPRC_WIN_VOLTAGE_LIMITED,    /* share of the window's ticks whose voltage the limit cut */
    MPRC_WIN_CURRENT_LIMITED,    /* share of its speed samples, ceil(ticks / M) (at least 1), at iq_max */
    MPRC_WIN_INPUTS_SPAN,        /* (max - min) of omega_ref plus (max - min) of Omega [rad/s] */
    MPRC_WIN_STATS
};

/* n ticks as mprc_sim_run from sim->tick, in windows of window_ticks ticks: every tick recorded at
 * out[ch * stride + i] (stride >= n), and each window's MPRC_WIN_STATS statistics at
 * windows[w * MPRC_WIN_STATS + ...] (room for ceil(n / window_ticks) windows). A window starts
 * where the previous one ended, so a run in calls of whole windows has the windows of a run in
 * one call. Returns the ticks run (fewer than n when the plant state stopped being finite); the
 * windows written, the last one short if so, into *windows_run. */
long mprc_sim_windows(mprc_sim *sim, long n, const double *omega_ref_rad_s, const double *rotor_speed_rad_s,
                      long window_ticks, double *out, long stride, double *windows, long *windows_run);

/* Many whole runs in one call, one after the other on one sim (a sweep's chunk): run r is
 * mprc_sim_init(sim, &cfg[r], &x0[r], preload[3r], preload[3r+1], preload[3r+2]) and then
 * n_ticks[r] ticks of omega_ref_rad_s[r] (n_ticks[r] entries) and rotor_speed_rad_s[r]
 * (n_ticks[r] + 1), as mprc_sim_windows in windows of window_ticks ticks. Of each window it
 * writes the MPRC_WIN_STATS statistics at windows[r][w * MPRC_WIN_STATS + ...] (room for
 * ceil(n_ticks[r] / window_ticks) windows), and of every tick from time record_from_s[r] on
 * t, omega, omega_ref at record[r][ch * record_capacity[r] + j], ch 0, 1, 2 (at most
 * record_capacity[r] ticks). block: the caller's workspace of MPRC_N_CH * window_ticks doubles.
 * Per run out: status[r] (the init status; the run is skipped when it is not MPRC_OK),
 * ticks_run[r] (fewer than n_ticks[r] when the plant state stopped being finite),
 * windows_run[r], recorded[r] and fault[r]. Returns the runs done: n_runs. */
long mprc_sim_batch(mprc_sim *sim, long n_runs, const mprc_sim_config *cfg, const mprc_plant_state *x0,
                    const double *preload, const long *n_ticks, const double *const *omega_ref_rad_s,
                    const double *const *rotor_speed_rad_s, long window_ticks, double *block,
                    double *const *windows, const double *record_from_s, const long *record_capacity,
                    double *const *record, int *status, long *ticks_run, long *windows_run, long *recorded,
                    uint32_t *fault);

#ifdef __cplusplus
}
#endif

#endif
