"""ctypes binding of the C core: struct mirrors, library loading and size checks."""

from __future__ import annotations

import ctypes as C
import sysconfig
from functools import cache
from pathlib import Path

import numpy as np

from mprc.twin import PI_FORMS, RESONATORS

__all__ = ["Core", "core", "N_CH", "CHANNELS", "SPEED_CHAIN_CODES", "PI_FORM_CODES", "SCHEDULE_MAX", "COGGING_MAX",
           "FLUX_MAX", "LOAD_MAX", "ROTOR_TORQUE_MAX", "RESONATORS", "CONTROL_FUNCTIONS"]

#: row capacities of the plant's disturbance lists (MPRC_*_MAX in core/include/mprc/plant.h)
COGGING_MAX = 8
FLUX_MAX = 8
LOAD_MAX = 4
ROTOR_TORQUE_MAX = 4
SCHEDULE_MAX = 48
#: recorded channels in the order of the C enum MPRC_CH_*: (name, unit, meaning)
CHANNELS = (
    ("t_s", "s", "time t_k"),
    ("omega_rad_s", "rad/s", "true gimbal speed"),
    ("theta_rad", "rad", "true gimbal angle"),
    ("i_d_A", "A", "true d-axis current"),
    ("i_q_A", "A", "true q-axis current"),
    ("u_d_V", "V", "applied d-axis voltage over [t_k, t_k+1)"),
    ("u_q_V", "V", "applied q-axis voltage over [t_k, t_k+1)"),
    ("i_q_ref_A", "A", "q-axis current reference in use"),
    ("omega_meas_rad_s", "rad/s", "last measured gimbal speed (speed-loop rate)"),
    ("omega_ref_rad_s", "rad/s", "speed reference"),
    ("rotor_speed_rad_s", "rad/s", "high-speed rotor speed Omega"),
    ("T_e_Nm", "N m", "electromagnetic torque"),
    ("T_d_Nm", "N m", "periodic disturbance torque (cogging, load harmonics, rotor torques)"),
    ("rotor_angle_rad", "rad", "high-speed rotor angle phi_r"),
)
N_CH = len(CHANNELS)
SPEED_CHAIN_CODES = {"sample": 0, "position_difference": 1, "tracking_observer": 2}
#: the PI forms of the configuration's current.form / speed.form as the C enum mprc_pi_form (pi.h)
PI_FORM_CODES = {form: code for code, form in enumerate(PI_FORMS)}
#: the controller functions (pi.h, resonator.h, servo.h) whose link names carry the precision,
#: ``<name>_f64`` or ``<name>_f32`` (MPRC_SYMBOL in core/include/mprc/real.h)
CONTROL_FUNCTIONS = ("mprc_pi_init", "mprc_pi_reset", "mprc_pi_step", "mprc_pi_undo", "mprc_rotation_of",
                     "mprc_rotation_double", "mprc_schedule_check", "mprc_schedule_eval", "mprc_resonator_reset",
                     "mprc_resonator_tune", "mprc_resonator_step", "mprc_servo_init", "mprc_servo_reset",
                     "mprc_servo_preload", "mprc_servo_enable", "mprc_servo_set_rotor_speed",
                     "mprc_servo_speed_step", "mprc_servo_current_step", "mprc_servo_fault")


