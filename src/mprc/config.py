"""Parameter schema, the built-in presets, and TOML load/save for the gimbal servo.

Every field is declared once here, with its unit, default (the ``paper`` preset), valid
range and meaning. Names are ``section.symbol_unit`` and every value is SI.

The ``paper`` preset holds Tables 1 and 2 of Cui et al., Energies 2018, 11, 32. Values the
paper does not give are marked *assumed*; the disturbance amplitudes are *calibrated*: they
are the torques that make the paper's PI-only simulation ripple come out of this model
(see ``calibration`` for the procedure, which inverts the predicted PI amplitudes).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

from mprc._core import COGGING_MAX, FLUX_MAX, LOAD_MAX, ROTOR_TORQUE_MAX
from mprc.bank import ANGLES, AXES, LOOPS, LOW_SPEED, PAPER_BANK, RES_MAX, bank
from mprc.twin import PI_FORMS
from mprc.errors import InputError
from mprc.outputs import write_text_atomic
from mprc.toml_io import read_toml

__all__ = [
    "ConfigError",
    "Field",
    "SCHEMA",
    "PRESETS",
    "Config",
    "load_config",
    "preset",
]


class ConfigError(InputError):
    """Invalid configuration: the message names the field, the value and the valid range."""


@dataclass(frozen=True)
class Field:
    """One configuration parameter.

    Attributes
    ----------
    name : str - dotted key, ``section.symbol_unit``
    default : value of the ``paper`` preset
    kind : one of ``float``, ``int``, ``bool``, ``choice``, ``floats`` (a list of floats),
        ``table`` (a list of rows, each a dict of the ``columns``: a TOML ``[[name]]`` array)
    lo, hi : float - inclusive valid range for numbers (list entries too)
    doc : str - meaning, unit and source
    choices : tuple of str - for ``choice`` fields
    max_len : int - for ``floats`` fields, and the most rows of a ``table`` (its C capacity)
    lo_open : bool - True when ``lo`` itself is not allowed (a strictly positive quantity)
    columns : tuple of Field - for ``table`` fields: one per column (its default is used when a
        row leaves it out; None: the row must give it, unless ``optional``)
    key : str or tuple of str - for ``table`` fields: the column (or columns) no two rows may share
    optional : bool - for a column: a row may leave it out, and then it is None (a default that
        depends on other fields, resolved where it is used)
    """

    name: str
    default: Any
    kind: str
    doc: str
    lo: float = -math.inf
    hi: float = math.inf
    choices: tuple[str, ...] = ()
    max_len: int = 0
    lo_open: bool = False
    columns: tuple["Field", ...] = ()
    key: str | tuple[str, ...] = ""
    optional: bool = False

    def range_text(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        if self.kind == "name":
            return "a name of letters, digits and _ (" + ", ".join(self.choices) + " or a table's name)"
        if self.kind == "table":
            cols = "; ".join(f"{col.name}{_default_text(col)}: {col.range_text()}" for col in self.columns)
            return f"at most {self.max_len} [[{self.name}]] rows of {cols}"
        left = "(" if self.lo_open else "["
        rng = f"{left}{self.lo:g}, {self.hi:g}]"
        if self.kind == "floats":
            return f"a list of at most {self.max_len} numbers in {rng}"
        return f"{'an integer' if self.kind == 'int' else 'a number'} in {rng}"

    def check(self, value: Any) -> Any:
        """Return ``value`` converted to this field's type, or raise ConfigError."""
        bad = ConfigError(f"{self.name} = {value!r} is invalid: expected {self.range_text()}")
        if self.kind == "bool":
            if isinstance(value, bool):
                return value
            if isinstance(value, str) and value.lower() in ("true", "false", "1", "0", "on", "off"):
                return value.lower() in ("true", "1", "on")
            raise bad
        if self.kind == "choice":
            if isinstance(value, str) and value in self.choices:
                return value
            raise bad
        if self.kind == "name":
            if isinstance(value, str) and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", value):
                return value
            raise bad
        if self.kind == "table":
            return self._rows(value)
        if self.kind == "floats":
            if isinstance(value, str):
                value = [v for v in value.strip("[] ").split(",") if v.strip()]
            if not isinstance(value, (list, tuple)) or len(value) > self.max_len:
                raise bad
            return [self._number(v, bad, as_int=False) for v in value]
        return self._number(value, bad, as_int=self.kind == "int")

    def _rows(self, value: Any) -> tuple["Row", ...]:
        """A table's rows, checked: each names its row as ``name[i]`` (counted from 1, as in the file)."""
        if isinstance(value, str):
            raise ConfigError(f"{self.name} = {value!r} is invalid: expected [[{self.name}]] rows in a "
                              f"config file, or one cell as --set '{self.name}[1].{self.columns[0].name}=...'")
        if isinstance(value, dict) or not isinstance(value, (list, tuple)):
            raise ConfigError(f"{self.name} = {value!r} is invalid: expected a list of rows ([[{self.name}]] "
                              f"tables) with keys {', '.join(c.name for c in self.columns)}")
        if len(value) > self.max_len:
            raise ConfigError(f"{self.name} has {len(value)} rows: expected at most {self.max_len} (the C "
                              f"core's capacity, core/include/mprc/{'servo' if self.name == 'resonator' else 'plant'}.h)")
        names = [col.name for col in self.columns]
        rows, seen = [], {}
        for i, row in enumerate(value, start=1):
            where = f"{self.name}[{i}]"
            if not isinstance(row, dict):
                raise ConfigError(f"{where} = {row!r} is invalid: expected a row with keys {', '.join(names)}")
            for k in row:
                if k not in names:
                    raise ConfigError(f"{where}.{k} is unknown: expected keys {', '.join(names)}")
            checked = {}
            for col in self.columns:
                if col.name not in row:
                    if col.default is None and not col.optional:
                        raise ConfigError(f"{where}.{col.name} is missing: expected {col.range_text()}")
                    checked[col.name] = col.default
                    continue
                if col.optional and row[col.name] is None:  # left out (a row read back)
                    checked[col.name] = None
                    continue
                try:
                    checked[col.name] = col.check(row[col.name])
                except ConfigError:
                    raise ConfigError(f"{where}.{col.name} = {row[col.name]!r} is invalid: expected "
                                      f"{col.range_text()}") from None
            keys = (self.key,) if isinstance(self.key, str) else self.key
            k = tuple(checked[c] for c in keys) if len(keys) > 1 else checked[keys[0]]
            if k in seen:
                what = " and ".join(keys)
                hint = "add the amplitudes" if len(keys) == 1 else "one resonator per loop, angle and order"
                raise ConfigError(f"{where} repeats {self.name}[{seen[k]}]: {what} = {k!r} is invalid "
                                  f"(expected one row per {what}; {hint})")
            seen[k] = i
            rows.append(Row(checked))
        return tuple(rows)

    def _number(self, value: Any, bad: ConfigError, as_int: bool) -> float | int:
        if isinstance(value, bool):
            raise bad
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise bad from None
        if not math.isfinite(number) or number < self.lo or number > self.hi:
            raise bad
        if self.lo_open and number == self.lo:
            raise bad
        if as_int:
            if number != int(number):
                raise bad
            return int(number)
        return number


