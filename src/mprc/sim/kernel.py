"""From a Config and the controller's parameters to the C kernel's structs, and a whole run of the
kernel with no Python per tick."""

from __future__ import annotations

import ctypes as C
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mprc.config import Config, ConfigError
from mprc.config.bank import AXES
from mprc.controllers.from_config import controller_params, v_max_V
from mprc.controllers.params import ServoParams
from mprc.controllers.steady_state import SteadyState, steady_state
from mprc.errors import InputError
from mprc.interrupts import active_interrupt_flag
from mprc.sim.binding import (
    BANK_CODES,
    N_CH,
    PI_FORM_CODES,
    SPEED_CHAIN_CODES,
    WINDOW_STATS,
    PlantParams,
    PlantState,
    core,
)
from mprc.sim.binding import STATUS as _C_STATUS
from mprc.excitation import INJECTION_CODES, Excitation
from mprc.sim.recording import Recorder, recorded_channels
from mprc.sim.scenario import Scenario
from mprc.sim.verdict import Windows

__all__ = [
    "plant_params",
    "c_servo_params",
    "sim_config",
    "start_state",
    "rejected",
    "run_kernel",
    "KernelRun",
    "Sink",
    "STATUS",
    "MAX_RECORD_BYTES",
    "WINDOW_SPEED_PERIODS",
    "WINDOWS_PER_CALL",
]

#: C status codes (mprc_status) and what they mean (declared in mprc.sim.binding, checked against C at load)
STATUS = {code: text for code, (_, text) in _C_STATUS.items()}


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
    s.eso.harmonic_bandwidth_rad_s, s.eso.harmonic_min_rad_s = (
        e.harmonic_bandwidth_rad_s,
        e.harmonic_min_rad_s,
    )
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


def sim_config(
    cfg: Config,
    scenario: Scenario,
    schedules=None,
    precision: str = "double",
    controller: Config | None = None,
    servo=None,
):
    """The C simulation configuration for a run; the controller's parameters from ``controller``
    when given (a design on another plant than the one simulated: a sweep's mismatch), else
    from ``cfg``; or ``servo``, when given: those parameters already built (`c_servo_params`
    of the same design, schedules and method: the runs of a batch share them)."""
    k = core(precision)
    c = k.SimConfig()
    c.plant = plant_params(cfg)
    c.servo = (
        servo
        if servo is not None
        else c_servo_params(controller_params(controller or cfg, schedules, scenario.method), precision)
    )
    c.ts_s = cfg.T_current_s
    c.speed_divider = cfg.speed_divider
    c.speed_delay_ticks = cfg["sampling.speed_delay_ticks"]
    c.rk4_substeps = cfg["sampling.rk4_substeps"]
    c.inverter_delay = cfg["inverter.delay_periods"]
    full_scale = cfg["sensors.current_range_A"]
    c.current_lsb_A = (
        2 * full_scale / 2 ** cfg["sensors.current_adc_bits"] if cfg["sensors.current_quantization"] else 0.0
    )
    c.current_range_A = full_scale
    c.resolver_lsb_rad = (
        2 * math.pi / 2 ** cfg["sensors.resolver_bits"] if cfg["sensors.resolver_quantization"] else 0.0
    )
    c.speed_chain = SPEED_CHAIN_CODES[cfg["sensors.speed_chain"]]
    c.observer_bw_rad_s = cfg["sensors.observer_bandwidth_rad_s"]
    c.current_compensation_on_s = scenario.current_compensation_on_s
    c.speed_compensation_on_s = scenario.speed_compensation_on_s
    if scenario.excitation is not None:
        c.excitation_at, c.excitation_start_s = (
            INJECTION_CODES[scenario.excitation.at],
            scenario.excitation.start_s,
        )
        for name, value in excitation_params(cfg, scenario.excitation).items():
            setattr(c.excitation, name, value)
    return c


