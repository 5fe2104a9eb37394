"""From a Config to the C kernel's structs, and a whole run of the kernel with no Python per tick."""

from __future__ import annotations

import ctypes as C
import dataclasses
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mprc.sim.binding import (BANK_CODES, N_CH, PI_FORM_CODES, SPEED_CHAIN_CODES, WINDOW_STATS, PlantParams, PlantState, core)
from mprc.config.capacities import SCHEDULE_MAX
from mprc.config.bank import AXES, bank, resolve_name
from mprc.sim.binding import STATUS as _C_STATUS
from mprc.config import Config, ConfigError
from mprc.config.capacities import ESO_HARMONICS_MAX
from mprc.errors import InputError
from mprc.interrupts import active_interrupt_flag
from mprc.sim.recording import Recorder
from mprc.sim.scenario import METHODS, Scenario, runs_bank
from mprc.config.schedules import Schedule, paper_schedule
from mprc.sim.twin import EsoParams, FfDef, RcDef, ServoParams
from mprc.sim.verdict import Windows

__all__ = ["schedule_sources", "plant_params", "controller_params", "c_servo_params", "sim_config", "steady_state", "start_state",
           "rejected", "run_kernel", "KernelRun", "paper_schedules", "resolve_schedules", "Sink", "WINDOW_SPEED_PERIODS",
           "WINDOWS_PER_CALL",
           "eso_b0", "eso_speed_gains", "eso_params", "eso_harmonics", "eso_harmonic_bandwidth"]

#: C status codes (mprc_status) and what they mean (declared in mprc.sim.binding, checked against C at load)
STATUS = {code: text for code, (_, text) in _C_STATUS.items()}


def paper_schedules(cfg: Config) -> dict[str, Schedule]:
    """The paper's schedules (34)-(36) for every resonator of the bank, by name."""
    return {d.name: paper_schedule(d, cfg["motor.pole_pairs"]) for d in bank(cfg)}


def resolve_schedules(cfg: Config, schedules: dict[str, Schedule] | None = None) -> dict[str, Schedule]:
    """Every resonator's schedule, by name: the one ``schedules`` gives for its name (or for the
    previous version's name of it), else its row's: ``paper``, ``auto`` (`mprc.analysis.auto_schedule.auto_schedules`,
    computed once for all such rows) or the table of that name in ``schedules``."""
    defs, given = _given_by_row(cfg, schedules)
    p = cfg["motor.pole_pairs"]
    auto = None
    out = {}
    for i, d in enumerate(defs, start=1):
        choice = _choice(d, given)
        if choice == "given":
            out[d.name] = given[d.name]
        elif choice == "paper":
            out[d.name] = paper_schedule(d, p)
        elif choice == "auto":
            if auto is None:
                from mprc.analysis.auto_schedule import auto_schedules  # the synthesis: only when asked

                auto = auto_schedules(cfg)
            out[d.name] = auto[d.name]
        elif d.schedule in given:
            out[d.name] = given[d.schedule]
        else:
            have = sorted(set(given) - {e.name for e in defs})
            raise ConfigError(f"resonator[{i}].schedule = {d.schedule!r} is invalid: expected paper, auto or the "
                              f"name of a [schedules.<name>] table of the --schedule file"
                              + (f" (it has {', '.join(have)})" if have else " (none given)"))
        if len(out[d.name].frequency_rad_s) > SCHEDULE_MAX:
            raise ConfigError(f"schedule {d.name} has {len(out[d.name].frequency_rad_s)} points: "
                              f"expected at most {SCHEDULE_MAX}")
    return out