class Row(dict):
    """One row of a ``table`` field: a read-only, hashable dict of its columns."""

    def __hash__(self):
        return hash(tuple(self.items()))

    def _readonly(self, *args, **kwargs):
        raise TypeError("a configuration row is read-only: use Config.replace")

    __setitem__ = __delitem__ = update = pop = popitem = clear = setdefault = _readonly

    def __reduce__(self):  # copy, deepcopy and pickle rebuild it from its items (not by setting them)
        return (Row, (dict(self),))


def _default_text(col: Field) -> str:
    if col.optional:
        return " (optional)"
    if col.default is None:
        return ""
    return f" (default {col.default:g})" if isinstance(col.default, (int, float)) else f" (default {col.default})"


def _t(name, default, doc, columns, key, max_len):
    field = Field(name, (), "table", doc, max_len=max_len, columns=tuple(columns), key=key)
    return dataclasses.replace(field, default=field.check(list(default)))  # the rows with every column


def _f(name, default, doc, lo=-math.inf, hi=math.inf, lo_open=False):
    return Field(name, default, "float", doc, lo, hi, lo_open=lo_open)


def _i(name, default, doc, lo, hi):
    return Field(name, default, "int", doc, lo, hi)


def _b(name, default, doc):
    return Field(name, default, "bool", doc)


def _c(name, default, doc, choices):
    return Field(name, default, "choice", doc, choices=tuple(choices))


def _opt(name, doc, lo=-math.inf, hi=math.inf):
    return Field(name, None, "float", doc, lo, hi, optional=True)


def _l(name, default, doc, lo, hi, max_len):
    return Field(name, list(default), "floats", doc, lo, hi, max_len=max_len)


SPEED_CHAINS = ("sample", "position_difference", "tracking_observer")
_PI_FORM_DOC = ("C(s) = Kp + Ki/s at its loop's period Ts, integrator x: backward "
                "(backward Euler, integrator updated, then output: x[n] = x[n-1] + Ki Ts e[n], "
                "u[n] = Kp e[n] + x[n]), forward (forward Euler, output, then update: u[n] = Kp e[n] + "
                "x[n-1], x[n] = x[n-1] + Ki Ts e[n]) or tustin (x[n] = x[n-1] + Ki Ts (e[n] + e[n-1])/2, "
                "u[n] = Kp e[n] + x[n]). The paper does not say which its DSP used, and the verdict on "
                "its eps_Omega = 0.6 depends on it (mprc reproduce tabulates the largest stable "
                "eps_Omega per form)")

