/* The gimbal PMSM in dq with its periodic disturbances (see docs/loop-structure.md).
 * Continuous-time model, integrated in double by classic RK4 with the voltages held. */
#ifndef MPRC_PLANT_H
#define MPRC_PLANT_H

#define MPRC_COGGING_MAX 4

typedef struct {
    double pole_pairs;          /* p */
    double R_s_ohm;             /* stator resistance [ohm] */
    double L_d_H, L_q_H;        /* inductances [H] */
    double psi_f_Wb;            /* PM flux linkage [Wb] */
    double psi_d6_Wb, psi_q6_Wb;   /* 6th flux harmonics: cos(6 th_e) on d, sin(6 th_e) on q [Wb] */
    double psi_d12_Wb, psi_q12_Wb; /* 12th flux harmonics [Wb] */
    double J_kgm2;              /* gimbal inertia [kg m^2] */
    double B_Nms_per_rad;       /* viscous friction [N m s/rad] */
    double T_coulomb_Nm;        /* Coulomb friction [N m] */
    double omega_coulomb_rad_s; /* smooth sign: tanh(omega / omega_c) */
    double T_load_Nm;           /* constant load torque [N m] */
    double n_cogging;           /* Nco = lcm(2p, slots) */
    int n_cogging_harmonics;    /* entries used in cogging_T_Nm, 0..MPRC_COGGING_MAX */
    double cogging_T_Nm[MPRC_COGGING_MAX];      /* T_n of sin(n Nco theta + phase_n) [N m] */
    double cogging_phase_rad[MPRC_COGGING_MAX];
    double JrAr_kgm2;           /* J_r A_r of the gyro torque -J_r A_r Omega^2 sin(phi_r + phase) */
    double rotor_phase_rad;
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
    double T_d_Nm;              /* periodic disturbance T_d (cogging + gyro) */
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

#endif