def schedule_sources(cfg: Config, schedules: dict[str, Schedule] | None, origin: str) -> dict[str, str]:
    """Where each resonator's schedule comes from (`resolve_schedules`), by name, in words:
    ``origin`` (what gave ``schedules``, e.g. ``schedule file s.toml``) for a table of ``schedules``
    under its name, ``origin [schedules.<table>]`` for the table its row names there, else
    ``paper (its row's)`` or ``auto (its row's)``."""
    defs, given = _given_by_row(cfg, schedules)
    words = {"given": origin, "paper": "paper (its row's)", "auto": "auto (its row's)"}
    return {d.name: words.get(_choice(d, given), f"{origin} [schedules.{d.schedule}]") for d in defs}


def _given_by_row(cfg: Config, schedules: dict[str, Schedule] | None):
    """The bank of ``cfg``, and ``schedules`` with the previous version's names replaced by the rows' names."""
    defs = bank(cfg)
    p = cfg["motor.pole_pairs"]
    return defs, {resolve_name(name, defs, p) or name: sched for name, sched in (schedules or {}).items()}


def _choice(d, given: dict) -> str:
    """Which schedule resonator ``d`` runs: ``given`` (the table of ``given`` under its name), its
    row's ``paper`` or ``auto``, else ``table`` (the table of ``given`` its row names)."""
    if d.name in given:
        return "given"
    return d.schedule if d.schedule in ("paper", "auto") else "table"


def plant_params(cfg: Config):
    """The C plant parameters, with the disturbances that are switched off set to zero."""
    p = PlantParams()
    flux = cfg["disturbance.flux"]
    friction = cfg["disturbance.friction"]
    p.pole_pairs = cfg["motor.pole_pairs"]
    p.R_s_ohm = cfg["motor.R_s_ohm"]
    p.L_d_H, p.L_q_H = cfg["motor.L_d_H"], cfg["motor.L_q_H"]
    p.psi_f_Wb = cfg.psi_f_Wb
    rows = cfg["flux"]
    p.n_flux = len(rows)
    for i, row in enumerate(rows):  # switched off: the rows with zero amplitudes (as before the lists)
        p.flux_order[i] = row["order"]
        p.flux_d_Wb[i] = row["psi_d_Wb"] if flux else 0.0
        p.flux_q_Wb[i] = row["psi_q_Wb"] if flux else 0.0
    p.J_kgm2 = cfg["gimbal.J_kgm2"]
    p.B_Nms_per_rad = cfg["gimbal.B_Nms_per_rad"] if friction else 0.0
    p.T_coulomb_Nm = cfg["gimbal.T_coulomb_Nm"] if friction else 0.0
    p.omega_coulomb_rad_s = cfg["gimbal.omega_coulomb_rad_s"]
    p.T_load_Nm = cfg["gimbal.T_load_Nm"]
    p.n_cogging = cfg.n_cogging
    rows = cfg["cogging"] if cfg["disturbance.cogging"] else ()
    p.n_cogging_harmonics = len(rows)
    for i, row in enumerate(rows):
        p.cogging_n[i], p.cogging_T_Nm[i], p.cogging_phase_rad[i] = row["n"], row["T_Nm"], row["phase_rad"]
    rows = cfg["load"] if cfg["disturbance.load"] else ()
    p.n_load = len(rows)
    for i, row in enumerate(rows):
        p.load_order[i], p.load_T_Nm[i], p.load_phase_rad[i] = row["order"], row["T_Nm"], row["phase_rad"]
    gyro = cfg["disturbance.gyro"]
    rows = cfg.rotor_torques  # the unbalance of eq. (4) first
    p.n_rotor_torque = len(rows)
    for i, row in enumerate(rows):
        p.rotor_torque_order[i] = row["order"]
        p.rotor_torque_JrAr_kgm2[i] = row["JrAr_kgm2"] if gyro else 0.0
        p.rotor_torque_T_Nm[i] = row["T_Nm"] if gyro else 0.0
        p.rotor_torque_phase_rad[i] = row["phase_rad"]
    return p