SCHEMA: tuple[Field, ...] = (
    # --- Table 1: the gimbal PMSM --------------------------------------------------------
    _i("motor.pole_pairs", 10, "p, pole pairs (Table 1)", 1, 100),
    _i("motor.slots", 60, "stator slots (Table 1); Nco = lcm(2p, slots) sets the cogging order", 1, 1000),
    _f("motor.R_s_ohm", 7.4, "R_s, stator resistance [ohm] (Table 1)", 0, 1e3, lo_open=True),
    _f("motor.L_d_H", 6e-3, "L_d, d-axis inductance [H] (Table 1)", 0, 10, lo_open=True),
    _f("motor.L_q_H", 6e-3, "L_q, q-axis inductance [H] (Table 1)", 0, 10, lo_open=True),
    _f("motor.K_T_Nm_per_A", 1.1, "K_T = 1.5 p psi_f, torque constant [N m/A] (Table 1)", 0, 1e3, lo_open=True),
    # --- gimbal mechanics and friction ----------------------------------------------------
    _f("gimbal.J_kgm2", 0.024, "J, gimbal inertia [kg m^2] (Table 1)", 0, 1e4, lo_open=True),
    _f("gimbal.B_Nms_per_rad", 1e-3, "B, viscous friction [N m s/rad] (assumed; not in the paper)", 0, 1e3),
    _f("gimbal.T_coulomb_Nm", 0.02, "Coulomb friction torque [N m] (assumed)", 0, 1e3),
    _f("gimbal.omega_coulomb_rad_s", 1e-3,
       "speed scale of the smooth sign tanh(omega/omega_c) of Coulomb friction [rad/s] (assumed)",
       0, 10, lo_open=True),
    _f("gimbal.T_load_Nm", 0.0, "T_L, constant load torque [N m]", -1e3, 1e3),
    # --- periodic disturbances -------------------------------------------------------------
    # (tables: a list of rows, a TOML [[name]] array; the row capacities are the C plant's)
    _t("cogging", [{"n": 1, "T_Nm": 1.13, "phase_rad": 0.0}],
       "cogging torque harmonics T sin(n Nco theta + phase) of the mechanical angle theta, Nco = "
       "disturbance.cogging_order (row 1 is calibrated: the 60 omega torque that gives the paper's PI-only "
       "p-p 0.014 rad/s at omega = 1 rad/s)",
       (_i("n", None, "harmonic number: the torque is at n Nco times the mechanical angle", 1, 1000),
        _f("T_Nm", None, "amplitude T [N m]", 0, 1e3),
        _f("phase_rad", 0.0, "phase [rad]", -10, 10)), "n", COGGING_MAX),
    _t("flux", [{"order": 6, "psi_d_Wb": 7.3e-4, "psi_q_Wb": 7.3e-4},
                {"order": 12, "psi_d_Wb": 3.7e-4, "psi_q_Wb": 3.7e-4}],
       "PM flux-linkage harmonics at an electrical order k: psi_d cos(k theta_e) on d, psi_q sin(k theta_e) "
       "on q, in back-EMF and torque alike (6 and 12: 6th/12th of a surface PMSM, assumed 1% and 0.5% of "
       "psi_f; 2, 4: an unbalanced machine)",
       (_i("order", None, "electrical order k (of theta_e = p theta)", 1, 1000),
        _f("psi_d_Wb", 0.0, "d-axis amplitude, cos(k theta_e) [Wb]", -1, 1),
        _f("psi_q_Wb", 0.0, "q-axis amplitude, sin(k theta_e) [Wb]", -1, 1)), "order", FLUX_MAX),
    _t("load", [],
       "load-torque harmonics T sin(m theta + phase) of the mechanical angle theta (eccentricity: m = 1; "
       "gimbal imbalance: m = 1, 2), in T_d with the cogging",
       (_i("order", None, "mechanical order m", 1, 10000),
        _f("T_Nm", None, "amplitude T [N m]", -1e3, 1e3),
        _f("phase_rad", 0.0, "phase [rad]", -10, 10)), "order", LOAD_MAX),
    _t("rotor_torque", [],
       "further periodic torques -(J_r A_r Omega^2 + T) sin(m phi_r + phase) at orders m of the high-speed "
       "rotor angle phi_r (e.g. m = 2), beside the unbalance rotor.JrAr_kgm2 at m = 1; amplitude as "
       "J_r A_r Omega^2 (JrAr_kgm2), as a plain torque (T_Nm), or both added",
       (_i("order", None, "order m of the rotor angle", 1, 1000),
        _f("JrAr_kgm2", 0.0, "J_r A_r of an amplitude J_r A_r Omega^2 [kg m^2]", -1, 1),
        _f("T_Nm", 0.0, "plain amplitude T [N m]", -1e3, 1e3),
        _f("phase_rad", 0.0, "phase [rad]", -10, 10)), "order", ROTOR_TORQUE_MAX - 1),
    _f("rotor.JrAr_kgm2", 1.5e-7,
       "J_r A_r, high-speed rotor inertia times unbalance coefficient of eq. (4) [kg m^2] (estimated from "
       "the paper's PI-only ripple with the continuous loop model; in the discrete loop it gives PI-only "
       "p-p 0.0089 rad/s at 6000 rpm and 0.026 at 10000 rpm against the paper's 0.010 and 0.018, which "
       "no single value fits: `mprc reproduce` calibrates it per rotor speed)", 0, 1),
    _f("rotor.J_r_kgm2", 0.045,
       "J_r, high-speed rotor inertia about its spin axis [kg m^2] (assumed: not in the paper; "
       "H = J_r Omega is 47 N m s at 10000 rpm), for the CMG output torque M = H x omega", 0, 1e3,
       lo_open=True),
    _f("rotor.phase_rad", 0.0, "phi, phase of the gyro torque -J_r Omega^2 A_r sin(Omega t + phi) [rad]", -10, 10),
    _i("disturbance.cogging_order", 0,
       "Nco, cogging periods per mechanical turn; 0: derived, lcm(2 motor.pole_pairs, motor.slots)", 0, 100000),
    _b("disturbance.cogging", True, "cogging torque on"),
    _b("disturbance.flux", True, "flux harmonics on"),
    _b("disturbance.gyro", True, "gyro torque from the high-speed rotor's unbalance on, and the [[rotor_torque]] rows"),
    _b("disturbance.load", True, "load-torque harmonics ([[load]] rows) on"),
    _b("disturbance.friction", True, "viscous and Coulomb friction on"),
    # --- inverter ----------------------------------------------------------------------------
    _f("inverter.V_dc_V", 28.0, "DC bus voltage [V] (assumed: a common spacecraft bus); |u_dq| <= V_dc/sqrt(3)", 0, 1e4, lo_open=True),
    _b("inverter.limit", True, "apply the circular DC-bus voltage limit"),
    _i("inverter.delay_periods", 1, "PWM periods between computing a voltage and applying it (the paper's Gp)", 0, 2),
    # --- sensors -------------------------------------------------------------------------------
    _b("sensors.current_quantization", False, "quantize the phase currents with the ADC"),
    _i("sensors.current_adc_bits", 16, "current ADC resolution [bit] (paper: 16)", 4, 32),
    _f("sensors.current_range_A", 10.0, "current ADC full scale, +-range [A] (assumed)", 0, 1e4, lo_open=True),
    _b("sensors.resolver_quantization", False, "quantize the rotor angle with the resolver"),
    _i("sensors.resolver_bits", 20, "resolver resolution per mechanical turn [bit] (paper: 20)", 4, 32),
    _c("sensors.speed_chain", "sample",
       "speed measurement: sample (true speed at the speed-loop instant), position_difference "
       "(resolver angle difference over one speed period), tracking_observer (type-II tracking loop "
       "on the resolver angle at the current-loop rate, as a resolver-to-digital converter)", SPEED_CHAINS),
    _f("sensors.observer_bandwidth_rad_s", 10000.0,
       "tracking observer bandwidth [rad/s] (both poles at -bandwidth; below about 5000 its lag "
       "takes the paper's speed loop close to instability at 1 kHz)", 0, 1e6, lo_open=True),
    # --- sampling ------------------------------------------------------------------------------
    _f("sampling.f_current_Hz", 20000.0, "current loop and PWM rate [Hz] (paper: 20 kHz, Tpwm = 50 us)", 100, 1e6),
    _f("sampling.f_speed_Hz", 1000.0, "speed loop rate [Hz] (paper: 1 kHz); must divide f_current", 1, 1e6),
    _i("sampling.speed_delay_ticks", 0,
       "current-loop ticks between a speed sample and the use of its iq_ref (0: at once; "
       "f_current/f_speed: one speed period)", 0, 10000),
    _i("sampling.rk4_substeps", 1, "RK4 steps of the plant per current-loop period", 1, 1000),
    # --- Table 2: PI cascade -----------------------------------------------------------------
    _f("current.K_p_V_per_A", 38.0, "K_qp = K_dp, current PI proportional gain [V/A] (Table 2)", 0, 1e6),
    _f("current.K_i_V_per_As", 42000.0, "K_qi = K_di, current PI integral gain [V/(A s)] (Table 2)", 0, 1e9),
    _c("current.form", "backward", "discretization of the d and q current PIs " + _PI_FORM_DOC, PI_FORMS),
    _f("speed.K_p_As_per_rad", 13.0, "K_vp, speed PI proportional gain [A s/rad] (Table 2)", 0, 1e6),
    _f("speed.K_i_A_per_rad", 8900.0, "K_vi, speed PI integral gain [A/rad] (Table 2)", 0, 1e9),
    _c("speed.form", "backward", "discretization of the speed PI " + _PI_FORM_DOC, PI_FORMS),
    _f("speed.i_q_max_A", 3.0, "current limit on iq_ref [A] (assumed)", 0, 1e4, lo_open=True),
    # --- Table 2 and eqs. (14), (24): multiple phase-shift resonant controllers ---------------
    _t("resonator", PAPER_BANK,
       "the resonator bank: each row a phase-shift resonant controller of one loop at an order of one "
       "angle, at w0 = order p |omega| (electrical), order |omega| (mechanical) or order |Omega| "
       "(external: the high-speed rotor), named <loop>_<elec|mech|ext>_<order> (default: the paper's "
       "current_elec_6, current_elec_12, speed_mech_60, speed_ext_1)",
       (_c("loop", None, "the loop it acts in", LOOPS),
        _c("angle", None, "the angle whose harmonic it follows", ANGLES),
        _i("order", None, "harmonic of that angle", 1, 100000),
        _opt("gain", "eps [V/(A s)] in the current loop, [A/rad] in the speed loop; left out: mprc.eps_i or "
             "mprc.eps_v, times mprc.eps_Omega on the external angle", 0, 1e9),
        Field("schedule", "paper", "name", "its phase schedule theta(w0): paper (eqs. 34-36 scaled to its "
              "frequency), auto (designed by mprc design's synthesis) or a [schedules.<name>] table of the "
              "--schedule file", choices=("paper", "auto")),
        _c("axes", "dq", "current loop only: the axes it acts on", tuple(AXES)),
        _c("low_speed", "auto", "below its fade band: none (runs at every speed), fade (input and output "
           "weighted, cleared below), hold (input weighted, phasor held in the angle); auto: fade in the "
           "current loop, hold in the speed loop, none on the external angle", ("auto",) + LOW_SPEED),
        _opt("fade_low_rad_s", "fade band's lower |omega| [rad/s]; left out: mprc.fade_low_rad_s", 0, 100),
        _opt("fade_high_rad_s", "fade band's upper |omega| [rad/s]; left out: mprc.fade_high_rad_s", 0, 100)),
       ("loop", "angle", "order"), RES_MAX),
    _f("mprc.eps_i", 10000.0, "eps_i, gain of the current resonators that give none [V/(A s)] (Table 2)", 0, 1e9),
    _f("mprc.eps_v", 8000.0, "eps_v, gain of the speed resonators that give none [A/rad] (Table 2)", 0, 1e9),
    _f("mprc.eps_Omega", 0.6,
       "eps_Omega, relative gain of the external-angle speed resonators that give none: they run at "
       "eps_v eps_Omega, as the rotor-speed resonator of eq. (24) [-] (Table 2)", 0, 1e3),
    _f("mprc.fade_low_rad_s", 0.08,
       "below this |omega| the gimbal-angle resonators stop adapting (the paper's 0.1 rad/s rule, "
       "with a band up to mprc.fade_high_rad_s instead of a hard switch): a fading one (the current "
       "loop's) fades out, input and output weighted by the fade, and is cleared; a holding one "
       "(the speed loop's) hands over instead, only its input fades, and below this speed its phasor "
       "is held, turning with the signed gimbal angle and decaying with mprc.hold_decay_s; the "
       "default of the rows that give no band [rad/s]", 0, 100),
    _f("mprc.fade_high_rad_s", 0.1, "above this |omega| the gimbal-angle resonators run fully; the default "
       "of the rows that give no band [rad/s]", 0, 100),
    _f("mprc.hold_decay_s", 5.0,
       "time constant tau of a held speed phasor below its fade band: the cancelling current it keeps "
       "giving (as a function of the gimbal angle) decays as exp(-t/tau), so that a phasor held for "
       "long is forgotten [s]", 0, 1e9, lo_open=True),
    # --- the alternatives to MPRC (issue 13): used by --controller eso / rc, mprc compare ---------
    _f("eso.bandwidth_rad_s", 2500.0,
       "w_o, bandwidth of the extended state observer of the lumped disturbance (both poles of its "
       "estimation error at exp(-w_o T_speed)); b0 = motor.K_T_Nm_per_A / gimbal.J_kgm2 [rad/s]", 0, 1e4,
       lo_open=True),
    _f("eso.controller_bandwidth_rad_s", 500.0,
       "w_c, the ESO loop's controller bandwidth (ADRC's bandwidth parameterization, Gao 2003): the "
       "speed PI becomes the proportional gain w_c / b0, no integral (the observer's estimate takes "
       "its place); 0: the ESO beside the speed PI as configured [rad/s]", 0, 1e4),
    _c("rc.angle", "both", "the repetitive controller's tables: one period of the mechanical angle's order "
       "rc.order (mechanical), one turn of the rotor angle (external), or both", ("mechanical", "external", "both")),
    _i("rc.order", 0, "periods per mechanical turn of the mechanical-angle table (0: the cogging order Nco)", 0, 10000),
    _i("rc.bins", 64, "N, bins of the mechanical-angle table (a power of two, 4 to 512): at most the speed "
       "samples per period at the fastest speed, or bins are skipped", 4, 512),
    _i("rc.rotor_bins", 8, "N, bins of the rotor-angle table (a power of two, 4 to 512)", 4, 512),
    _f("rc.gain", 0.3, "k_r, learning gain per period of the repetitive controller [-]", 0, 2),
    _f("rc.q", 0.999, "q, forgetting factor per period (a zero-phase Q filter of gain q) [-]", 0, 1, lo_open=True),
    _f("rc.lead_samples", 1.0, "m, phase lead of the mechanical-angle table's learning [speed samples]", -64, 64),
    _i("ff.order", 0, "periods per mechanical turn of the feedforward table (0: the cogging order Nco)", 0, 10000),
    _l("ff.table_A", [], "the calibrated feedforward (anticogging) table over one period of ff.order theta_m "
       "[A]: N entries, a power of two from 4 to 256 (mprc calibrate writes it)", -1e3, 1e3, 256),
    _f("rc.rotor_lead_samples", 1.0, "m, phase lead of the rotor-angle table's learning [speed samples]", -64, 64),
)

