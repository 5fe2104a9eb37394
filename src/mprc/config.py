"""Parameter schema, the built-in presets, and TOML load/save for the gimbal servo.

Every field is declared once here, with its unit, default (the ``paper`` preset), valid
range and meaning. Names are ``section.symbol_unit`` and every value is SI.

The ``paper`` preset holds Tables 1 and 2 of Cui et al., Energies 2018, 11, 32. Values the
paper does not give are marked *assumed*; the disturbance amplitudes are *calibrated*: they
are the torques that make the paper's PI-only simulation ripple come out of this model
(see ``calibration`` for the procedure, which inverts the predicted PI amplitudes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import tomli_w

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
    kind : one of ``float``, ``int``, ``bool``, ``choice``, ``floats`` (a list of floats)
    lo, hi : float - inclusive valid range for numbers (list entries too)
    doc : str - meaning, unit and source
    choices : tuple of str - for ``choice`` fields
    max_len : int - for ``floats`` fields
    lo_open : bool - True when ``lo`` itself is not allowed (a strictly positive quantity)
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

    def range_text(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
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
        if self.kind == "floats":
            if isinstance(value, str):
                value = [v for v in value.strip("[] ").split(",") if v.strip()]
            if not isinstance(value, (list, tuple)) or len(value) > self.max_len:
                raise bad
            return [self._number(v, bad, as_int=False) for v in value]
        return self._number(value, bad, as_int=self.kind == "int")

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


def _f(name, default, doc, lo=-math.inf, hi=math.inf, lo_open=False):
    return Field(name, default, "float", doc, lo, hi, lo_open=lo_open)


def _i(name, default, doc, lo, hi):
    return Field(name, default, "int", doc, lo, hi)


def _b(name, default, doc):
    return Field(name, default, "bool", doc)


def _c(name, default, doc, choices):
    return Field(name, default, "choice", doc, choices=tuple(choices))


def _l(name, default, doc, lo, hi, max_len):
    return Field(name, list(default), "floats", doc, lo, hi, max_len=max_len)


SPEED_CHAINS = ("sample", "position_difference", "tracking_observer")
#: discretizations of the PIs C(s) = Kp + Ki/s (mprc.twin.PI_FORMS, the C enum mprc_pi_form)
PI_FORMS = ("backward", "forward", "tustin")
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
    _l("cogging.T_Nm", [1.13],
       "T_n, cogging amplitudes of sin(n Nco theta), n = 1.. [N m] (calibrated: the 60 omega "
       "torque that gives the paper's PI-only p-p 0.014 rad/s at omega = 1 rad/s)", 0, 1e3, 4),
    _l("cogging.phase_rad", [0.0], "phase of each cogging harmonic [rad]", -10, 10, 4),
    _f("flux.psi_d6_Wb", 7.3e-4, "6th harmonic of the d-axis PM flux, cos(6 theta_e) [Wb] (assumed 1% of psi_f)", -1, 1),
    _f("flux.psi_q6_Wb", 7.3e-4, "6th harmonic of the q-axis PM flux, sin(6 theta_e) [Wb] (assumed 1% of psi_f)", -1, 1),
    _f("flux.psi_d12_Wb", 3.7e-4, "12th harmonic of the d-axis PM flux, cos(12 theta_e) [Wb] (assumed 0.5%)", -1, 1),
    _f("flux.psi_q12_Wb", 3.7e-4, "12th harmonic of the q-axis PM flux, sin(12 theta_e) [Wb] (assumed 0.5%)", -1, 1),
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
    _b("disturbance.cogging", True, "cogging torque on"),
    _b("disturbance.flux", True, "flux harmonics on"),
    _b("disturbance.gyro", True, "gyro torque from the high-speed rotor's unbalance on"),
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
    _f("mprc.eps_i", 10000.0, "eps_i, gain of the current resonators [V/(A s)] (Table 2)", 0, 1e9),
    _f("mprc.eps_v", 8000.0, "eps_v, gain of the speed resonators [A/rad] (Table 2)", 0, 1e9),
    _f("mprc.eps_Omega", 0.6,
       "eps_Omega, relative gain of the rotor-speed resonator in eq. (24), which runs at "
       "eps_v eps_Omega (Table 2)", 0, 1e3),
    _b("mprc.current_q", True, "current resonators on the q axis"),
    _b("mprc.current_d", True, "current resonators on the d axis"),
    _b("mprc.current_12p", True, "the 12p omega current resonator (else only 6p omega)"),
    _b("mprc.speed_60", True, "the 6p omega (60 omega) speed resonator"),
    _b("mprc.speed_rotor", True, "the rotor-speed (Omega) speed resonator"),
    _f("mprc.fade_low_rad_s", 0.08,
       "below this |omega| the gimbal-speed resonators stop adapting (the paper's 0.1 rad/s rule, "
       "with a band up to mprc.fade_high_rad_s instead of a hard switch): the current resonators "
       "fade out (input and output weighted by the fade) and are cleared; the 6p omega speed "
       "resonator hands over instead, only its input fades, and below this speed its phasor is "
       "held, turning with the signed gimbal angle and decaying with mprc.hold_decay_s [rad/s]", 0, 100),
    _f("mprc.fade_high_rad_s", 0.1, "above this |omega| the gimbal-speed resonators run fully [rad/s]", 0, 100),
    _f("mprc.hold_decay_s", 5.0,
       "time constant tau of the held 6p omega speed phasor below mprc.fade_low_rad_s: the "
       "cancelling current it keeps giving (as a function of the gimbal angle) decays as "
       "exp(-t/tau), so that a phasor held for long is forgotten [s]", 0, 1e9, lo_open=True),
)

_BY_NAME = {f.name: f for f in SCHEMA}


class Config:
    """A validated set of parameter values, keyed by dotted field name.

    ``cfg["motor.R_s_ohm"]`` reads a value; ``cfg.replace({...})`` returns a new Config.
    Derived quantities (``psi_f_Wb``, ``n_cogging``, sampling periods) are properties.
    """

    def __init__(self, values: dict[str, Any] | None = None):
        merged = {f.name: f.default for f in SCHEMA}
        for key, value in (values or {}).items():
            if key not in _BY_NAME:
                raise ConfigError(f"unknown configuration key {key!r}{_suggest(key)}")
            merged[key] = _BY_NAME[key].check(value)
        self._values = merged
        self._check_consistency()

    def __getitem__(self, key: str) -> Any:
        if key not in self._values:
            raise KeyError(f"unknown configuration key {key!r}{_suggest(key)}")
        return self._values[key]

    def as_dict(self) -> dict[str, Any]:
        return dict(self._values)

    def replace(self, values: dict[str, Any]) -> "Config":
        return Config({**self._values, **values})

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
        """Nco = lcm(2p, slots): cogging periods per mechanical turn."""
        return math.lcm(2 * self["motor.pole_pairs"], self["motor.slots"])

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
        if self["mprc.fade_high_rad_s"] <= self["mprc.fade_low_rad_s"]:
            raise ConfigError(
                f"mprc.fade_high_rad_s = {self['mprc.fade_high_rad_s']:g} is invalid: expected a number "
                f"above mprc.fade_low_rad_s = {self['mprc.fade_low_rad_s']:g}")
        if len(self["cogging.phase_rad"]) not in (0, len(self["cogging.T_Nm"])):
            raise ConfigError(
                f"cogging.phase_rad = {self['cogging.phase_rad']} is invalid: expected as many "
                f"entries as cogging.T_Nm ({len(self['cogging.T_Nm'])}) or none")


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
    """Read a TOML file of ``[section] symbol_unit = value`` tables over ``base`` (default: the
    ``DEFAULT_PRESET``)."""
    data = read_toml(path, "config")
    flat: dict[str, Any] = {}
    data.pop("schedules", None)  # phase schedules: mprc.schedules.load_schedules reads them
    data.pop("design", None)  # the design's record: mprc.schedules.load_design_record reads it
    for section, table in data.items():
        if not isinstance(table, dict):
            raise ConfigError(f"config file {str(path)!r}: top-level key {section!r} must be a [table]")
        for key, value in table.items():
            flat[f"{section}.{key}"] = value
    return (base or preset(DEFAULT_PRESET)).replace(flat)


def save_config(config: Config, path: str | Path) -> None:
    """Write ``config`` as TOML, one table per section (complete or not at all: through a
    temporary file in the same folder, renamed)."""
    tables: dict[str, dict[str, Any]] = {}
    for key, value in config.as_dict().items():
        section, name = key.split(".", 1)
        tables.setdefault(section, {})[name] = value
    write_text_atomic(path, tomli_w.dumps(tables))


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """``["a.b=1", ...]`` from ``--set`` into a dict; values are checked by Config."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r} is invalid: expected KEY=VALUE")
        out[key.strip()] = value.strip()
    return out


__all__ += ["save_config", "parse_overrides", "SPEED_CHAINS", "PI_FORMS", "DEFAULT_PRESET"]