def rc_defs(cfg: Config) -> tuple[RcDef, ...]:
    """The repetitive controllers of ``cfg``'s ``rc.*`` fields: on the mechanical angle at order
    rc.order (0: the cogging order Nco) with rc.bins bins, and/or on the rotor angle (order 1)
    with rc.rotor_bins, as rc.angle says."""
    which = cfg["rc.angle"]
    rows = []
    if which in ("mechanical", "both"):
        rows.append(RcDef("mechanical", cfg["rc.order"] or int(cfg.n_cogging), cfg["rc.bins"], cfg["rc.gain"],
                          cfg["rc.q"], cfg["rc.lead_samples"]))
    if which in ("external", "both"):
        rows.append(RcDef("external", 1, cfg["rc.rotor_bins"], cfg["rc.gain"], cfg["rc.q"], cfg["rc.rotor_lead_samples"]))
    return tuple(rows)


def ff_def(cfg: Config) -> FfDef:
    """The feedforward table of ``cfg``'s ``ff.table_A`` over one period of ``ff.order`` theta_m
    (0: the cogging order Nco); ConfigError when it is empty (`mprc calibrate` writes it)."""
    table = tuple(float(v) for v in cfg["ff.table_A"])
    if not table:
        raise ConfigError("ff.table_A = [] is invalid: expected the table of a calibration (mprc calibrate "
                          "--save FILE, then --config FILE)")
    return FfDef(cfg["ff.order"] or int(cfg.n_cogging), table)


def v_max_V(cfg: Config) -> float:
    """Largest |u_dq| of the average-value inverter, V_dc/sqrt(3) [V]; 0 when unlimited."""
    return cfg["inverter.V_dc_V"] / math.sqrt(3.0) if cfg["inverter.limit"] else 0.0


def eso_b0(cfg: Config) -> float:
    """b0 = K_T / J of the ESO's model [rad/s^2 per A]."""
    return cfg["motor.K_T_Nm_per_A"] / cfg["gimbal.J_kgm2"]


def eso_harmonics(cfg: Config) -> tuple[tuple[str, int], ...]:
    """The observer's harmonics as (angle, order) pairs (`mprc.sim.twin.EsoParams`): ``eso.harmonics`` none
    (empty), bank (each distinct frequency of the bank's speed-loop rows: an electrical row at order p
    mechanical) or orders (``eso.mechanical_orders``, then ``eso.external_orders``). ConfigError when the
    bank gives more than the C capacity."""
    which = cfg["eso.harmonics"]
    if which == "none":
        return ()
    if which == "orders":
        return (tuple(("mechanical", int(v)) for v in cfg["eso.mechanical_orders"])
                + tuple(("external", int(v)) for v in cfg["eso.external_orders"]))
    out = []
    for d in bank(cfg):
        if d.loop == "speed":
            h = ("external", d.order) if d.external else ("mechanical", d.multiple(cfg["motor.pole_pairs"]))
            if h not in out:
                out.append(h)
    if len(out) > ESO_HARMONICS_MAX:
        raise ConfigError(f"eso.harmonics = 'bank' is invalid: the bank has {len(out)} speed-loop frequencies, "
                          f"expected at most {ESO_HARMONICS_MAX} (the C core's capacity; eso.harmonics = orders "
                          f"chooses them)")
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
    """The observer of ``cfg`` (`mprc.sim.twin.EsoParams`): w_o, b0 = K_T / J, the ADRC gain w_c / b0
    (0 with ``eso.controller_bandwidth_rad_s`` = 0: beside the PI), the harmonics (`eso_harmonics`)."""
    b0 = eso_b0(cfg)
    return EsoParams(1, cfg["eso.bandwidth_rad_s"], b0, cfg["eso.controller_bandwidth_rad_s"] / b0, eso_harmonics(cfg),
                     eso_harmonic_bandwidth(cfg), cfg["eso.harmonic_min_rad_s"])