_BY_NAME = {f.name: f for f in SCHEMA}


class Config:
    """A validated set of parameter values, keyed by dotted field name.

    ``cfg["motor.R_s_ohm"]`` reads a value; ``cfg.replace({...})`` returns a new Config.
    Derived quantities (``psi_f_Wb``, ``n_cogging``, sampling periods) are properties.
    """

    def __init__(self, values: dict[str, Any] | None = None, _base: dict[str, Any] | None = None):
        merged = dict(_base) if _base is not None else {f.name: f.default for f in SCHEMA}
        legacy, cells = {}, {}
        for key in values or {}:
            if key in _LEGACY and key.split(".")[0] in (values or {}):
                table = key.split(".")[0]
                raise ConfigError(f"{key} and {table} are both given: expected one of them (write [[{table}]] rows)")
        for key, value in (values or {}).items():
            if key in _LEGACY:
                legacy[key] = value
                continue
            cell = _CELL.fullmatch(key)
            if cell and cell[1] in _BY_NAME and _BY_NAME[cell[1]].kind == "table":
                cells[key] = (cell[1], int(cell[2]), cell[3], value)
                continue
            if key in _REMOVED:
                raise ConfigError(f"{key} is no longer a key: {_REMOVED[key]}")
            if key not in _BY_NAME:
                raise ConfigError(f"unknown configuration key {key!r}{_suggest(key)}")
            merged[key] = _BY_NAME[key].check(value)
        if legacy:
            _apply_legacy(merged, legacy)
        if cells:
            _set_cells(merged, cells)
        self._values = merged
        self._check_consistency()

    def __getitem__(self, key: str) -> Any:
        if key not in self._values:
            raise KeyError(f"unknown configuration key {key!r}{_suggest(key)}")
        return self._values[key]

    def as_dict(self) -> dict[str, Any]:
        return dict(self._values)

    def replace(self, values: dict[str, Any]) -> "Config":
        """A new Config: ``values`` over these (a table given replaces its rows as a whole)."""
        return Config(values, _base=self._values)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Config) and other._values == self._values

    def __repr__(self) -> str:
        changed = {k: v for k, v in self._values.items() if v != _BY_NAME[k].default}
        return f"Config({changed})"

    # --- derived quantities --------------------------------------------------------------------
    @property
    def psi_f_Wb(self) -> float:
        """PM flux linkage psi_f = K_T / (1.5 p) [Wb]."""
        return self["motor.K_T_Nm_per_A"] / (1.5 * self["motor.pole_pairs"])

    @property
    def n_cogging(self) -> int:
        """Nco, cogging periods per mechanical turn: ``disturbance.cogging_order``, or when that is 0
        lcm(2p, slots)."""
        return self["disturbance.cogging_order"] or math.lcm(2 * self["motor.pole_pairs"], self["motor.slots"])

    @property
    def rotor_torques(self) -> tuple[Row, ...]:
        """Every periodic torque at an order of the rotor angle, rows of ``order``, ``JrAr_kgm2``,
        ``T_Nm``, ``phase_rad`` (the torque is ``-(JrAr Omega^2 + T) sin(order phi_r + phase)``): first
        the unbalance of eq. (4) from ``rotor.JrAr_kgm2`` and ``rotor.phase_rad``, then the
        ``rotor_torque`` rows. Switched off with ``disturbance.gyro`` this is still the list."""
        first = Row({"order": 1, "JrAr_kgm2": self["rotor.JrAr_kgm2"], "T_Nm": 0.0,
                     "phase_rad": self["rotor.phase_rad"]})
        return (first,) + tuple(self["rotor_torque"])

    def disturbance_orders(self) -> tuple[list[int], list[int]]:
        """The multiples of the gimbal angle theta and of the rotor angle phi_r at which the
        configured disturbances are periodic: the enabled rows with a non-zero amplitude, cogging
        ``n Nco``, flux ``k p`` (electrical order k), load ``m``; the rotor torques ``m`` (the
        unbalance: 1); each sorted, without repeats."""
        p, theta, rotor = self["motor.pole_pairs"], set(), set()
        if self["disturbance.cogging"]:
            theta |= {r["n"] * self.n_cogging for r in self["cogging"] if r["T_Nm"]}
        if self["disturbance.flux"]:
            theta |= {r["order"] * p for r in self["flux"] if r["psi_d_Wb"] or r["psi_q_Wb"]}
        if self["disturbance.load"]:
            theta |= {r["order"] for r in self["load"] if r["T_Nm"]}
        if self["disturbance.gyro"]:
            rotor |= {r["order"] for r in self.rotor_torques if r["JrAr_kgm2"] or r["T_Nm"]}
        return sorted(theta), sorted(rotor)

    @property
    def T_current_s(self) -> float:
        """Current-loop sampling period [s]."""
        return 1.0 / self["sampling.f_current_Hz"]

    @property
    def speed_divider(self) -> int:
        """Current-loop ticks per speed-loop sample."""
        return round(self["sampling.f_current_Hz"] / self["sampling.f_speed_Hz"])

    @property
    def T_speed_s(self) -> float:
        """Speed-loop sampling period [s]."""
        return self.speed_divider * self.T_current_s

    def _check_consistency(self) -> None:
        f_i, f_v = self["sampling.f_current_Hz"], self["sampling.f_speed_Hz"]
        ratio = f_i / f_v
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ConfigError(
                f"sampling.f_speed_Hz = {f_v:g} is invalid: expected a number that divides "
                f"sampling.f_current_Hz = {f_i:g} (e.g. {f_i / 20:g})")
        tau_e = min(self["motor.L_d_H"], self["motor.L_q_H"]) / self["motor.R_s_ohm"]
        step = self.T_current_s / self["sampling.rk4_substeps"]
        if step > tau_e:  # RK4 is accurate for h/tau well below 1 and unstable above 2.8
            raise ConfigError(
                f"sampling.f_current_Hz = {f_i:g} with sampling.rk4_substeps = {self['sampling.rk4_substeps']} "
                f"is invalid: the plant step {step:.3g} s must not exceed the electrical time constant "
                f"L/R = {tau_e:.3g} s (raise sampling.rk4_substeps to at least {math.ceil(self.T_current_s / tau_e)})")
        if self["sampling.speed_delay_ticks"] > self.speed_divider:
            raise ConfigError(
                f"sampling.speed_delay_ticks = {self['sampling.speed_delay_ticks']} is invalid: "
                f"expected an integer in [0, {self.speed_divider}] (one speed period)")
        n_ff = len(self["ff.table_A"])
        if n_ff and (n_ff < 4 or n_ff & (n_ff - 1)):
            raise ConfigError(f"ff.table_A has {n_ff} entries: expected a power of two in [4, 256] (or none)")
        for key in ("rc.bins", "rc.rotor_bins"):
            n = self[key]
            if n & (n - 1):
                raise ConfigError(f"{key} = {n} is invalid: expected a power of two in [4, 512] (4, 8, ..., 512)")
        if self["mprc.fade_high_rad_s"] <= self["mprc.fade_low_rad_s"]:
            raise ConfigError(
                f"mprc.fade_high_rad_s = {self['mprc.fade_high_rad_s']:g} is invalid: expected a number "
                f"above mprc.fade_low_rad_s = {self['mprc.fade_low_rad_s']:g}")
        p = self["motor.pole_pairs"]
        for i, d in enumerate(bank(self), start=1):
            if d.low_speed != "none" and d.fade_high_rad_s <= d.fade_low_rad_s:
                raise ConfigError(f"resonator[{i}].fade_high_rad_s = {d.fade_high_rad_s:g} is invalid: expected "
                                  f"a number above its fade_low_rad_s = {d.fade_low_rad_s:g}")
            if d.multiple(p) > 1_000_000:
                raise ConfigError(f"resonator[{i}].order = {d.order} is invalid: with motor.pole_pairs = {p} its "
                                  f"electrical order is {d.multiple(p)} times the gimbal speed, expected at most 1e6")


