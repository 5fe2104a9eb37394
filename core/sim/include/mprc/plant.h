/* The gimbal PMSM in dq with its periodic disturbances (see docs/loop-structure.md).
 * Continuous-time model, integrated in double by classic RK4 with the voltages held. */
#ifndef MPRC_PLANT_H
#define MPRC_PLANT_H

#ifdef __cplusplus
extern "C" {
#endif

/* Row capacities of the disturbance lists (a build may set its own; mprc.sim.binding reads them from
 * the library's constant table). */
#ifndef MPRC_COGGING_MAX
#define MPRC_COGGING_MAX 8      /* cogging harmonics */
#endif
#ifndef MPRC_FLUX_MAX
#define MPRC_FLUX_MAX 8         /* flux-linkage harmonics */
#endif
#ifndef MPRC_LOAD_MAX
#define MPRC_LOAD_MAX 4         /* load-torque harmonics of the mechanical angle */
#endif
#ifndef MPRC_ROTOR_TORQUE_MAX
#define MPRC_ROTOR_TORQUE_MAX 4 /* periodic torques at orders of the high-speed rotor angle */
#endif

typedef struct {
    double pole_pairs;          /* p */
    double R_s_ohm;             /* stator resistance [ohm] */
    double L_d_H, L_q_H;        /* inductances [H] */
    double psi_f_Wb;            /* PM flux linkage [Wb] */
    /* flux-linkage harmonics, row i of n_flux at electrical order k_i:
     * psi_pd = psi_f + sum psi_d,i cos(k_i th_e), psi_pq = sum psi_q,i sin(k_i th_e) */
    int n_flux;                             /* rows used, 0..MPRC_FLUX_MAX */
    double flux_order[MPRC_FLUX_MAX];       /* k_i, electrical order (a positive integer) */
    double flux_d_Wb[MPRC_FLUX_MAX];        /* psi_d,i [Wb] */
    double flux_q_Wb[MPRC_FLUX_MAX];        /* psi_q,i [Wb] */
    double J_kgm2;              /* gimbal inertia [kg m^2] */
    double B_Nms_per_rad;       /* viscous friction [N m s/rad] */
    double T_coulomb_Nm;        /* Coulomb friction [N m] */
    double omega_coulomb_rad_s; /* smooth sign: tanh(omega / omega_c) */
    double T_load_Nm;           /* constant load torque [N m] */
    double n_cogging;           /* Nco, cogging periods per mechanical turn (lcm(2p, slots) by default) */
    int n_cogging_harmonics;    /* rows used in the cogging arrays, 0..MPRC_COGGING_MAX */
    double cogging_n[MPRC_COGGING_MAX];         /* n_i of T_i sin(n_i Nco theta + phase_i) (a positive integer) */
    double cogging_T_Nm[MPRC_COGGING_MAX];      /* T_i [N m] */
    double cogging_phase_rad[MPRC_COGGING_MAX]; /* phase_i [rad] */
    /* load-torque harmonics of the mechanical angle: T_i sin(m_i theta + phase_i) */
    int n_load;                             /* rows used, 0..MPRC_LOAD_MAX */
    double load_order[MPRC_LOAD_MAX];       /* m_i (a positive integer) */
    double load_T_Nm[MPRC_LOAD_MAX];        /* T_i [N m] */
    double load_phase_rad[MPRC_LOAD_MAX];   /* phase_i [rad] */
    /* periodic torques at orders of the rotor angle phi_r:
     * -(J_r A_r,i Omega^2 + T_i) sin(m_i phi_r + phase_i); row 0 of the default configuration
     * is the paper's eq. (4), the gyro torque of the rotor's unbalance (m = 1, T = 0) */
    int n_rotor_torque;                             /* rows used, 0..MPRC_ROTOR_TORQUE_MAX */
    double rotor_torque_order[MPRC_ROTOR_TORQUE_MAX]; /* m_i (a positive integer) */
    double rotor_torque_JrAr_kgm2[MPRC_ROTOR_TORQUE_MAX]; /* J_r A_r,i: amplitude J_r A_r Omega^2 [kg m^2] */
    double rotor_torque_T_Nm[MPRC_ROTOR_TORQUE_MAX];  /* T_i: a plain amplitude [N m] */
    double rotor_torque_phase_rad[MPRC_ROTOR_TORQUE_MAX]; /* phase_i [rad] */
} mprc_plant_params;

typedef struct {
    double i_d_A, i_q_A;        /* stator currents [A] */
    double omega_rad_s;         /* gimbal speed [rad/s] */
    double theta_rad;           /* gimbal (mechanical) angle [rad], not wrapped */
    double rotor_angle_rad;     /* high-speed rotor angle phi_r [rad], not wrapped */
} mprc_plant_state;

/* Torques at a state [N m]. */
typedef struct {
    double T_e_Nm;              /* electromagnetic */
    double T_d_Nm;              /* periodic disturbance T_d (cogging, load harmonics, rotor torques) */
    double T_f_Nm;              /* friction */
} mprc_plant_torques;

mprc_plant_torques mprc_plant_torques_at(const mprc_plant_params *p, const mprc_plant_state *x,
                                         double rotor_speed_rad_s);

/* Time derivative of the state for voltages u_d, u_q [V] and rotor speed Omega [rad/s]. */
void mprc_plant_derivative(const mprc_plant_params *p, const mprc_plant_state *x, double u_d_V,
                           double u_q_V, double rotor_speed_rad_s, mprc_plant_state *dx);

/* Advance x by dt [s] in n RK4 steps with u held and Omega linear from Omega0 to Omega1. */
void mprc_plant_step(const mprc_plant_params *p, mprc_plant_state *x, double u_d_V, double u_q_V,
                     double rotor_speed0_rad_s, double rotor_speed1_rad_s, double dt_s, int n);

/* As mprc_plant_step, and writes the torques at the start state (x before the step, Omega0)
 * to *t0 when not NULL, taken from the first RK4 stage: no extra evaluation. */
void mprc_plant_step_torques(const mprc_plant_params *p, mprc_plant_state *x, double u_d_V,
                             double u_q_V, double rotor_speed0_rad_s, double rotor_speed1_rad_s,
                             double dt_s, int n, mprc_plant_torques *t0);

/* Run n periods of dt [s]: u_d[k], u_q[k] held over period k, Omega[k] at its start
 * (Omega has n + 1 entries). Writes the state at the end of each period into the five
 * arrays of length n (any may be NULL). For hardware-in-the-loop style use. */
void mprc_plant_run(const mprc_plant_params *p, mprc_plant_state *x, const double *u_d_V,
                    const double *u_q_V, const double *rotor_speed_rad_s, long n, double dt_s,
                    int substeps, double *i_d_A, double *i_q_A, double *omega_rad_s,
                    double *theta_rad, double *rotor_angle_rad);

#ifdef __cplusplus
}
#endif

#endif
