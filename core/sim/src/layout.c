/* The tables of mprc/layout.h. Each mirrored field and each called function is named once here with
 * its type as the header declares it; the compiler takes each field's offset, size and element count
 * (so the table always describes the build it is in: float or double, the capacities it was built
 * with) and checks each declared type against the header's by a generic selection (_Generic, C11: this
 * file alone is compiled as C11), giving type_ok. */
#include "mprc/layout.h"

#include "mprc/sim.h"
#include "mprc/trig.h"

#define MPRC_STR_(x) #x
#define MPRC_STR(x) MPRC_STR_(x) /* the macro-expanded name: a controller's link name */

#define MPRC_FIELD(st, fd) (((st *)0)->fd)
/* F(struct, field, type): a scalar or nested-struct field;  A(struct, field, type): an array of type;
 * S(struct): the struct's own row (its sizeof);  E(enum): an enum type's row */
#define F(st, fd, ty) {#st, #fd, #ty, offsetof(st, fd), sizeof(MPRC_FIELD(st, fd)), 0, \
                       _Generic(MPRC_FIELD(st, fd), ty: true, default: false)}
#define A(st, fd, ty) {#st, #fd, #ty, offsetof(st, fd), sizeof(MPRC_FIELD(st, fd)), \
                       sizeof(MPRC_FIELD(st, fd)) / sizeof(MPRC_FIELD(st, fd)[0]), \
                       _Generic(MPRC_FIELD(st, fd)[0], ty: true, default: false)}
#define S(st) {#st, NULL, "struct", 0, sizeof(st), 0, true}
#define E(en) {#en, NULL, "enum", 0, sizeof(en), 0, true}

