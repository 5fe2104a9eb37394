"""Every field of the configuration, declared once (`SCHEMA`): unit, default (the ``paper`` preset),
valid range and meaning. Names are ``section.symbol_unit`` and every value is SI.

The ``paper`` preset holds Tables 1 and 2 of Cui et al., Energies 2018, 11, 32. Values the
paper does not give are marked *assumed*; the disturbance amplitudes are *calibrated*: they
are the torques that make the paper's PI-only simulation ripple come out of this model
(see ``mprc.studies.reproduction.disturbance_calibration`` for the procedure, which inverts the predicted PI amplitudes).
The field descriptions say what a value means for any motor; the defaults' origins are these:

- ``cogging``: one row, n = 1, 1.13 N m: the 60 omega torque that gives the paper's PI-only
  p-p 0.014 rad/s at omega = 1 rad/s;
- ``flux``: the 6th and 12th electrical orders of a surface PMSM, assumed 1% and 0.5% of psi_f;
- ``rotor.JrAr_kgm2``: 1.5e-7 kg m^2, estimated from the paper's PI-only ripple with the
  continuous loop model; in the discrete loop it gives PI-only p-p 0.0089 rad/s at 6000 rpm and
  0.026 at 10000 rpm against the paper's 0.010 and 0.018, which no single value fits
  (`mprc reproduce` calibrates it per rotor speed).
"""

from __future__ import annotations

from mprc.config._field import (
    Field,
    choice_field,
    integer_field,
    name_field,
    number_field,
    numbers_field,
    optional_number_field,
    switch_field,
    table_field,
)
from mprc.config.bank import ANGLES, AXES, LOOPS, LOW_SPEED, PAPER_BANK, RES_MAX
from mprc.config.capacities import (
    COGGING_MAX,
    ESO_HARMONICS_MAX,
    ESO_ORDER_MAX,
    FF_BINS_MAX,
    FF_BINS_MIN,
    FF_ORDER_MAX,
    FLUX_MAX,
    LOAD_MAX,
    PI_FORMS,
    RC_BINS_MAX,
    RC_BINS_MIN,
    RC_GAIN_MAX,
    RC_LEAD_MAX,
    RC_ORDER_MAX,
    ROTOR_TORQUE_MAX,
    SPEED_CHAINS,
)

_PI_FORM_DOC = (
    "C(s) = Kp + Ki/s at its loop's period Ts, integrator x: backward "
    "(backward Euler, integrator updated, then output: x[n] = x[n-1] + Ki Ts e[n], "
    "u[n] = Kp e[n] + x[n]), forward (forward Euler, output, then update: u[n] = Kp e[n] + "
    "x[n-1], x[n] = x[n-1] + Ki Ts e[n]) or tustin (x[n] = x[n-1] + Ki Ts (e[n] + e[n-1])/2, "
    "u[n] = Kp e[n] + x[n]). The paper does not say which its DSP used, and the verdict on "
    "its eps_Omega = 0.6 depends on it (mprc reproduce tabulates the largest stable "
    "eps_Omega per form)"
)

