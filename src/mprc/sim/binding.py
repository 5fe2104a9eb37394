"""ctypes binding of the C core: struct mirrors, library loading and the layout check against the C tables."""

from __future__ import annotations

import ctypes as C
import sysconfig
from functools import cache
from pathlib import Path

import numpy as np

from mprc.config.bank import ANGLES, AXES, LOOPS, LOW_SPEED, RES_MAX
from mprc.config.capacities import (COGGING_MAX, ESO_HARMONICS_MAX, FF_BINS_MAX, FLUX_MAX, LOAD_MAX, PI_FORMS,
                                    RC_BINS_MAX, RC_MAX, ROTOR_TORQUE_MAX, SCHEDULE_MAX, SPEED_CHAINS)

__all__ = ["Core", "core", "N_CH", "CHANNELS", "WINDOW_STATS", "SPEED_CHAIN_CODES", "PI_FORM_CODES", "SCHEDULE_MAX",
           "RC_MAX", "RC_BINS_MAX", "FF_BINS_MAX", "CONTROL_FUNCTIONS", "STATUS", "FAULTS",
           "PI_FORM_ENUM", "BANK_ENUMS", "PlantParams", "PlantState", "PlantTorques", "LayoutError", "layout_problems"]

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
#: the statistics of each window of mprc_sim_batch, in its order (sim.h's MPRC_WIN_*): `mprc.sim.verdict.Windows`' fields
WINDOW_STATS = ("t_start", "t_end", "error_min", "error_max", "voltage_limited", "current_limited", "inputs_span")
#: mprc_status (core/control/include/mprc/real.h) other than MPRC_OK: code -> (C name, what was rejected)
STATUS = {1: ("MPRC_ERR_NULL", "a NULL pointer"), 2: ("MPRC_ERR_PERIOD", "a sampling period"),
          3: ("MPRC_ERR_GAIN", "a gain"), 4: ("MPRC_ERR_LIMIT", "a limit"),
          5: ("MPRC_ERR_SCHEDULE", "a phase schedule"), 6: ("MPRC_ERR_PARAM", "a parameter")}
#: the fault bits MPRC_FAULT_* (core/control/include/mprc/servo.h): bit -> (C name, meaning)
FAULTS = {1: ("MPRC_FAULT_CURRENT_INPUT", "non-finite current input"),
          2: ("MPRC_FAULT_SPEED_INPUT", "non-finite speed input"),
          4: ("MPRC_FAULT_ROTOR_INPUT", "non-finite rotor speed input"),
          8: ("MPRC_FAULT_SPEED_STATE", "non-finite speed command (a controller state overflowed)")}
SPEED_CHAIN_CODES = {chain: code for code, chain in enumerate(SPEED_CHAINS)}
#: the PI forms of the configuration's current.form / speed.form as the C enum mprc_pi_form (pi.h)
PI_FORM_CODES = {form: code for code, form in enumerate(PI_FORMS)}
#: the C enum names of the PI forms (mprc_pi_form, pi.h) and of the bank's enums (servo.h): group ->
#: {Python name: C name}, as the exported header writes them; checked with their values against the C
#: table at load (the values: the position in mprc.config.bank's tuples, the axes their bits)
PI_FORM_ENUM = {form: f"MPRC_PI_{form.upper()}" for form in PI_FORMS}
BANK_ENUMS = {"loop": {v: f"MPRC_LOOP_{v.upper()}" for v in LOOPS},
              "angle": {v: f"MPRC_ANGLE_{v.upper()}" for v in ANGLES},
              "low_speed": {v: f"MPRC_LOW_SPEED_{v.upper()}" for v in LOW_SPEED},
              "axis": {"d": "MPRC_AXIS_D", "q": "MPRC_AXIS_Q"}}
#: their values
BANK_CODES = {"loop": {v: i for i, v in enumerate(LOOPS)}, "angle": {v: i for i, v in enumerate(ANGLES)},
              "low_speed": {v: i for i, v in enumerate(LOW_SPEED)}, "axis": {"d": AXES["d"], "q": AXES["q"]}}