static const mprc_field_layout layout[] = {
    E(mprc_status), E(mprc_pi_form), E(mprc_loop), E(mprc_angle), E(mprc_low_speed), E(mprc_speed_chain),
    E(mprc_excitation_kind), E(mprc_injection),

    S(mprc_plant_params),
    F(mprc_plant_params, pole_pairs, double), F(mprc_plant_params, R_s_ohm, double),
    F(mprc_plant_params, L_d_H, double), F(mprc_plant_params, L_q_H, double), F(mprc_plant_params, psi_f_Wb, double),
    F(mprc_plant_params, n_flux, int), A(mprc_plant_params, flux_order, double),
    A(mprc_plant_params, flux_d_Wb, double), A(mprc_plant_params, flux_q_Wb, double),
    F(mprc_plant_params, J_kgm2, double), F(mprc_plant_params, B_Nms_per_rad, double),
    F(mprc_plant_params, T_coulomb_Nm, double), F(mprc_plant_params, omega_coulomb_rad_s, double),
    F(mprc_plant_params, T_load_Nm, double), F(mprc_plant_params, n_cogging, double),
    F(mprc_plant_params, n_cogging_harmonics, int), A(mprc_plant_params, cogging_n, double),
    A(mprc_plant_params, cogging_T_Nm, double), A(mprc_plant_params, cogging_phase_rad, double),
    F(mprc_plant_params, n_load, int), A(mprc_plant_params, load_order, double),
    A(mprc_plant_params, load_T_Nm, double), A(mprc_plant_params, load_phase_rad, double),
    F(mprc_plant_params, n_rotor_torque, int), A(mprc_plant_params, rotor_torque_order, double),
    A(mprc_plant_params, rotor_torque_JrAr_kgm2, double), A(mprc_plant_params, rotor_torque_T_Nm, double),
    A(mprc_plant_params, rotor_torque_phase_rad, double),

    S(mprc_plant_state),
    F(mprc_plant_state, i_d_A, double), F(mprc_plant_state, i_q_A, double),
    F(mprc_plant_state, omega_rad_s, double), F(mprc_plant_state, theta_rad, double),
    F(mprc_plant_state, rotor_angle_rad, double),

    S(mprc_plant_torques),
    F(mprc_plant_torques, T_e_Nm, double), F(mprc_plant_torques, T_d_Nm, double),
    F(mprc_plant_torques, T_f_Nm, double),

    S(mprc_rotation),
    F(mprc_rotation, cm1, mprc_real), F(mprc_rotation, sn, mprc_real),

    S(mprc_resonator),
    F(mprc_resonator, rot, mprc_rotation), F(mprc_resonator, gc, mprc_real), F(mprc_resonator, gs, mprc_real),
    F(mprc_resonator, fade, mprc_real), F(mprc_resonator, x, mprc_real), F(mprc_resonator, y, mprc_real),

    S(mprc_schedule),
    F(mprc_schedule, n, int), F(mprc_schedule, interpolate, bool), A(mprc_schedule, w_rad_s, mprc_real),
    A(mprc_schedule, theta_rad, mprc_real),

    S(mprc_resonator_def),
    F(mprc_resonator_def, loop, mprc_loop), F(mprc_resonator_def, angle, mprc_angle),
    F(mprc_resonator_def, order, int), F(mprc_resonator_def, axes, uint32_t),
    F(mprc_resonator_def, low_speed, mprc_low_speed), F(mprc_resonator_def, gain, mprc_real),
    F(mprc_resonator_def, fade_low_rad_s, mprc_real), F(mprc_resonator_def, fade_high_rad_s, mprc_real),
    F(mprc_resonator_def, schedule, mprc_schedule),

    S(mprc_eso_harmonic),
    F(mprc_eso_harmonic, angle, mprc_angle), F(mprc_eso_harmonic, order, int),

    S(mprc_eso_params),
    F(mprc_eso_params, on, bool), F(mprc_eso_params, bandwidth_rad_s, mprc_real),
    F(mprc_eso_params, b0_rad_s2_per_A, mprc_real), F(mprc_eso_params, gain_As_per_rad, mprc_real),
    F(mprc_eso_params, n_harmonics, int), A(mprc_eso_params, harmonic, mprc_eso_harmonic),
    F(mprc_eso_params, harmonic_bandwidth_rad_s, mprc_real), F(mprc_eso_params, harmonic_min_rad_s, mprc_real),

    S(mprc_rc_def),
    F(mprc_rc_def, angle, mprc_angle), F(mprc_rc_def, order, int), F(mprc_rc_def, n_bins, int),
    F(mprc_rc_def, gain, mprc_real), F(mprc_rc_def, q, mprc_real), F(mprc_rc_def, lead_samples, mprc_real),

    S(mprc_ff_def),
    F(mprc_ff_def, n_bins, int), F(mprc_ff_def, order, int), A(mprc_ff_def, table_A, mprc_real),

    S(mprc_servo_params),
    F(mprc_servo_params, ts_current_s, mprc_real), F(mprc_servo_params, ts_speed_s, mprc_real),
    F(mprc_servo_params, kp_current_V_per_A, mprc_real), F(mprc_servo_params, ki_current_V_per_As, mprc_real),
    F(mprc_servo_params, kp_speed_As_per_rad, mprc_real), F(mprc_servo_params, ki_speed_A_per_rad, mprc_real),
    F(mprc_servo_params, v_max_V, mprc_real), F(mprc_servo_params, iq_max_A, mprc_real),
    F(mprc_servo_params, pole_pairs, mprc_real), F(mprc_servo_params, hold_decay_s, mprc_real),
    F(mprc_servo_params, current_form, mprc_pi_form), F(mprc_servo_params, speed_form, mprc_pi_form),
    F(mprc_servo_params, n_resonators, int), A(mprc_servo_params, resonator, mprc_resonator_def),
    F(mprc_servo_params, eso, mprc_eso_params), F(mprc_servo_params, n_rc, int),
    A(mprc_servo_params, rc, mprc_rc_def), F(mprc_servo_params, ff, mprc_ff_def),

    S(mprc_excitation_params),
    F(mprc_excitation_params, kind, mprc_excitation_kind), F(mprc_excitation_params, amplitude, mprc_real),
    F(mprc_excitation_params, f_low_rad_s, mprc_real), F(mprc_excitation_params, f_high_rad_s, mprc_real),
    F(mprc_excitation_params, duration_s, mprc_real), F(mprc_excitation_params, ts_s, mprc_real),
    F(mprc_excitation_params, points_per_decade, int), F(mprc_excitation_params, settle_periods, int),
    F(mprc_excitation_params, dwell_periods, int), F(mprc_excitation_params, prbs_order, int),
    F(mprc_excitation_params, prbs_divider, int), F(mprc_excitation_params, n_lines, int),

    S(mprc_sim_config),
    F(mprc_sim_config, plant, mprc_plant_params), F(mprc_sim_config, servo, mprc_servo_params),
    F(mprc_sim_config, ts_s, double), F(mprc_sim_config, speed_divider, int),
    F(mprc_sim_config, speed_delay_ticks, int), F(mprc_sim_config, rk4_substeps, int),
    F(mprc_sim_config, inverter_delay, int), F(mprc_sim_config, current_lsb_A, double),
    F(mprc_sim_config, current_range_A, double), F(mprc_sim_config, resolver_lsb_rad, double),
    F(mprc_sim_config, speed_chain, mprc_speed_chain), F(mprc_sim_config, observer_bw_rad_s, double),
    F(mprc_sim_config, current_compensation_on_s, double),
    F(mprc_sim_config, speed_compensation_on_s, double),
    F(mprc_sim_config, excitation, mprc_excitation_params), F(mprc_sim_config, excitation_at, mprc_injection),
    F(mprc_sim_config, excitation_start_s, double),

    /* allocated as opaque buffers by the binding: only their sizes */
    S(mprc_servo), S(mprc_sim), S(mprc_eso), S(mprc_rc), S(mprc_pi), S(mprc_excitation),
};