class PlantParams(C.Structure):
    """Mirror of mprc_plant_params (core/include/mprc/plant.h)."""

    _fields_ = [(name, C.c_double) for name in ("pole_pairs", "R_s_ohm", "L_d_H", "L_q_H", "psi_f_Wb")] + [
        ("n_flux", C.c_int),
        ("flux_order", C.c_double * FLUX_MAX),
        ("flux_d_Wb", C.c_double * FLUX_MAX),
        ("flux_q_Wb", C.c_double * FLUX_MAX)] + [(name, C.c_double) for name in (
        "J_kgm2", "B_Nms_per_rad", "T_coulomb_Nm", "omega_coulomb_rad_s", "T_load_Nm", "n_cogging")] + [
        ("n_cogging_harmonics", C.c_int),
        ("cogging_n", C.c_double * COGGING_MAX),
        ("cogging_T_Nm", C.c_double * COGGING_MAX),
        ("cogging_phase_rad", C.c_double * COGGING_MAX),
        ("n_load", C.c_int),
        ("load_order", C.c_double * LOAD_MAX),
        ("load_T_Nm", C.c_double * LOAD_MAX),
        ("load_phase_rad", C.c_double * LOAD_MAX),
        ("n_rotor_torque", C.c_int),
        ("rotor_torque_order", C.c_double * ROTOR_TORQUE_MAX),
        ("rotor_torque_JrAr_kgm2", C.c_double * ROTOR_TORQUE_MAX),
        ("rotor_torque_T_Nm", C.c_double * ROTOR_TORQUE_MAX),
        ("rotor_torque_phase_rad", C.c_double * ROTOR_TORQUE_MAX),
    ]


class PlantState(C.Structure):
    _fields_ = [(name, C.c_double) for name in (
        "i_d_A", "i_q_A", "omega_rad_s", "theta_rad", "rotor_angle_rad")]


def _servo_structs(real):
    class Rotation(C.Structure):
        _fields_ = [("cm1", real), ("sn", real)]

    class Resonator(C.Structure):
        _fields_ = [("rot", Rotation), ("gc", real), ("gs", real), ("fade", real), ("x", real), ("y", real)]

    class Schedule(C.Structure):
        _fields_ = [("n", C.c_int), ("interpolate", C.c_int),
                    ("w_rad_s", real * SCHEDULE_MAX), ("theta_rad", real * SCHEDULE_MAX)]

    class ServoParams(C.Structure):
        _fields_ = [(name, real) for name in (
            "ts_current_s", "ts_speed_s", "kp_current_V_per_A", "ki_current_V_per_As",
            "kp_speed_As_per_rad", "ki_speed_A_per_rad", "v_max_V", "iq_max_A", "pole_pairs",
            "eps_i", "eps_v", "eps_rotor", "fade_low_rad_s", "fade_high_rad_s", "hold_decay_s")] + [
            ("current_form", C.c_int), ("speed_form", C.c_int),  # mprc_pi_form (an enum: int)
            ("enable_mask", C.c_uint32), ("current_q", C.c_bool), ("current_d", C.c_bool),
            ("schedule", Schedule * len(RESONATORS)),
        ]

    class SimConfig(C.Structure):
        _fields_ = [
            ("plant", PlantParams), ("servo", ServoParams), ("ts_s", C.c_double),
            ("speed_divider", C.c_int), ("speed_delay_ticks", C.c_int), ("rk4_substeps", C.c_int),
            ("inverter_delay", C.c_int), ("current_lsb_A", C.c_double),
            ("current_range_A", C.c_double), ("resolver_lsb_rad", C.c_double),
            ("speed_chain", C.c_int), ("observer_bw_rad_s", C.c_double),
            ("current_mprc_on_s", C.c_double), ("speed_mprc_on_s", C.c_double),
        ]

    return Rotation, Resonator, Schedule, ServoParams, SimConfig


_DP = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")