#: the controller functions (pi.h, resonator.h, servo.h) whose link names carry the precision,
#: ``<name>_f64`` or ``<name>_f32`` (MPRC_SYMBOL in core/control/include/mprc/real.h)
CONTROL_FUNCTIONS = ("mprc_pi_init", "mprc_pi_reset", "mprc_pi_step", "mprc_pi_undo", "mprc_rotation_of",
                     "mprc_rotation_double", "mprc_rotation_compose", "mprc_rotation_power", "mprc_schedule_check", "mprc_schedule_eval", "mprc_schedule_eval_near", "mprc_rotation_of_series", "mprc_resonator_reset",
                     "mprc_resonator_tune", "mprc_resonator_tune_cs", "mprc_resonator_step", "mprc_servo_init", "mprc_servo_reset",
                     "mprc_servo_preload", "mprc_servo_enable", "mprc_servo_set_rotor_speed",
                     "mprc_servo_speed_step", "mprc_servo_current_step", "mprc_servo_fault", "mprc_eso_init",
                     "mprc_eso_reset", "mprc_eso_step", "mprc_eso_init_harmonics", "mprc_eso_tune",
                     "mprc_eso_estimate", "mprc_rc_init", "mprc_rc_reset", "mprc_rc_step",
                     "mprc_servo_set_angle")


class PlantParams(C.Structure):
    """Mirror of mprc_plant_params (core/sim/include/mprc/plant.h)."""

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


class PlantTorques(C.Structure):
    """Mirror of mprc_plant_torques (core/sim/include/mprc/plant.h), returned by mprc_plant_torques_at."""

    _fields_ = [(name, C.c_double) for name in ("T_e_Nm", "T_d_Nm", "T_f_Nm")]


