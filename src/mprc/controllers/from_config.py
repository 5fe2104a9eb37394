"""From a configuration to the controller's parameters (`mprc.controllers.params.ServoParams`)."""

from __future__ import annotations

import dataclasses
import math

from mprc.config import Config, ConfigError
from mprc.config.bank import bank
from mprc.config.capacities import ESO_HARMONICS_MAX
from mprc.config.schedules import Schedule
from mprc.controllers.methods import method as registered
from mprc.controllers.params import EsoParams, FfDef, RcDef, ServoParams
from mprc.controllers.schedule_choice import method_schedules, resolve_schedules

__all__ = [
    "controller_params",
    "v_max_V",
    "rc_defs",
    "ff_def",
    "eso_b0",
    "eso_harmonics",
    "eso_harmonic_bandwidth",
    "eso_params",
    "eso_speed_gains",
]


def rc_defs(cfg: Config) -> tuple[RcDef, ...]:
    """The repetitive controllers of ``cfg``'s ``rc.*`` fields: on the mechanical angle at order
    rc.order (0: the cogging order Nco) with rc.bins bins, and/or on the rotor angle (order 1)
    with rc.rotor_bins, as rc.angle says."""
    which = cfg["rc.angle"]
    rows = []
    if which in ("mechanical", "both"):
        rows.append(
            RcDef(
                "mechanical",
                cfg["rc.order"] or int(cfg.n_cogging),
                cfg["rc.bins"],
                cfg["rc.gain"],
                cfg["rc.q"],
                cfg["rc.lead_samples"],
            )
        )
    if which in ("external", "both"):
        rows.append(
            RcDef(
                "external", 1, cfg["rc.rotor_bins"], cfg["rc.gain"], cfg["rc.q"], cfg["rc.rotor_lead_samples"]
            )
        )
    return tuple(rows)


def ff_def(cfg: Config) -> FfDef:
    """The feedforward table of ``cfg``'s ``ff.table_A`` over one period of ``ff.order`` theta_m
    (0: the cogging order Nco); ConfigError when it is empty (`mprc calibrate` writes it)."""
    table = tuple(float(v) for v in cfg["ff.table_A"])
    if not table:
        raise ConfigError(
            "ff.table_A = [] is invalid: expected the table of a calibration (mprc calibrate "
            "--save FILE, then --config FILE)"
        )
    return FfDef(cfg["ff.order"] or int(cfg.n_cogging), table)


def v_max_V(cfg: Config) -> float:
    """Largest |u_dq| of the average-value inverter, V_dc/sqrt(3) [V]; 0 when unlimited."""
    return cfg["inverter.V_dc_V"] / math.sqrt(3.0) if cfg["inverter.limit"] else 0.0


def eso_b0(cfg: Config) -> float:
    """b0 = K_T / J of the ESO's model [rad/s^2 per A]."""
    return cfg["motor.K_T_Nm_per_A"] / cfg["gimbal.J_kgm2"]


def eso_harmonics(cfg: Config) -> tuple[tuple[str, int], ...]:
    """The observer's harmonics as (angle, order) pairs (`mprc.controllers.params.EsoParams`): ``eso.harmonics`` none
    (empty), bank (each distinct frequency of the bank's speed-loop rows: an electrical row at order p
    mechanical) or orders (``eso.mechanical_orders``, then ``eso.external_orders``). ConfigError when the
    bank gives more than the C capacity."""
    which = cfg["eso.harmonics"]
    if which == "none":
        return ()
    if which == "orders":
        return tuple(("mechanical", int(v)) for v in cfg["eso.mechanical_orders"]) + tuple(
            ("external", int(v)) for v in cfg["eso.external_orders"]
        )
    out = []
    for d in bank(cfg):
        if d.loop == "speed":
            h = ("external", d.order) if d.external else ("mechanical", d.multiple(cfg["motor.pole_pairs"]))
            if h not in out:
                out.append(h)
    if len(out) > ESO_HARMONICS_MAX:
        raise ConfigError(
            f"eso.harmonics = 'bank' is invalid: the bank has {len(out)} speed-loop frequencies, "
            f"expected at most {ESO_HARMONICS_MAX} (the C core's capacity; eso.harmonics = orders "
            f"chooses them)"
        )
    return tuple(out)