def excitation_params(cfg: Config, excitation: Excitation) -> dict:
    """The C generator's parameters of ``excitation`` in the loop of ``cfg`` it enters (the speed loop's
    period at the speed reference, the current loop's elsewhere); InputError when the generator refuses
    them (a band at or above that loop's Nyquist frequency, a stepped sine longer than its duration, ...)."""
    ts = cfg.T_speed_s if excitation.at == "speed_ref" else cfg.T_current_s
    params = excitation.c_params(ts)
    code = _excitation_status(params)
    if code:
        nyquist = math.pi / ts
        if excitation.kind != "prbs" and excitation.band_rad_s[1] >= nyquist:
            why = f"band top {excitation.band_rad_s[1]:g} rad/s: expected below the Nyquist frequency {nyquist:g} rad/s"
        elif excitation.kind == "stepped-sine":
            why = (
                f"its steps (settle + dwell periods of each) do not fit in duration = {excitation.duration_s:g} s "
                f"or number more than 400: expected a longer duration or fewer periods or points per decade"
            )
        else:
            why = f"the generator refused {STATUS.get(code, 'its parameters')} (status {code})"
        raise InputError(f"excitation {excitation.kind} at {excitation.at} is invalid: {why}")
    return params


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
MAX_RECORD_BYTES = 4 * 2**30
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
        raise InputError(
            f"duration = {scenario.duration_s:g} s is invalid: expected at least one speed "
            f"period, {cfg.T_speed_s:g} s"
        )
    omega0 = float(scenario.speed_ref(np.array([0.0]))[0])
    ss = steady_state(cfg, omega0)
    vmax, u0 = v_max_V(cfg), math.hypot(ss.u_d_V, ss.u_q_V)
    if abs(ss.i_q_A) > cfg["speed.i_q_max_A"] or (vmax and u0 > vmax):
        raise InputError(
            f"holding omega_ref(0) = {omega0:g} rad/s takes i_q = {ss.i_q_A:.3g} A and "
            f"|u| = {u0:.3g} V: expected at most speed.i_q_max_A = "
            f"{cfg['speed.i_q_max_A']:g} A and V_dc/sqrt(3) = {vmax:.3g} V"
        )
    return n, ss, PlantState(0.0, ss.i_q_A, ss.omega_rad_s, 0.0, 0.0)


def rejected(status: int) -> ConfigError:
    """The error of a non-zero status of mprc_sim_init."""
    return ConfigError(f"the controller rejected {STATUS.get(status, 'its parameters')} (status {status})")


def run_kernel(
    cfg: Config,
    scenario: Scenario,
    schedules=None,
    precision: str = "double",
    progress: bool | None = None,
    sinks: Sequence[Sink] = (),
    keep: bool = True,
    controller: Config | None = None,
) -> KernelRun:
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
        raise InputError(
            f"a {scenario.duration_s:g} s run recording every {every} tick(s) would take "
            f"{N_CH * n_rec * 8 / 2**30:.1f} GiB: expected at most {MAX_RECORD_BYTES / 2**30:g} GiB "
            f"(record fewer ticks with record_every / --record-every)"
        )
    sim = k.new_sim()
    config = sim_config(cfg, scenario, schedules, precision, controller)
    status = k.lib.mprc_sim_init(sim, C.byref(config), C.byref(x0), ss.i_q_A, ss.u_d_V, ss.u_q_V)
    if status:
        raise rejected(status)
    # every ``every``-th tick, all channels (capacity 0 without keep)
    kept = Recorder(n_rec, every, channels=recorded_channels(scenario.excitation is not None))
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
            ran = k.lib.mprc_sim_windows(
                sim,
                m,
                omega_ref.ctypes.data,
                rotor.ctypes.data,
                window,
                block.ctypes.data,
                call,
                stats.ctypes.data,
                C.byref(n_windows),
            )
            windows.append(stats[: n_windows.value].copy())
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

    return tqdm(
        total=n_ticks,
        unit="tick",
        unit_scale=True,
        desc="simulating",
        leave=False,
        delay=2.0,
        file=sys.stderr,
    )


def _excitation_status(params: dict) -> int:
    """The status the C library's mprc_excitation_init gives ``params`` (mprc_excitation_params' fields)."""
    k = core("double")
    c = k.mirrors()["mprc_excitation_params"]()
    for name, value in params.items():
        setattr(c, name, value)
    state = k.new_buffer("mprc_excitation")
    return int(k.lib.mprc_excitation_init(state, C.byref(c)))