SCHEMA: tuple[Field, ...] = (
    # --- Table 1: the gimbal PMSM --------------------------------------------------------
    integer_field("motor.pole_pairs", 10, "p, pole pairs (Table 1)", 1, 100),
    integer_field(
        "motor.slots", 60, "stator slots (Table 1); Nco = lcm(2p, slots) sets the cogging order", 1, 1000
    ),
    number_field("motor.R_s_ohm", 7.4, "R_s, stator resistance [ohm] (Table 1)", 0, 1e3, lo_open=True),
    number_field("motor.L_d_H", 6e-3, "L_d, d-axis inductance [H] (Table 1)", 0, 10, lo_open=True),
    number_field("motor.L_q_H", 6e-3, "L_q, q-axis inductance [H] (Table 1)", 0, 10, lo_open=True),
    number_field(
        "motor.K_T_Nm_per_A",
        1.1,
        "K_T = 1.5 p psi_f, torque constant [N m/A] (Table 1)",
        0,
        1e3,
        lo_open=True,
    ),
    # --- gimbal mechanics and friction ----------------------------------------------------
    number_field("gimbal.J_kgm2", 0.024, "J, gimbal inertia [kg m^2] (Table 1)", 0, 1e4, lo_open=True),
    number_field(
        "gimbal.B_Nms_per_rad", 1e-3, "B, viscous friction [N m s/rad] (assumed; not in the paper)", 0, 1e3
    ),
    number_field("gimbal.T_coulomb_Nm", 0.02, "Coulomb friction torque [N m] (assumed)", 0, 1e3),
    number_field(
        "gimbal.omega_coulomb_rad_s",
        1e-3,
        "speed scale of the smooth sign tanh(omega/omega_c) of Coulomb friction [rad/s] (assumed)",
        0,
        10,
        lo_open=True,
    ),
    number_field("gimbal.T_load_Nm", 0.0, "T_L, constant load torque [N m]", -1e3, 1e3),
    # --- periodic disturbances -------------------------------------------------------------
    # (tables: a list of rows, a TOML [[name]] array; the row capacities are the C plant's)
    table_field(
        "cogging",
        [{"n": 1, "T_Nm": 1.13, "phase_rad": 0.0}],
        "cogging torque harmonics: each row a torque T sin(n Nco theta + phase) of the mechanical angle "
        "theta, at n Nco omega, Nco = disturbance.cogging_order (0: lcm(2 motor.pole_pairs, motor.slots))",
        (
            integer_field(
                "n", None, "harmonic number: the torque is at n Nco times the mechanical angle", 1, 1000
            ),
            number_field("T_Nm", None, "amplitude T [N m]", 0, 1e3),
            number_field("phase_rad", 0.0, "phase [rad]", -10, 10),
        ),
        "n",
        COGGING_MAX,
    ),
    table_field(
        "flux",
        [
            {"order": 6, "psi_d_Wb": 7.3e-4, "psi_q_Wb": 7.3e-4},
            {"order": 12, "psi_d_Wb": 3.7e-4, "psi_q_Wb": 3.7e-4},
        ],
        "PM flux-linkage harmonics at an electrical order k: psi_d cos(k theta_e) on d, psi_q sin(k theta_e) "
        "on q, in back-EMF and torque alike, each row at k p omega (a surface PMSM's are at k = 6, 12, ...; "
        "an unbalanced machine's at 2, 4)",
        (
            integer_field("order", None, "electrical order k (of theta_e = p theta)", 1, 1000),
            number_field("psi_d_Wb", 0.0, "d-axis amplitude, cos(k theta_e) [Wb]", -1, 1),
            number_field("psi_q_Wb", 0.0, "q-axis amplitude, sin(k theta_e) [Wb]", -1, 1),
        ),
        "order",
        FLUX_MAX,
    ),
    table_field(
        "load",
        [],
        "load-torque harmonics T sin(m theta + phase) of the mechanical angle theta (eccentricity: m = 1; "
        "gimbal imbalance: m = 1, 2), in T_d with the cogging",
        (
            integer_field("order", None, "mechanical order m", 1, 10000),
            number_field("T_Nm", None, "amplitude T [N m]", -1e3, 1e3),
            number_field("phase_rad", 0.0, "phase [rad]", -10, 10),
        ),
        "order",
        LOAD_MAX,
    ),
    table_field(
        "rotor_torque",
        [],
        "further periodic torques -(J_r A_r Omega^2 + T) sin(m phi_r + phase) at orders m of the high-speed "
        "rotor angle phi_r (e.g. m = 2), beside the unbalance rotor.JrAr_kgm2 at m = 1; amplitude as "
        "J_r A_r Omega^2 (JrAr_kgm2), as a plain torque (T_Nm), or both added",
        (
            integer_field("order", None, "order m of the rotor angle", 1, 1000),
            number_field("JrAr_kgm2", 0.0, "J_r A_r of an amplitude J_r A_r Omega^2 [kg m^2]", -1, 1),
            number_field("T_Nm", 0.0, "plain amplitude T [N m]", -1e3, 1e3),
            number_field("phase_rad", 0.0, "phase [rad]", -10, 10),
        ),
        "order",
        ROTOR_TORQUE_MAX - 1,
    ),
    number_field(
        "rotor.JrAr_kgm2",
        1.5e-7,
        "J_r A_r, high-speed rotor inertia times unbalance coefficient of eq. (4): the gyro torque "
        "-J_r A_r Omega^2 sin(Omega t + rotor.phase_rad) at the rotor speed Omega [kg m^2]",
        0,
        1,
    ),
    number_field(
        "rotor.J_r_kgm2",
        0.045,
        "J_r, high-speed rotor inertia about its spin axis [kg m^2] (assumed: not in the paper; "
        "H = J_r Omega is 47 N m s at 10000 rpm), for the CMG output torque M = H x omega",
        0,
        1e3,
        lo_open=True,
    ),
    number_field(
        "rotor.phase_rad",
        0.0,
        "phi, phase of the gyro torque -J_r Omega^2 A_r sin(Omega t + phi) [rad]",
        -10,
        10,
    ),
    integer_field(
        "disturbance.cogging_order",
        0,
        "Nco, cogging periods per mechanical turn; 0: derived, lcm(2 motor.pole_pairs, motor.slots)",
        0,
        100000,
    ),
    switch_field("disturbance.cogging", True, "cogging torque on"),
    switch_field("disturbance.flux", True, "flux harmonics on"),
    switch_field(
        "disturbance.gyro",
        True,
        "gyro torque from the high-speed rotor's unbalance on, and the [[rotor_torque]] rows",
    ),
    switch_field("disturbance.load", True, "load-torque harmonics ([[load]] rows) on"),
    switch_field("disturbance.friction", True, "viscous and Coulomb friction on"),
    # --- inverter ----------------------------------------------------------------------------
    number_field(
        "inverter.V_dc_V",
        28.0,
        "DC bus voltage [V] (assumed: a common spacecraft bus); |u_dq| <= V_dc/sqrt(3)",
        0,
        1e4,
        lo_open=True,
    ),
    switch_field("inverter.limit", True, "apply the circular DC-bus voltage limit"),
    integer_field(
        "inverter.delay_periods",
        1,
        "PWM periods between computing a voltage and applying it (the paper's Gp)",
        0,
        2,
    ),
    # --- sensors -------------------------------------------------------------------------------
    switch_field("sensors.current_quantization", False, "quantize the phase currents with the ADC"),
    integer_field("sensors.current_adc_bits", 16, "current ADC resolution [bit] (paper: 16)", 4, 32),
    number_field(
        "sensors.current_range_A", 10.0, "current ADC full scale, +-range [A] (assumed)", 0, 1e4, lo_open=True
    ),
    switch_field("sensors.resolver_quantization", False, "quantize the rotor angle with the resolver"),
    integer_field(
        "sensors.resolver_bits", 20, "resolver resolution per mechanical turn [bit] (paper: 20)", 4, 32
    ),
    choice_field(
        "sensors.speed_chain",
        "sample",
        "speed measurement: sample (true speed at the speed-loop instant), position_difference "
        "(resolver angle difference over one speed period), tracking_observer (type-II tracking loop "
        "on the resolver angle at the current-loop rate, as a resolver-to-digital converter)",
        SPEED_CHAINS,
    ),
    number_field(
        "sensors.observer_bandwidth_rad_s",
        10000.0,
        "tracking observer bandwidth [rad/s] (both poles at -bandwidth; below about 5000 its lag "
        "takes the paper's speed loop close to instability at 1 kHz)",
        0,
        1e6,
        lo_open=True,
    ),
    # --- sampling ------------------------------------------------------------------------------
    number_field(
        "sampling.f_current_Hz",
        20000.0,
        "current loop and PWM rate [Hz] (paper: 20 kHz, Tpwm = 50 us)",
        100,
        1e6,
    ),
    number_field(
        "sampling.f_speed_Hz", 1000.0, "speed loop rate [Hz] (paper: 1 kHz); must divide f_current", 1, 1e6
    ),
    integer_field(
        "sampling.speed_delay_ticks",
        0,
        "current-loop ticks between a speed sample and the use of its iq_ref (0: at once; "
        "f_current/f_speed: one speed period)",
        0,
        10000,
    ),
    integer_field("sampling.rk4_substeps", 1, "RK4 steps of the plant per current-loop period", 1, 1000),
    # --- Table 2: PI cascade -----------------------------------------------------------------
    number_field(
        "current.K_p_V_per_A", 38.0, "K_qp = K_dp, current PI proportional gain [V/A] (Table 2)", 0, 1e6
    ),
    number_field(
        "current.K_i_V_per_As", 42000.0, "K_qi = K_di, current PI integral gain [V/(A s)] (Table 2)", 0, 1e9
    ),
    choice_field(
        "current.form", "backward", "discretization of the d and q current PIs " + _PI_FORM_DOC, PI_FORMS
    ),
    number_field(
        "speed.K_p_As_per_rad", 13.0, "K_vp, speed PI proportional gain [A s/rad] (Table 2)", 0, 1e6
    ),
    number_field("speed.K_i_A_per_rad", 8900.0, "K_vi, speed PI integral gain [A/rad] (Table 2)", 0, 1e9),
    choice_field("speed.form", "backward", "discretization of the speed PI " + _PI_FORM_DOC, PI_FORMS),
    number_field("speed.i_q_max_A", 3.0, "current limit on iq_ref [A] (assumed)", 0, 1e4, lo_open=True),
    # --- Table 2 and eqs. (14), (24): multiple phase-shift resonant controllers ---------------
    table_field(
        "resonator",
        PAPER_BANK,
        "the resonator bank: each row a phase-shift resonant controller of one loop at an order of one "
        "angle, at w0 = order p |omega| (electrical), order |omega| (mechanical) or order |Omega| "
        "(external: the high-speed rotor), named <loop>_<elec|mech|ext>_<order> (default: the paper's "
        "current_elec_6, current_elec_12, speed_mech_60, speed_ext_1)",
        (
            choice_field("loop", None, "the loop it acts in", LOOPS),
            choice_field("angle", None, "the angle whose harmonic it follows", ANGLES),
            integer_field("order", None, "harmonic of that angle", 1, 100000),
            optional_number_field(
                "gain",
                "eps [V/(A s)] in the current loop, [A/rad] in the speed loop; left out: "
                "mprc.eps_i or mprc.eps_v, times mprc.eps_Omega on the external angle",
                0,
                1e9,
            ),
            name_field(
                "schedule",
                "paper",
                "its phase schedule theta(w0): paper (eqs. 34-36 scaled to its "
                "frequency), auto (designed by mprc design's synthesis) or a [schedules.<name>] table "
                "of the --schedule file",
                ("paper", "auto"),
            ),
            choice_field("axes", "dq", "current loop only: the axes it acts on", tuple(AXES)),
            choice_field(
                "low_speed",
                "auto",
                "below its fade band: none (runs at every speed), fade (input and output weighted, "
                "cleared below), hold (input weighted, phasor held in the angle); auto: fade in the "
                "current loop, hold in the speed loop, none on the external angle",
                ("auto",) + LOW_SPEED,
            ),
            optional_number_field(
                "fade_low_rad_s", "fade band's lower |omega| [rad/s]; left out: mprc.fade_low_rad_s", 0, 100
            ),
            optional_number_field(
                "fade_high_rad_s", "fade band's upper |omega| [rad/s]; left out: mprc.fade_high_rad_s", 0, 100
            ),
        ),
        ("loop", "angle", "order"),
        RES_MAX,
    ),
    number_field(
        "mprc.eps_i",
        10000.0,
        "eps_i, gain of the current resonators that give none [V/(A s)] (Table 2)",
        0,
        1e9,
    ),
    number_field(
        "mprc.eps_v", 8000.0, "eps_v, gain of the speed resonators that give none [A/rad] (Table 2)", 0, 1e9
    ),
    number_field(
        "mprc.eps_Omega",
        0.6,
        "eps_Omega, relative gain of the external-angle speed resonators that give none: they run at "
        "eps_v eps_Omega, as the rotor-speed resonator of eq. (24) [-] (Table 2)",
        0,
        1e3,
    ),
    number_field(
        "mprc.fade_low_rad_s",
        0.08,
        "below this |omega| the gimbal-angle resonators stop adapting (the paper's 0.1 rad/s rule, "
        "with a band up to mprc.fade_high_rad_s instead of a hard switch): a fading one (the current "
        "loop's) fades out, input and output weighted by the fade, and is cleared; a holding one "
        "(the speed loop's) hands over instead, only its input fades, and below this speed its phasor "
        "is held, turning with the signed gimbal angle and decaying with mprc.hold_decay_s; the "
        "default of the rows that give no band [rad/s]",
        0,
        100,
    ),
    number_field(
        "mprc.fade_high_rad_s",
        0.1,
        "above this |omega| the gimbal-angle resonators run fully; the default "
        "of the rows that give no band [rad/s]",
        0,
        100,
    ),
    number_field(
        "mprc.hold_decay_s",
        5.0,
        "time constant tau of a held speed phasor below its fade band: the cancelling current it keeps "
        "giving (as a function of the gimbal angle) decays as exp(-t/tau), so that a phasor held for "
        "long is forgotten [s]",
        0,
        1e9,
        lo_open=True,
    ),
    number_field(
        "mprc.marginal_time_constant_s",
        60.0,
        "largest time constant -T_speed/ln(rho) of the complete loop's slowest mode over the envelope for a "
        "stable verdict: a design whose every point is stable but whose slowest mode decays more slowly is "
        "marginal (mprc design, export-c, export-fmu and simulate's checks say so) [s]",
        0,
        1e9,
        lo_open=True,
    ),
    # --- the alternatives to MPRC: used by --controller eso / rc, mprc compare ---------------------
    number_field(
        "eso.bandwidth_rad_s",
        2500.0,
        "w_o, bandwidth of the extended state observer of the lumped disturbance (both poles of its "
        "estimation error at exp(-w_o T_speed)); b0 = motor.K_T_Nm_per_A / gimbal.J_kgm2 [rad/s]",
        0,
        1e4,
        lo_open=True,
    ),
    number_field(
        "eso.controller_bandwidth_rad_s",
        500.0,
        "w_c, the ESO loop's controller bandwidth (ADRC's bandwidth parameterization, Gao 2003): once "
        "switched on (bumpless, at the switch-on time) the speed PI gives way to the proportional gain "
        "w_c / b0, no integral (the observer's estimate takes its place); 0: the ESO beside the speed PI "
        "as configured [rad/s]",
        0,
        1e4,
    ),
    choice_field(
        "eso.harmonics",
        "none",
        "resonant terms of the observer's disturbance model, harmonic oscillators at known frequencies "
        "that follow the measured speeds (an internal-model ESO): none, bank (the frequencies of the "
        "resonator bank's speed-loop rows: 60 omega and Omega in the paper's) or orders "
        "(eso.mechanical_orders and eso.external_orders)",
        ("none", "bank", "orders"),
    ),
    numbers_field(
        "eso.mechanical_orders",
        [],
        "with eso.harmonics = orders: the observer's harmonics at order |omega|, integers [-]",
        1,
        ESO_ORDER_MAX,
        ESO_HARMONICS_MAX,
    ),
    numbers_field(
        "eso.external_orders",
        [],
        "with eso.harmonics = orders: the observer's harmonics at order |Omega|, integers [-]",
        1,
        ESO_ORDER_MAX,
        ESO_HARMONICS_MAX,
    ),
    number_field(
        "eso.harmonic_bandwidth_rad_s",
        0.0,
        "w_h, the poles of each harmonic's estimation error at exp(-w_h T_speed) (those of z1, z2 at "
        "exp(-w_o T_speed)); 0: w_o / 25 [rad/s]",
        0,
        1e4,
    ),
    number_field(
        "eso.harmonic_min_rad_s",
        20.0,
        "w_min: a harmonic acts while its frequency is at least this far from 0, from the speed loop's "
        "Nyquist frequency and from the harmonics before it (it hands its estimate to the constant part "
        "below) [rad/s]",
        0,
        1e4,
        lo_open=True,
    ),
    choice_field(
        "rc.angle",
        "both",
        "the repetitive controller's tables: one period of the mechanical angle's order rc.order "
        "(mechanical), one turn of the rotor angle (external), or both",
        ("mechanical", "external", "both"),
    ),
    integer_field(
        "rc.order",
        0,
        "periods per mechanical turn of the mechanical-angle table (0: the cogging order Nco)",
        0,
        RC_ORDER_MAX,
    ),
    integer_field(
        "rc.bins",
        64,
        f"N, bins of the mechanical-angle table (a power of two, {RC_BINS_MIN} to {RC_BINS_MAX}): at most the "
        "speed samples per period at the fastest speed, or bins are skipped",
        RC_BINS_MIN,
        RC_BINS_MAX,
    ),
    integer_field(
        "rc.rotor_bins",
        8,
        f"N, bins of the rotor-angle table (a power of two, {RC_BINS_MIN} to {RC_BINS_MAX})",
        RC_BINS_MIN,
        RC_BINS_MAX,
    ),
    number_field(
        "rc.gain", 0.3, "k_r, learning gain per period of the repetitive controller [-]", 0, RC_GAIN_MAX
    ),
    number_field(
        "rc.q",
        0.999,
        "q, forgetting factor per period (a zero-phase Q filter of gain q) [-]",
        0,
        1,
        lo_open=True,
    ),
    number_field(
        "rc.lead_samples",
        1.0,
        "m, phase lead of the mechanical-angle table's learning [speed samples]",
        -RC_LEAD_MAX,
        RC_LEAD_MAX,
    ),
    integer_field(
        "ff.order",
        0,
        "periods per mechanical turn of the feedforward table (0: the cogging order Nco)",
        0,
        FF_ORDER_MAX,
    ),
    numbers_field(
        "ff.table_A",
        [],
        "the calibrated feedforward (anticogging) table over one period of ff.order theta_m [A]: N "
        f"entries, a power of two from {FF_BINS_MIN} to {FF_BINS_MAX} (mprc calibrate writes it)",
        -1e3,
        1e3,
        FF_BINS_MAX,
    ),
    number_field(
        "rc.rotor_lead_samples",
        1.0,
        "m, phase lead of the rotor-angle table's learning [speed samples]",
        -RC_LEAD_MAX,
        RC_LEAD_MAX,
    ),
)

BY_NAME = {f.name: f for f in SCHEMA}