def eso_speed_gains(cfg: Config) -> tuple[float, float]:
    """(K_vp [A s/rad], K_vi [A/rad]) of the speed controller beside the ESO: with
    ``eso.controller_bandwidth_rad_s`` = w_c > 0 the ADRC law u = (w_c e - z2) / b0 (Gao 2003, the
    error e = omega_ref - omega_m), i.e. (w_c / b0, 0); with 0 the configured speed PI."""
    w_c = cfg["eso.controller_bandwidth_rad_s"]
    if w_c > 0.0:
        return w_c / eso_b0(cfg), 0.0
    return cfg["speed.K_p_As_per_rad"], cfg["speed.K_i_A_per_rad"]


def controller_params(cfg: Config, schedules: dict[str, Schedule] | None = None, method: str = "mprc") -> ServoParams:
    """The servo controller's parameters (gains, limits, the resonator bank and its schedules) from ``cfg``;
    ``schedules`` as `resolve_schedules` takes them. ``method`` (`mprc.sim.scenario.METHODS`): ``mprc``
    the bank; ``eso`` the disturbance observer (b0 = K_T / J of ``cfg``), ``rc`` the repetitive
    controllers (`rc_defs`), ``ff`` the calibrated feedforward table (`ff_def`), each without the
    bank (its schedules are not resolved: no auto design for a method that does not run it);
    ``ff+mprc`` the bank and the table."""
    if method not in METHODS:
        raise ConfigError(f"method = {method!r} is invalid: expected one of {', '.join(METHODS)}")
    with_bank = runs_bank(method)
    base = ServoParams(
        ts_current_s=cfg.T_current_s, ts_speed_s=cfg.T_speed_s,
        kp_current_V_per_A=cfg["current.K_p_V_per_A"], ki_current_V_per_As=cfg["current.K_i_V_per_As"],
        kp_speed_As_per_rad=cfg["speed.K_p_As_per_rad"], ki_speed_A_per_rad=cfg["speed.K_i_A_per_rad"],
        v_max_V=v_max_V(cfg), iq_max_A=cfg["speed.i_q_max_A"], pole_pairs=float(cfg["motor.pole_pairs"]),
        hold_decay_s=cfg["mprc.hold_decay_s"], resonators=bank(cfg) if with_bank else (),
        schedules=resolve_schedules(cfg, schedules) if with_bank else {},
        current_form=cfg["current.form"], speed_form=cfg["speed.form"])
    if method in ("ff", "ff+mprc"):
        return dataclasses.replace(base, ff=ff_def(cfg))
    if method == "eso":  # the PI as configured until the switch-on, then the ESO's law
        return dataclasses.replace(base, eso=eso_params(cfg))
    if method == "rc":
        return dataclasses.replace(base, rc=rc_defs(cfg))
    return base