def eso_harmonic_bandwidth(cfg: Config) -> float:
    """w_h [rad/s]: ``eso.harmonic_bandwidth_rad_s``, or w_o / 25 when it is 0 (100 rad/s by default).

    The choice, with the bank's two terms at omega 1 rad/s on the discrete loop (phase margin at 6000 /
    10000 rpm, gain margin at 10000) and case 4 in the simulator (largest error; PI 0.022 rad/s), measured:
    w_h = 50: 36.1 / 38.8 deg, 6.2 dB, case 4 a limit cycle of 18 rad/s; 75: 32.9 / 34.8 deg, 6.7 dB, 0.43;
    100: 29.9 / 33.7 deg, 7.4 dB, 0.11; 150: 24.9 / 33.7 deg, 9.4 dB, 0.078; 250: 17.4 / 29.7 deg, 22 dB,
    0.058. The rotor term, near the ADRC loop's 1143 rad/s crossover, flattens the loop gain below it
    (README, the alternatives); slower terms keep the phase margin but case 4 diverges."""
    return cfg["eso.harmonic_bandwidth_rad_s"] or cfg["eso.bandwidth_rad_s"] / 25.0


def eso_params(cfg: Config) -> EsoParams:
    """The observer of ``cfg`` (`mprc.controllers.params.EsoParams`): w_o, b0 = K_T / J, the ADRC gain w_c / b0
    (0 with ``eso.controller_bandwidth_rad_s`` = 0: beside the PI), the harmonics (`eso_harmonics`)."""
    b0 = eso_b0(cfg)
    return EsoParams(
        1,
        cfg["eso.bandwidth_rad_s"],
        b0,
        cfg["eso.controller_bandwidth_rad_s"] / b0,
        eso_harmonics(cfg),
        eso_harmonic_bandwidth(cfg),
        cfg["eso.harmonic_min_rad_s"],
    )


def eso_speed_gains(cfg: Config) -> tuple[float, float]:
    """(K_vp [A s/rad], K_vi [A/rad]) of the speed controller beside the ESO: with
    ``eso.controller_bandwidth_rad_s`` = w_c > 0 the ADRC law u = (w_c e - z2) / b0 (Gao 2003, the
    error e = omega_ref - omega_m), i.e. (w_c / b0, 0); with 0 the configured speed PI."""
    w_c = cfg["eso.controller_bandwidth_rad_s"]
    if w_c > 0.0:
        return w_c / eso_b0(cfg), 0.0
    return cfg["speed.K_p_As_per_rad"], cfg["speed.K_i_A_per_rad"]


def controller_params(
    cfg: Config, schedules: dict[str, Schedule] | None = None, method: str = "mprc"
) -> ServoParams:
    """The servo controller's parameters (gains, limits, the resonator bank and its schedules) from ``cfg``;
    ``schedules`` as `mprc.controllers.schedule_choice.resolve_schedules` takes them (an ``auto`` row's
    among them: `mprc.analysis.schedule_resolution.choose_schedules`). ``method`` (a method of the registry,
    `mprc.controllers.methods`): the parameters of each of its parts, the PI cascade's alone for none:
    ``bank`` the resonator bank (its schedules resolved only then, and theta = 0 at every speed for a method
    of ``phase`` zero: `method_schedules`), ``eso`` the disturbance observer (b0 = K_T / J of ``cfg``),
    ``rc`` the repetitive controllers (`rc_defs`), ``ff`` the calibrated feedforward table (`ff_def`)."""
    m = registered(method)
    with_bank = m.uses_bank
    base = ServoParams(
        ts_current_s=cfg.T_current_s,
        ts_speed_s=cfg.T_speed_s,
        kp_current_V_per_A=cfg["current.K_p_V_per_A"],
        ki_current_V_per_As=cfg["current.K_i_V_per_As"],
        kp_speed_As_per_rad=cfg["speed.K_p_As_per_rad"],
        ki_speed_A_per_rad=cfg["speed.K_i_A_per_rad"],
        v_max_V=v_max_V(cfg),
        iq_max_A=cfg["speed.i_q_max_A"],
        pole_pairs=float(cfg["motor.pole_pairs"]),
        hold_decay_s=cfg["mprc.hold_decay_s"],
        resonators=bank(cfg) if with_bank else (),
        schedules=resolve_schedules(cfg, method_schedules(cfg, m, schedules)) if with_bank else {},
        current_form=cfg["current.form"],
        speed_form=cfg["speed.form"],
    )
    parts = {}
    if "ff" in m.parts:
        parts["ff"] = ff_def(cfg)
    if "eso" in m.parts:  # the PI as configured until the switch-on, then the ESO's law
        parts["eso"] = eso_params(cfg)
    if "rc" in m.parts:
        parts["rc"] = rc_defs(cfg)
    return dataclasses.replace(base, **parts) if parts else base