def _servo_structs(real):
    class Rotation(C.Structure):
        _fields_ = [("cm1", real), ("sn", real)]

    class Resonator(C.Structure):
        _fields_ = [("rot", Rotation), ("gc", real), ("gs", real), ("fade", real), ("x", real), ("y", real)]

    class Schedule(C.Structure):
        _fields_ = [("n", C.c_int), ("interpolate", C.c_int),
                    ("w_rad_s", real * SCHEDULE_MAX), ("theta_rad", real * SCHEDULE_MAX)]

    class ResonatorDef(C.Structure):  # the enums are ints
        _fields_ = [("loop", C.c_int), ("angle", C.c_int), ("order", C.c_int), ("axes", C.c_uint32),
                    ("low_speed", C.c_int), ("gain", real), ("fade_low_rad_s", real), ("fade_high_rad_s", real),
                    ("schedule", Schedule)]

    class EsoHarmonic(C.Structure):
        _fields_ = [("angle", C.c_int), ("order", C.c_int)]

    class EsoParams(C.Structure):
        _fields_ = [("on", C.c_int), ("bandwidth_rad_s", real), ("b0_rad_s2_per_A", real), ("gain_As_per_rad", real),
                    ("n_harmonics", C.c_int), ("harmonic", EsoHarmonic * ESO_HARMONICS_MAX),
                    ("harmonic_bandwidth_rad_s", real), ("harmonic_min_rad_s", real)]

    class RcDef(C.Structure):
        _fields_ = [("angle", C.c_int), ("order", C.c_int), ("n_bins", C.c_int), ("gain", real), ("q", real),
                    ("lead_samples", real)]

    class FfDef(C.Structure):
        _fields_ = [("n_bins", C.c_int), ("order", C.c_int), ("table_A", real * FF_BINS_MAX)]

    class ServoParams(C.Structure):
        _fields_ = [(name, real) for name in (
            "ts_current_s", "ts_speed_s", "kp_current_V_per_A", "ki_current_V_per_As",
            "kp_speed_As_per_rad", "ki_speed_A_per_rad", "v_max_V", "iq_max_A", "pole_pairs",
            "hold_decay_s")] + [
            ("current_form", C.c_int), ("speed_form", C.c_int),  # mprc_pi_form (an enum: int)
            ("n_resonators", C.c_int), ("resonator", ResonatorDef * RES_MAX), ("eso", EsoParams),
            ("n_rc", C.c_int), ("rc", RcDef * RC_MAX), ("ff", FfDef),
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

    return Rotation, Resonator, Schedule, ResonatorDef, EsoHarmonic, EsoParams, RcDef, FfDef, ServoParams, SimConfig


_DP = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")


class Core:
    """One build of the C core (``precision`` ``"double"`` or ``"float"`` for the controllers)."""

    def __init__(self, precision: str):
        if precision not in ("double", "float"):
            raise ValueError(f"precision = {precision!r} is invalid: expected 'double' or 'float'")
        self.precision = precision
        self.real = C.c_double if precision == "double" else C.c_float
        self.real_dtype = np.float64 if precision == "double" else np.float32
        (self.Rotation, self.Resonator, self.Schedule, self.ResonatorDef, self.EsoHarmonic, self.EsoParams, self.RcDef,
         self.FfDef,
         self.ServoParams,
         self.SimConfig) = _servo_structs(self.real)
        suffix = "f64" if precision == "double" else "f32"
        path = _library_path(f"mprc_core_{suffix}")
        self._name = str(path)
        self.lib = C.CDLL(str(path))
        for name in CONTROL_FUNCTIONS:  # reachable by their source names, lib.mprc_servo_init
            setattr(self.lib, name, getattr(self.lib, f"{name}_{suffix}"))
        self._declare()
        self._check_layout()

    def _declare(self) -> None:
        lib, real = self.lib, self.real
        try:
            lib.mprc_layout_count.restype = lib.mprc_constant_count.restype = C.c_size_t
        except AttributeError:
            raise LayoutError(f"{self._name} has no layout tables (mprc_layout): it was built from an older "
                              f"source; reinstall mprc with `pip install .`") from None
        lib.mprc_layout_count.argtypes = lib.mprc_constant_count.argtypes = []
        lib.mprc_layout.restype = C.POINTER(_FieldLayout)
        lib.mprc_constant_at.restype = C.POINTER(_Constant)
        lib.mprc_layout.argtypes = lib.mprc_constant_at.argtypes = [C.c_size_t]
        for name in ("mprc_sim_size", "mprc_servo_size", "mprc_real_size"):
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
        lib.mprc_sim_windows.restype = C.c_long
        lib.mprc_sim_windows.argtypes = [C.c_void_p, C.c_long, C.c_void_p, C.c_void_p, C.c_long, C.c_void_p,
                                         C.c_long, C.c_void_p, C.POINTER(C.c_long)]
        lib.mprc_sim_batch.restype = C.c_long
        lib.mprc_sim_batch.argtypes = [C.c_void_p, C.c_long, C.c_void_p, C.c_void_p] + [C.c_void_p] * 4 + \
            [C.c_long] + [C.c_void_p] * 10
        lib.mprc_plant_run.restype = None
        lib.mprc_plant_run.argtypes = [C.POINTER(PlantParams), C.POINTER(PlantState), _DP, _DP, _DP,
                                       C.c_long, C.c_double, C.c_int] + [_DP] * 5
        lib.mprc_plant_torques_at.restype = PlantTorques
        lib.mprc_plant_torques_at.argtypes = [C.POINTER(PlantParams), C.POINTER(PlantState), C.c_double]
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
        lib.mprc_eso_init.restype = C.c_int
        lib.mprc_eso_init.argtypes = [C.c_void_p, real, real, real]
        lib.mprc_eso_reset.argtypes = [C.c_void_p]
        lib.mprc_eso_step.restype = real
        lib.mprc_eso_step.argtypes = [C.c_void_p, real, real]
        lib.mprc_eso_init_harmonics.restype = C.c_int
        lib.mprc_eso_init_harmonics.argtypes = [C.c_void_p, C.c_int, real, real]
        lib.mprc_eso_tune.argtypes = [C.c_void_p, C.POINTER(real)]
        lib.mprc_eso_estimate.restype = real
        lib.mprc_eso_estimate.argtypes = [C.c_void_p]
        lib.mprc_rc_init.restype = C.c_int
        lib.mprc_rc_init.argtypes = [C.c_void_p, C.c_int, real, real, real]
        lib.mprc_rc_reset.argtypes = [C.c_void_p, C.c_void_p]
        lib.mprc_rc_step.restype = real
        lib.mprc_rc_step.argtypes = [C.c_void_p, C.c_void_p, real, real, C.c_bool]
        lib.mprc_servo_set_angle.argtypes = [C.c_void_p, real]

    def _check_layout(self) -> None:
        """Check every mirrored struct field by field and every shared constant against the C tables
        (mprc/layout.h) of this build; LayoutError naming the struct and field on any difference."""
        lib = self.lib
        c_real = lib.mprc_real_size()
        if c_real != C.sizeof(self.real):
            raise LayoutError(f"mprc build mismatch in {self._name}: mprc_real is {c_real} bytes in C, "
                              f"{C.sizeof(self.real)} in the Python mirror")
        self.layout = {}  # struct name -> {field (None: the struct itself): (offset, size) [bytes]}
        for i in range(lib.mprc_layout_count()):
            row = lib.mprc_layout(i).contents
            field = row.field.decode() if row.field is not None else None
            self.layout.setdefault(row.struct_name.decode(), {})[field] = (row.offset, row.size)
        self.constants = {}  # group -> {name: value}
        for i in range(lib.mprc_constant_count()):
            row = lib.mprc_constant_at(i).contents
            self.constants.setdefault(row.group.decode(), {})[row.name.decode()] = row.value
        problems = layout_problems(self.layout, self.mirrors()) + _constant_problems(self.constants)
        if problems:
            raise LayoutError(f"mprc build mismatch in {self._name} ({self.precision}): the Python mirrors "
                              f"differ from the C library: " + "; ".join(problems))

    def mirrors(self) -> dict[str, type]:
        """The ctypes mirrors of this build by C struct name."""
        return {"mprc_plant_params": PlantParams, "mprc_plant_state": PlantState, "mprc_plant_torques": PlantTorques,
                "mprc_rotation": self.Rotation,
                "mprc_resonator": self.Resonator, "mprc_schedule": self.Schedule,
                "mprc_resonator_def": self.ResonatorDef, "mprc_eso_params": self.EsoParams,
                "mprc_eso_harmonic": self.EsoHarmonic,
                "mprc_rc_def": self.RcDef, "mprc_ff_def": self.FfDef,
                "mprc_servo_params": self.ServoParams, "mprc_sim_config": self.SimConfig}

    def new_sim(self):
        return C.create_string_buffer(self.lib.mprc_sim_size())

    def new_servo(self):
        return C.create_string_buffer(self.lib.mprc_servo_size())


class LayoutError(RuntimeError):
    """The ctypes mirrors or constants differ from the loaded C library's tables (mprc/layout.h)."""


class _FieldLayout(C.Structure):
    """mprc_field_layout (core/sim/include/mprc/layout.h)."""

    _fields_ = [("struct_name", C.c_char_p), ("field", C.c_char_p), ("offset", C.c_size_t), ("size", C.c_size_t)]


class _Constant(C.Structure):
    """mprc_constant (core/sim/include/mprc/layout.h)."""

    _fields_ = [("group", C.c_char_p), ("name", C.c_char_p), ("value", C.c_long)]


def layout_problems(layout: dict[str, dict], mirrors: dict[str, type]) -> list[str]:
    """Every difference between C struct layouts and their ctypes mirrors, one text each.

    Parameters
    ----------
    layout : dict
        C struct name -> {field name: (offset, size) [bytes]}, with the key None for the struct's
        own sizeof (``Core.layout``, read from ``mprc_layout``).
    mirrors : dict
        C struct name -> ctypes Structure mirroring it.

    Returns
    -------
    problems : list of str - each names the struct and field (empty: the mirrors match)
    """
    problems = []
    described = {name for name, rows in layout.items() if set(rows) - {None}}
    for name in sorted(described - set(mirrors)):
        problems.append(f"{name} has no Python mirror")
    for name, mirror in mirrors.items():
        if name not in layout:
            problems.append(f"{name} is not in the C layout table")
            continue
        rows = layout[name]
        py_fields = [f[0] for f in mirror._fields_]
        for field in py_fields:
            if field not in rows:
                problems.append(f"{name}.{field} is in the Python mirror, not in C")
                continue
            desc = getattr(mirror, field)
            c_off, c_size = rows[field]
            if (desc.offset, desc.size) != (c_off, c_size):
                problems.append(f"{name}.{field} is at offset {c_off} with size {c_size} in C, at offset "
                                f"{desc.offset} with size {desc.size} in the Python mirror")
        for field in rows:
            if field is not None and field not in py_fields:
                problems.append(f"{name}.{field} is in C, not in the Python mirror")
        c_size = rows.get(None, (0, None))[1]
        if c_size != C.sizeof(mirror):
            problems.append(f"sizeof({name}) is {c_size} in C, {C.sizeof(mirror)} in the Python mirror")
    return problems


def _expected_constants() -> dict[str, dict[str, int]]:
    """The constants Python relies on, by the C table's group and name."""
    return {
        "channel": {name: i for i, (name, _, _) in enumerate(CHANNELS)},
        "status": {"MPRC_OK": 0, **{c_name: code for code, (c_name, _) in STATUS.items()}},
        "fault": {c_name: bit for bit, (c_name, _) in FAULTS.items()},
        "pi_form": {PI_FORM_ENUM[form]: code for form, code in PI_FORM_CODES.items()},
        "speed_chain": {f"MPRC_SPEED_{chain.upper()}": code for chain, code in SPEED_CHAIN_CODES.items()},
        **{group: {BANK_ENUMS[group][v]: code for v, code in codes.items()} for group, codes in BANK_CODES.items()},
        "capacity": {"MPRC_N_CH": N_CH, "MPRC_RES_MAX": RES_MAX, "MPRC_SCHEDULE_MAX": SCHEDULE_MAX,
                     "MPRC_COGGING_MAX": COGGING_MAX, "MPRC_FLUX_MAX": FLUX_MAX, "MPRC_LOAD_MAX": LOAD_MAX,
                     "MPRC_ROTOR_TORQUE_MAX": ROTOR_TORQUE_MAX, "MPRC_RC_MAX": RC_MAX,
                     "MPRC_RC_BINS_MAX": RC_BINS_MAX, "MPRC_FF_BINS_MAX": FF_BINS_MAX,
                     "MPRC_ESO_HARMONICS_MAX": ESO_HARMONICS_MAX},
        "window": {**{f"MPRC_WIN_{name.upper()}": i for i, name in enumerate(WINDOW_STATS)},
                   "MPRC_WIN_STATS": len(WINDOW_STATS)},
    }


def _constant_problems(constants: dict[str, dict[str, int]]) -> list[str]:
    problems = []
    expected = _expected_constants()
    for group in sorted(set(expected) | set(constants)):
        want, have = expected.get(group, {}), constants.get(group, {})
        for name in want.keys() | have.keys():
            if want.get(name) != have.get(name):
                problems.append(f"{group} {name} is {have.get(name, 'missing')} in C, "
                                f"{want.get(name, 'missing')} in Python")
    return sorted(problems)


def _library_path(stem: str) -> Path:
    # beside this file in an installed wheel; in site-packages for an editable install
    here = Path(__file__).parent.parent  # the package folder, where the build installs the libraries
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