/* P(result, name, argument types...): a function's row */
#define P(res, fn, ...) {#fn, MPRC_STR(fn), #res, #__VA_ARGS__, \
                        _Generic(&fn, res (*)(__VA_ARGS__): true, default: false)}

static const mprc_prototype prototypes[] = {
    P(void, mprc_sincos, mprc_real, mprc_real *, mprc_real *),
    P(mprc_real, mprc_exp, mprc_real),
    P(mprc_real, mprc_expm1, mprc_real),

    P(mprc_status, mprc_pi_init, mprc_pi *, mprc_real, mprc_real, mprc_real, mprc_pi_form),
    P(void, mprc_pi_reset, mprc_pi *),
    P(mprc_real, mprc_pi_step, mprc_pi *, mprc_real),
    P(void, mprc_pi_undo, mprc_pi *),

    P(mprc_rotation, mprc_rotation_of, mprc_real),
    P(mprc_rotation, mprc_rotation_double, mprc_rotation),
    P(mprc_rotation, mprc_rotation_compose, mprc_rotation, mprc_rotation),
    P(mprc_rotation, mprc_rotation_power, mprc_rotation, int),
    P(mprc_rotation, mprc_rotation_of_series, mprc_real),
    P(mprc_status, mprc_schedule_check, const mprc_schedule *),
    P(mprc_real, mprc_schedule_eval, const mprc_schedule *, mprc_real),
    P(mprc_real, mprc_schedule_eval_near, const mprc_schedule *, mprc_real, int *),
    P(void, mprc_resonator_reset, mprc_resonator *),
    P(void, mprc_resonator_tune, mprc_resonator *, mprc_rotation, mprc_real, mprc_real, mprc_real, mprc_real),
    P(void, mprc_resonator_tune_cs, mprc_resonator *, mprc_rotation, mprc_real, mprc_real, mprc_real, mprc_real,
      mprc_real),
    P(mprc_real, mprc_resonator_step, mprc_resonator *, mprc_real, bool),

    P(mprc_status, mprc_excitation_init, mprc_excitation *, const mprc_excitation_params *),
    P(void, mprc_excitation_reset, mprc_excitation *),
    P(mprc_real, mprc_excitation_step, mprc_excitation *),

    P(mprc_status, mprc_eso_init, mprc_eso *, mprc_real, mprc_real, mprc_real),
    P(mprc_status, mprc_eso_init_harmonics, mprc_eso *, int, mprc_real, mprc_real),
    P(void, mprc_eso_reset, mprc_eso *),
    P(void, mprc_eso_tune, mprc_eso *, const mprc_real *),
    P(mprc_real, mprc_eso_step, mprc_eso *, mprc_real, mprc_real),
    P(mprc_real, mprc_eso_estimate, const mprc_eso *),

    P(mprc_status, mprc_rc_init, mprc_rc *, int, mprc_real, mprc_real, mprc_real),
    P(void, mprc_rc_reset, mprc_rc *, mprc_real *),
    P(mprc_real, mprc_rc_step, mprc_rc *, mprc_real *, mprc_real, mprc_real, bool),

    P(mprc_status, mprc_servo_init, mprc_servo *, const mprc_servo_params *),
    P(void, mprc_servo_reset, mprc_servo *),
    P(mprc_status, mprc_servo_preload, mprc_servo *, mprc_real, mprc_real, mprc_real),
    P(void, mprc_servo_enable, mprc_servo *, bool, bool),
    P(void, mprc_servo_set_rotor_speed, mprc_servo *, mprc_real),
    P(void, mprc_servo_set_angle, mprc_servo *, mprc_real),
    P(mprc_real, mprc_servo_speed_step, mprc_servo *, mprc_real, mprc_real),
    P(void, mprc_servo_current_step, mprc_servo *, mprc_real, mprc_real, mprc_real, mprc_real *),
    P(uint32_t, mprc_servo_fault, const mprc_servo *),

    P(mprc_plant_torques, mprc_plant_torques_at, const mprc_plant_params *, const mprc_plant_state *, double),
    P(void, mprc_plant_derivative, const mprc_plant_params *, const mprc_plant_state *, double, double, double,
      mprc_plant_state *),
    P(void, mprc_plant_step, const mprc_plant_params *, mprc_plant_state *, double, double, double, double, double,
      int),
    P(void, mprc_plant_step_torques, const mprc_plant_params *, mprc_plant_state *, double, double, double, double,
      double, int, mprc_plant_torques *),
    P(void, mprc_plant_run, const mprc_plant_params *, mprc_plant_state *, const double *, const double *,
      const double *, long, double, int, double *, double *, double *, double *, double *),

    P(size_t, mprc_sim_size, void),
    P(size_t, mprc_servo_size, void),
    P(size_t, mprc_real_size, void),
    P(mprc_status, mprc_sim_init, mprc_sim *, const mprc_sim_config *, const mprc_plant_state *, double, double,
      double),
    P(long, mprc_sim_run, mprc_sim *, long, const double *, const double *, double *, long, long),
    P(uint32_t, mprc_sim_fault, const mprc_sim *),
    P(long, mprc_sim_windows, mprc_sim *, long, const double *, const double *, long, double *, long, double *,
      long *),
    P(long, mprc_sim_batch, mprc_sim *, long, const mprc_sim_config *, const mprc_plant_state *, const double *,
      const long *, const double *const *, const double *const *, long, double *, double *const *,
      const double *, const long *, double *const *, int *, long *, long *, long *, uint32_t *),
};