def c_servo_params(p: ServoParams, precision: str = "double"):
    """The C struct ``mprc_servo_params`` holding ``p``."""
    s = core(precision).ServoParams()
    # every scalar field of the mirror (checked against C at load) that the twin holds under the same
    # name; the forms (names -> codes) and the bank (rows -> the array) are converted below
    for name, _ in s._fields_:
        if name not in ("current_form", "speed_form", "n_resonators", "resonator", "eso", "n_rc", "rc", "ff"):
            setattr(s, name, getattr(p, name))
    s.current_form, s.speed_form = PI_FORM_CODES[p.current_form], PI_FORM_CODES[p.speed_form]
    e = p.eso
    s.eso.on, s.eso.bandwidth_rad_s, s.eso.b0_rad_s2_per_A = e.on, e.bandwidth_rad_s, e.b0_rad_s2_per_A
    s.eso.gain_As_per_rad, s.eso.n_harmonics = e.gain_As_per_rad, len(e.harmonics)
    s.eso.harmonic_bandwidth_rad_s, s.eso.harmonic_min_rad_s = e.harmonic_bandwidth_rad_s, e.harmonic_min_rad_s
    for i, (angle, order) in enumerate(e.harmonics):
        s.eso.harmonic[i].angle, s.eso.harmonic[i].order = BANK_CODES["angle"][angle], order
    s.ff.n_bins, s.ff.order = len(p.ff.table_A), p.ff.order
    for i, v in enumerate(p.ff.table_A):
        s.ff.table_A[i] = v
    s.n_rc = len(p.rc)
    for i, d in enumerate(p.rc):
        dst = s.rc[i]
        dst.angle, dst.order, dst.n_bins = BANK_CODES["angle"][d.angle], d.order, d.n_bins
        dst.gain, dst.q, dst.lead_samples = d.gain, d.q, d.lead_samples
    s.n_resonators = len(p.resonators)
    for i, d in enumerate(p.resonators):
        dst = s.resonator[i]
        dst.loop, dst.angle = BANK_CODES["loop"][d.loop], BANK_CODES["angle"][d.angle]
        dst.low_speed = BANK_CODES["low_speed"][d.low_speed]
        dst.order, dst.axes = d.order, AXES[d.axes] if d.loop == "current" else 0
        dst.gain, dst.fade_low_rad_s, dst.fade_high_rad_s = d.gain, d.fade_low_rad_s, d.fade_high_rad_s
        sched = p.schedules[d.name]
        dst.schedule.n = len(sched.frequency_rad_s)
        dst.schedule.interpolate = int(sched.interpolate)
        for j, (w, th) in enumerate(zip(sched.frequency_rad_s, sched.theta_rad)):
            dst.schedule.w_rad_s[j], dst.schedule.theta_rad[j] = w, th
    return s


def sim_config(cfg: Config, scenario: Scenario, schedules=None, precision: str = "double",
               controller: Config | None = None, servo=None):
    """The C simulation configuration for a run; the controller's parameters from ``controller``
    when given (a design on another plant than the one simulated: a sweep's mismatch), else
    from ``cfg``; or ``servo``, when given: those parameters already built (`c_servo_params`
    of the same design, schedules and method: the runs of a batch share them)."""
    k = core(precision)
    c = k.SimConfig()
    c.plant = plant_params(cfg)
    c.servo = servo if servo is not None else c_servo_params(controller_params(controller or cfg, schedules,
                                                                                 scenario.method), precision)
    c.ts_s = cfg.T_current_s
    c.speed_divider = cfg.speed_divider
    c.speed_delay_ticks = cfg["sampling.speed_delay_ticks"]
    c.rk4_substeps = cfg["sampling.rk4_substeps"]
    c.inverter_delay = cfg["inverter.delay_periods"]
    full_scale = cfg["sensors.current_range_A"]
    c.current_lsb_A = 2 * full_scale / 2 ** cfg["sensors.current_adc_bits"] if cfg["sensors.current_quantization"] else 0.0
    c.current_range_A = full_scale
    c.resolver_lsb_rad = 2 * math.pi / 2 ** cfg["sensors.resolver_bits"] if cfg["sensors.resolver_quantization"] else 0.0
    c.speed_chain = SPEED_CHAIN_CODES[cfg["sensors.speed_chain"]]
    c.observer_bw_rad_s = cfg["sensors.observer_bandwidth_rad_s"]
    c.current_mprc_on_s = scenario.current_mprc_on_s
    c.speed_mprc_on_s = scenario.speed_mprc_on_s
    return c


@dataclass(frozen=True)
class SteadyState:
    """The PI loop's steady state at constant speed, used as the initial state of a run."""

    omega_rad_s: float
    i_q_A: float
    u_d_V: float
    u_q_V: float


def steady_state(cfg: Config, omega_rad_s: float) -> SteadyState:
    """Currents and voltages that hold ``omega_rad_s`` against friction and load (no ripple)."""
    friction = cfg["disturbance.friction"]
    torque = cfg["gimbal.T_load_Nm"]
    if friction:
        torque += cfg["gimbal.B_Nms_per_rad"] * omega_rad_s + cfg["gimbal.T_coulomb_Nm"] * math.tanh(
            omega_rad_s / cfg["gimbal.omega_coulomb_rad_s"])
    i_q = torque / cfg["motor.K_T_Nm_per_A"]
    we = cfg["motor.pole_pairs"] * omega_rad_s
    return SteadyState(omega_rad_s, i_q, -we * cfg["motor.L_q_H"] * i_q,
                       cfg["motor.R_s_ohm"] * i_q + we * cfg.psi_f_Wb)