_BANK_HINT = ("the resonators are the [[resonator]] rows (`mprc params` lists them; the paper's are "
              "current_elec_6, current_elec_12, speed_mech_60, speed_ext_1)")
#: keys of the previous version's fixed resonators, and what to write instead
_REMOVED = {
    "mprc.current_q": f"{_BANK_HINT}; give each current row its axes, e.g. --set resonator[1].axes=d",
    "mprc.current_d": f"{_BANK_HINT}; give each current row its axes, e.g. --set resonator[1].axes=q",
    "mprc.current_12p": f"{_BANK_HINT}; leave the row out, or silence it: --set resonator[2].gain=0",
    "mprc.speed_60": f"{_BANK_HINT}; leave the row out, or silence it: --set resonator[3].gain=0",
    "mprc.speed_rotor": f"{_BANK_HINT}; leave the row out, or silence it: --set resonator[4].gain=0",
}

#: ``name[i].column`` of a table cell (``--set flux[1].psi_d_Wb=1e-3``), rows counted from 1
_CELL = re.compile(r"([a-z_]+)\[(\d+)\]\.([A-Za-z_0-9]+)")

#: keys of the previous version's disturbances (one scalar or list per key), which still load:
#: `_apply_legacy` writes them into the tables
_LEGACY = ("cogging.T_Nm", "cogging.phase_rad", "flux.psi_d6_Wb", "flux.psi_q6_Wb", "flux.psi_d12_Wb",
           "flux.psi_q12_Wb")