#undef P
#undef F
#undef A
#undef S
#undef E

/* K(group, NAME): a constant under its C name;  CH(index, "name"): a recorded channel */
#define K(group, name) {#group, #name, (long)(name)}
#define CH(index, name) {"channel", name, (long)(index)}

static const mprc_constant constants[] = {
    CH(MPRC_CH_T, "t_s"), CH(MPRC_CH_OMEGA, "omega_rad_s"), CH(MPRC_CH_THETA, "theta_rad"),
    CH(MPRC_CH_ID, "i_d_A"), CH(MPRC_CH_IQ, "i_q_A"), CH(MPRC_CH_UD, "u_d_V"), CH(MPRC_CH_UQ, "u_q_V"),
    CH(MPRC_CH_IQ_REF, "i_q_ref_A"), CH(MPRC_CH_OMEGA_MEAS, "omega_meas_rad_s"),
    CH(MPRC_CH_OMEGA_REF, "omega_ref_rad_s"), CH(MPRC_CH_ROTOR_SPEED, "rotor_speed_rad_s"),
    CH(MPRC_CH_TE, "T_e_Nm"), CH(MPRC_CH_TD, "T_d_Nm"), CH(MPRC_CH_ROTOR_ANGLE, "rotor_angle_rad"),
    CH(MPRC_CH_EXCITATION, "excitation"),

    K(status, MPRC_OK), K(status, MPRC_ERR_NULL), K(status, MPRC_ERR_PERIOD), K(status, MPRC_ERR_GAIN),
    K(status, MPRC_ERR_LIMIT), K(status, MPRC_ERR_SCHEDULE), K(status, MPRC_ERR_PARAM),

    K(fault, MPRC_FAULT_CURRENT_INPUT), K(fault, MPRC_FAULT_SPEED_INPUT), K(fault, MPRC_FAULT_ROTOR_INPUT),
    K(fault, MPRC_FAULT_SPEED_STATE),

    K(pi_form, MPRC_PI_BACKWARD), K(pi_form, MPRC_PI_FORWARD), K(pi_form, MPRC_PI_TUSTIN),

    K(speed_chain, MPRC_SPEED_SAMPLE), K(speed_chain, MPRC_SPEED_POSITION_DIFFERENCE),
    K(speed_chain, MPRC_SPEED_TRACKING_OBSERVER),

    K(loop, MPRC_LOOP_CURRENT), K(loop, MPRC_LOOP_SPEED),
    K(angle, MPRC_ANGLE_ELECTRICAL), K(angle, MPRC_ANGLE_MECHANICAL), K(angle, MPRC_ANGLE_EXTERNAL),
    K(low_speed, MPRC_LOW_SPEED_NONE), K(low_speed, MPRC_LOW_SPEED_FADE), K(low_speed, MPRC_LOW_SPEED_HOLD),
    K(axis, MPRC_AXIS_D), K(axis, MPRC_AXIS_Q),

    K(capacity, MPRC_N_CH), K(capacity, MPRC_RES_MAX), K(capacity, MPRC_SCHEDULE_MAX),
    K(capacity, MPRC_COGGING_MAX), K(capacity, MPRC_FLUX_MAX), K(capacity, MPRC_LOAD_MAX),
    K(capacity, MPRC_ROTOR_TORQUE_MAX), K(capacity, MPRC_RC_MAX), K(capacity, MPRC_RC_BINS_MAX),
    K(capacity, MPRC_FF_BINS_MAX), K(capacity, MPRC_ESO_HARMONICS_MAX),

    K(limit, MPRC_RC_BINS_MIN), K(limit, MPRC_RC_GAIN_MAX), K(limit, MPRC_RC_LEAD_MAX),
    K(limit, MPRC_RC_ORDER_MAX), K(limit, MPRC_FF_BINS_MIN), K(limit, MPRC_FF_ORDER_MAX),
    K(limit, MPRC_ESO_BANDWIDTH_TS_MAX), K(limit, MPRC_ESO_ORDER_MAX), K(limit, MPRC_POLE_PAIRS_MAX),
    K(limit, MPRC_ELECTRICAL_ORDER_MAX),

    K(window, MPRC_WIN_T_START), K(window, MPRC_WIN_T_END), K(window, MPRC_WIN_ERROR_MIN),
    K(window, MPRC_WIN_ERROR_MAX), K(window, MPRC_WIN_VOLTAGE_LIMITED), K(window, MPRC_WIN_CURRENT_LIMITED),
    K(window, MPRC_WIN_INPUTS_SPAN), K(window, MPRC_WIN_STATS),
};

#undef K
#undef CH

size_t mprc_layout_count(void) { return sizeof layout / sizeof layout[0]; }

const mprc_field_layout *mprc_layout(size_t i) { return i < mprc_layout_count() ? &layout[i] : NULL; }

size_t mprc_constant_count(void) { return sizeof constants / sizeof constants[0]; }

const mprc_constant *mprc_constant_at(size_t i) { return i < mprc_constant_count() ? &constants[i] : NULL; }

size_t mprc_prototype_count(void) { return sizeof prototypes / sizeof prototypes[0]; }

const mprc_prototype *mprc_prototype_at(size_t i) { return i < mprc_prototype_count() ? &prototypes[i] : NULL; }