@dataclass
class KernelRun:
    """Raw output of a kernel run.

    Attributes
    ----------
    data : ndarray, shape (N_CH, n)
        The records kept in memory (every ``record_every``-th tick), one row per channel of
        ``mprc.sim.binding.CHANNELS``; empty when the records went to ``sinks`` only.
    ticks_run, ticks_asked : int
        Current-loop ticks simulated, and asked for.
    fault : int
        The controller's fault bits.
    windows : Windows
        Per-stretch statistics of every tick, for the verdict (`mprc.sim.verdict`).
    interrupted : bool
        The run was stopped by Ctrl-C (SIGINT) after ``ticks_run`` ticks.
    """

    data: np.ndarray
    ticks_run: int
    ticks_asked: int
    fault: int
    windows: Windows
    interrupted: bool = False


#: the most memory the recorded channels of one run may take [bytes]
MAX_RECORD_BYTES = 4 * 2 ** 30
#: speed periods of each verdict window (50 ms at 1 kHz)
WINDOW_SPEED_PERIODS = 50
#: verdict windows per call of the C kernel from `run_kernel` (0.2 s at 1 kHz): each call costs about
#: 40 us of NumPy and ctypes, about 15 % of a run in calls of one window; a Ctrl-C waits at most one call
WINDOWS_PER_CALL = 4

#: a consumer of the run: called with the index of the block's first tick and the block of
#: every tick's records, shape (N_CH, m); the block is a view of a buffer the next call
#: overwrites, valid during the call only (copy what is kept)
Sink = Callable[[int, np.ndarray], None]


def start_state(cfg: Config, scenario: Scenario) -> tuple[int, SteadyState, PlantState]:
    """The ticks of a run, and its initial state: the PI loop's steady state at omega_ref(0)
    (`steady_state`), the plant state and the controller's preload; InputError for a run shorter
    than a speed period or a speed the limits cannot hold."""
    n = int(round(scenario.duration_s / cfg.T_current_s))
    if n < cfg.speed_divider:
        raise InputError(f"duration = {scenario.duration_s:g} s is invalid: expected at least one speed "
                         f"period, {cfg.T_speed_s:g} s")
    omega0 = float(scenario.speed_ref(np.array([0.0]))[0])
    ss = steady_state(cfg, omega0)
    vmax, u0 = v_max_V(cfg), math.hypot(ss.u_d_V, ss.u_q_V)
    if abs(ss.i_q_A) > cfg["speed.i_q_max_A"] or (vmax and u0 > vmax):
        raise InputError(f"holding omega_ref(0) = {omega0:g} rad/s takes i_q = {ss.i_q_A:.3g} A and "
                         f"|u| = {u0:.3g} V: expected at most speed.i_q_max_A = "
                         f"{cfg['speed.i_q_max_A']:g} A and V_dc/sqrt(3) = {vmax:.3g} V")
    return n, ss, PlantState(0.0, ss.i_q_A, ss.omega_rad_s, 0.0, 0.0)


def rejected(status: int) -> ConfigError:
    """The error of a non-zero status of mprc_sim_init."""
    return ConfigError(f"the controller rejected {STATUS.get(status, 'its parameters')} (status {status})")