def _apply_legacy(merged: dict[str, Any], legacy: dict[str, Any]) -> None:
    """The previous version's keys onto the tables in ``merged``: ``cogging.T_Nm = [T1, T2, ...]``
    (with ``cogging.phase_rad``) are the cogging rows n = 1, 2, ...; ``flux.psi_d6_Wb`` is the
    ``psi_d_Wb`` of the flux row of order 6 (added when there is none), and so on."""
    old = {r["n"]: r for r in merged["cogging"]}
    amplitudes = legacy.get("cogging.T_Nm")
    phases = legacy.get("cogging.phase_rad")
    if amplitudes is not None or phases is not None:
        lists = {}
        for key, value in (("cogging.T_Nm", amplitudes), ("cogging.phase_rad", phases)):
            if value is None:
                continue
            if isinstance(value, str):
                value = [v for v in value.strip("[] ").split(",") if v.strip()]
            if not isinstance(value, (list, tuple)):
                raise ConfigError(f"{key} = {value!r} is invalid: expected a list of numbers (better: write "
                                  f"[[cogging]] rows of n, T_Nm, phase_rad)")
            lists[key] = list(value)
        if amplitudes is None:
            lists["cogging.T_Nm"] = [old[n]["T_Nm"] if n in old else 0.0 for n in range(1, len(phases) + 1)]
        T = lists["cogging.T_Nm"]
        ph = lists.get("cogging.phase_rad") or []
        if ph and len(ph) != len(T):
            raise ConfigError(f"cogging.phase_rad = {ph} is invalid: expected as many entries as cogging.T_Nm "
                              f"({len(T)}) or none (better: write [[cogging]] rows of n, T_Nm, phase_rad)")
        rows = [{"n": n, "T_Nm": t, "phase_rad": ph[n - 1] if ph else old[n]["phase_rad"] if n in old else 0.0}
                for n, t in enumerate(T, start=1)]
        merged["cogging"] = _BY_NAME["cogging"].check(rows)
    rows = [dict(r) for r in merged["flux"]]
    changed = False
    for k in (6, 12):
        for axis in ("d", "q"):
            key = f"flux.psi_{axis}{k}_Wb"
            if key not in legacy:
                continue
            value = legacy[key]
            try:
                value = _BY_NAME["flux"].columns[1].check(value)
            except ConfigError:
                raise ConfigError(f"{key} = {value!r} is invalid: expected a number in [-1, 1] (better: write "
                                  f"a [[flux]] row with order = {k}, psi_{axis}_Wb = ...)") from None
            row = next((r for r in rows if r["order"] == k), None)
            if row is None:
                row = {"order": k, "psi_d_Wb": 0.0, "psi_q_Wb": 0.0}
                rows.append(row)
            row[f"psi_{axis}_Wb"] = value
            changed = True
    if changed:
        merged["flux"] = _BY_NAME["flux"].check(rows)