class Core:
    """One build of the C core (``precision`` ``"double"`` or ``"float"`` for the controllers)."""

    def __init__(self, precision: str):
        if precision not in ("double", "float"):
            raise ValueError(f"precision = {precision!r} is invalid: expected 'double' or 'float'")
        self.precision = precision
        self.real = C.c_double if precision == "double" else C.c_float
        self.real_dtype = np.float64 if precision == "double" else np.float32
        self.Rotation, self.Resonator, self.Schedule, self.ServoParams, self.SimConfig = _servo_structs(self.real)
        suffix = "f64" if precision == "double" else "f32"
        self.lib = C.CDLL(str(_library_path(f"mprc_core_{suffix}")))
        for name in CONTROL_FUNCTIONS:  # reachable by their source names, lib.mprc_servo_init
            setattr(self.lib, name, getattr(self.lib, f"{name}_{suffix}"))
        self._declare()
        self._check_layout()

    def _declare(self) -> None:
        lib, real = self.lib, self.real
        for name in ("mprc_sim_size", "mprc_sim_config_size", "mprc_servo_size", "mprc_real_size"):
            getattr(lib, name).restype = C.c_size_t
            getattr(lib, name).argtypes = []
        lib.mprc_sim_init.restype = C.c_int
        lib.mprc_sim_init.argtypes = [C.c_void_p, C.POINTER(self.SimConfig), C.POINTER(PlantState),
                                      C.c_double, C.c_double, C.c_double]
        for name in ("mprc_sim_fault", "mprc_servo_fault"):
            getattr(lib, name).restype = C.c_uint32
            getattr(lib, name).argtypes = [C.c_void_p]
        lib.mprc_sim_run.restype = C.c_long
        lib.mprc_sim_run.argtypes = [C.c_void_p, C.c_long, C.c_void_p, C.c_void_p, C.c_void_p,
                                     C.c_long, C.c_long]
        lib.mprc_sim_saturation.restype = None
        lib.mprc_sim_saturation.argtypes = [C.c_void_p, C.POINTER(C.c_long), C.POINTER(C.c_long)]
        lib.mprc_plant_run.restype = None
        lib.mprc_plant_run.argtypes = [C.POINTER(PlantParams), C.POINTER(PlantState), _DP, _DP, _DP,
                                       C.c_long, C.c_double, C.c_int] + [_DP] * 5
        lib.mprc_rotation_of.restype = self.Rotation
        lib.mprc_rotation_of.argtypes = [real]
        lib.mprc_resonator_tune.argtypes = [C.POINTER(self.Resonator), self.Rotation, real, real, real, real]
        lib.mprc_resonator_step.restype = real
        lib.mprc_resonator_step.argtypes = [C.POINTER(self.Resonator), real, C.c_bool]
        lib.mprc_servo_init.restype = C.c_int
        lib.mprc_servo_init.argtypes = [C.c_void_p, C.POINTER(self.ServoParams)]
        lib.mprc_servo_preload.restype = C.c_int
        lib.mprc_servo_preload.argtypes = [C.c_void_p, real, real, real]
        lib.mprc_servo_enable.argtypes = [C.c_void_p, C.c_bool, C.c_bool]
        lib.mprc_servo_set_rotor_speed.argtypes = [C.c_void_p, real]
        lib.mprc_servo_speed_step.restype = real
        lib.mprc_servo_speed_step.argtypes = [C.c_void_p, real, real]
        lib.mprc_servo_current_step.argtypes = [C.c_void_p, real, real, real, C.POINTER(real)]

    def _check_layout(self) -> None:
        checks = {
            "mprc_real_size": C.sizeof(self.real),
            "mprc_sim_config_size": C.sizeof(self.SimConfig),
        }
        for fn, size in checks.items():
            c_size = getattr(self.lib, fn)()
            if c_size != size:
                raise RuntimeError(f"mprc build mismatch: {fn}() = {c_size}, Python mirror {size}")

    def new_sim(self):
        return C.create_string_buffer(self.lib.mprc_sim_size())

    def new_servo(self):
        return C.create_string_buffer(self.lib.mprc_servo_size())


def _library_path(stem: str) -> Path:
    # beside this file in an installed wheel; in site-packages for an editable install
    here = Path(__file__).parent
    paths = sysconfig.get_paths()
    folders = [here] + [Path(paths[key]) / "mprc" for key in ("platlib", "purelib")]
    for folder in folders:
        for pattern in (f"lib{stem}.so", f"lib{stem}.dylib", f"{stem}.dll"):
            if (folder / pattern).is_file():
                return folder / pattern
    raise ImportError(f"the compiled mprc core {stem} is missing from {here}: install mprc with "
                      f"`pip install .` so that its build compiles the C core")


@cache
def core(precision: str = "double") -> Core:
    """The loaded C core for ``precision`` (cached)."""
    return Core(precision)