def run_kernel(cfg: Config, scenario: Scenario, schedules=None, precision: str = "double",
               progress: bool | None = None, sinks: Sequence[Sink] = (), keep: bool = True,
               controller: Config | None = None) -> KernelRun:
    """Run the whole closed loop in C, a few verdict windows at a time, and return the records.

    Each call of the C kernel (``mprc_sim_windows``) runs ``WINDOWS_PER_CALL`` windows of
    ``WINDOW_SPEED_PERIODS`` speed periods and records every tick into a buffer of that call:
    the windows' statistics go to the verdict, every ``scenario.record_every``-th tick is kept in
    memory (``keep``), and the whole block goes to each of ``sinks`` (streaming to disk, say). The
    inputs are sampled call by call, so memory grows only with what ``keep`` holds. Inside a
    command's `mprc.interrupts.deferred_interrupt`, Ctrl-C stops the run at the end of the call
    under way and what ran is returned with ``interrupted`` set; elsewhere it raises KeyboardInterrupt.
    ``controller``: the configuration the controller is designed from, when not ``cfg`` (`sim_config`).
    """
    k = core(precision)
    ti = cfg.T_current_s
    n, ss, x0 = start_state(cfg, scenario)
    every = scenario.record_every
    n_rec = (n + every - 1) // every if keep else 0
    if N_CH * n_rec * 8 > MAX_RECORD_BYTES:
        raise InputError(f"a {scenario.duration_s:g} s run recording every {every} tick(s) would take "
                         f"{N_CH * n_rec * 8 / 2 ** 30:.1f} GiB: expected at most {MAX_RECORD_BYTES / 2 ** 30:g} GiB "
                         f"(record fewer ticks with record_every / --record-every)")
    sim = k.new_sim()
    config = sim_config(cfg, scenario, schedules, precision, controller)
    status = k.lib.mprc_sim_init(sim, C.byref(config), C.byref(x0), ss.i_q_A, ss.u_d_V, ss.u_q_V)
    if status:
        raise rejected(status)
    kept = Recorder(n_rec, every)  # every ``every``-th tick, all channels (capacity 0 without keep)
    sinks = (kept, *sinks) if keep else tuple(sinks)
    window = WINDOW_SPEED_PERIODS * cfg.speed_divider
    call = WINDOWS_PER_CALL * window
    block = np.zeros((N_CH, call))
    stats, n_windows, windows = np.empty((WINDOWS_PER_CALL, len(WINDOW_STATS))), C.c_long(), []
    bar = _progress_bar(n, progress)
    done = 0
    # inside a command's deferred_interrupt, Ctrl-C stops the run after the call under way and what
    # ran is returned; called on its own (a script, a sweep), Ctrl-C raises KeyboardInterrupt as usual
    interrupted = active_interrupt_flag()
    try:
        while done < n and not interrupted:
            m = min(call, n - done)
            t = (done + np.arange(m + 1)) * ti
            omega_ref = np.ascontiguousarray(scenario.speed_ref(t[:m]), dtype=np.float64)
            rotor = np.ascontiguousarray(scenario.rotor_speed(t), dtype=np.float64)
            ran = k.lib.mprc_sim_windows(sim, m, omega_ref.ctypes.data, rotor.ctypes.data, window, block.ctypes.data,
                                         call, stats.ctypes.data, C.byref(n_windows))
            windows.append(stats[:n_windows.value].copy())
            rows = block[:, :ran]
            for sink in sinks:
                sink(done, rows)
            done += ran
            if bar:
                bar.update(ran)
            if ran < m:
                break
    finally:
        if bar:
            bar.close()
    fault = k.lib.mprc_sim_fault(sim)
    stats = np.concatenate(windows) if windows else np.empty((0, len(WINDOW_STATS)))
    return KernelRun(kept.data, done, n, fault, Windows(*np.ascontiguousarray(stats.T)), bool(interrupted))



def _progress_bar(n_ticks: int, progress: bool | None):
    """A tqdm bar on stderr that appears once the run has taken 2 s (None: when stderr is a terminal)."""
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=n_ticks, unit="tick", unit_scale=True, desc="simulating", leave=False, delay=2.0,
                file=sys.stderr)