def _set_cells(merged: dict[str, Any], cells: dict[str, tuple[str, int, str, Any]]) -> None:
    """``name[index].column = value`` cells into the tables of ``merged`` (rows counted from 1; an
    index past the last row adds rows), each table checked once all its cells are in."""
    tables: dict[str, list[dict[str, Any]]] = {}
    for key, (name, index, column, value) in cells.items():
        rows = tables.setdefault(name, [dict(r) for r in merged[name]])
        field = _BY_NAME[name]
        if not 1 <= index <= field.max_len:
            raise ConfigError(f"{key} is invalid: expected a row from 1 to {field.max_len} (rows are "
                              f"counted from 1; {name} has {len(merged[name])})")
        while len(rows) < index:
            rows.append({})
        rows[index - 1][column] = value
    for name, rows in tables.items():
        merged[name] = _BY_NAME[name].check(rows)


def _suggest(key: str) -> str:
    import difflib

    close = difflib.get_close_matches(key, _BY_NAME, n=1)
    return f" (did you mean {close[0]!r}? `mprc params` lists all keys)" if close else \
        " (`mprc params` lists all keys)"


PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    # the paper's gains made safe for the 1 kHz discrete speed loop: eps_Omega = 0.6 is
    # marginal at 10000 rpm (twice it diverges) and unstable with schedule (36) for Omega from
    # 910 to about 955 rad/s; 0.2 keeps the whole envelope stable, with a gain margin of about 4
    "corrected": {"mprc.eps_Omega": 0.2},
    "ideal": {
        "disturbance.friction": False,
    },
    # the paper's sensors (16-bit ADC, 20-bit resolver) and a resolver-to-digital tracking
    # observer: at 6000 rad/s it leaves a 15 degree speed-loop margin and differentiates the
    # resolver's 6 urad steps into a few mrad/s of speed noise (faster: more noise, slower: less
    # margin). A 48 V bus: the experiment's 60 omega ripple (Table 3) takes about 2.1 N m of
    # cogging, whose cancelling current needs about 14 V of R i alone; a 28 V bus (16.2 V in dq)
    # would saturate the inverter 14% of the time, which the paper's waveforms do not show.
    "realistic": {
        "inverter.V_dc_V": 48.0,
        "mprc.eps_Omega": 0.2,
        "sensors.current_quantization": True,
        "sensors.resolver_quantization": True,
        "sensors.speed_chain": "tracking_observer",
        "sensors.observer_bandwidth_rad_s": 6000.0,
    },
    # a second built-in servo: a 10-pole, 12-slot direct-drive gimbal motor (p = 5, Nco = lcm(10, 12) = 60),
    # its electrical values assumed (a motor of the paper's size and torque constant), the paper's
    # gimbal and rotor; cogging at 60 omega, flux harmonics at the 6th and 12th electrical orders (30 and
    # 60 omega), and a bank for them: speed resonators at 30 and 60 omega and at Omega, current
    # resonators at the 6th and 12th electrical orders, every phase from the automatic synthesis
    "gimbal-12s10p": {
        "motor.pole_pairs": 5, "motor.slots": 12, "mprc.eps_Omega": 0.2,
        "resonator": [
            {"loop": "current", "angle": "electrical", "order": 6, "schedule": "auto"},
            {"loop": "current", "angle": "electrical", "order": 12, "schedule": "auto"},
            {"loop": "speed", "angle": "mechanical", "order": 30, "schedule": "auto"},
            {"loop": "speed", "angle": "mechanical", "order": 60, "schedule": "auto"},
            {"loop": "speed", "angle": "external", "order": 1, "schedule": "auto"},
        ],
    },
}


#: the preset every command and API uses when none is named: the paper's servo with the gain
#: that `mprc design` finds stable over the whole envelope (tests/test_presets.py checks it)
DEFAULT_PRESET = "corrected"


def preset(name: str) -> Config:
    """The built-in configuration ``name`` (one of PRESETS)."""
    if name not in PRESETS:
        raise ConfigError(f"preset = {name!r} is invalid: expected one of {', '.join(PRESETS)}")
    return Config(PRESETS[name])


def load_config(path: str | Path, base: Config | None = None) -> Config:
    """Read a TOML file of ``[section] symbol_unit = value`` tables and ``[[name]]`` rows over ``base``
    (default: the ``DEFAULT_PRESET``). A table given replaces the base's rows as a whole. The
    previous version's ``[cogging] T_Nm, phase_rad`` and ``[flux] psi_d6_Wb, ...`` still load (into
    the rows: `_apply_legacy`)."""
    data = read_toml(path, "config")
    flat: dict[str, Any] = {}
    data.pop("schedules", None)  # phase schedules: mprc.schedules.load_schedules reads them
    data.pop("design", None)  # the design's record: mprc.schedules.load_design_record reads it
    for section, table in data.items():
        field = _BY_NAME.get(section)
        if field is not None and field.kind == "table" and not isinstance(table, dict):
            flat[section] = table  # [[section]] rows
            continue
        if not isinstance(table, dict):
            raise ConfigError(f"config file {str(path)!r}: top-level key {section!r} must be a [table]")
        if field is not None:  # [cogging] / [flux] of the previous version
            for key in table:
                if f"{section}.{key}" not in _LEGACY:
                    now = " now" if f"{section}.{key}".split(".")[0] in ("cogging", "flux") else ""
                    raise ConfigError(f"config file {str(path)!r}: {section}.{key} is unknown: {section} is{now} "
                                      f"a list of [[{section}]] rows with keys "
                                      f"{', '.join(c.name for c in field.columns)}")
        for key, value in table.items():
            flat[f"{section}.{key}"] = value
    return (base or preset(DEFAULT_PRESET)).replace(flat)


def save_config(config: Config, path: str | Path) -> None:
    """Write ``config`` as TOML, one table per section (complete or not at all: through a
    temporary file in the same folder, renamed)."""
    tables: dict[str, dict[str, Any]] = {}
    empty, rows = {}, []
    for key, value in config.as_dict().items():
        if _BY_NAME[key].kind == "table":  # [[key]] rows at the end; `key = []` at the top when none
            if value:
                rows += [f"\n[[{key}]]\n" + tomli_w.dumps({k: v for k, v in row.items() if v is not None})
                         for row in value]  # an optional column left out is left out
            else:
                empty[key] = []
            continue
        section, name = key.split(".", 1)
        tables.setdefault(section, {})[name] = value
    text = (tomli_w.dumps(empty) + "\n" if empty else "") + tomli_w.dumps(tables) + "".join(rows)
    write_text_atomic(path, text)


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["a.b=1", ...]`` from ``--set`` into a dict; values are checked by Config."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r} is invalid: expected KEY=VALUE")
        out[key.strip()] = value.strip()
    return out


__all__ += ["save_config", "parse_overrides", "SPEED_CHAINS", "DEFAULT_PRESET", "Row"]
