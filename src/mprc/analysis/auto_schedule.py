"""Automatic phase schedules theta(w0) = -arg G'(w0), corrected for the configured gain on the frozen loop."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from mprc.config.capacities import SCHEDULE_MAX
from mprc.analysis.continuous import current_loop, speed_loop
from mprc.analysis.measured_phase import measured_phases
from mprc.analysis.phases import check_model, wrap_angle
from mprc.analysis.resonator_loop import resonator_loop
from mprc.analysis.resonators import resonator_def, resonator_gain
from mprc.analysis.schedule_tables import schedule_groups, table_phases, table_points
from mprc.config.bank import bank, by_name
from mprc.config import Config
from mprc.config.frf_file import MeasuredResponse
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S, Schedule

__all__ = ["auto_schedules", "check_measured_band", "measured_table_phases", "one_blas_thread"]


def _continuous_max_real(cfg: Config, name: str, w0_rad_s: float, gain: float, thetas) -> np.ndarray:
    """Largest real part of the roots of (s^2 + w0^2) D + eps (s cos th - w0 sin th) N = 0 (eq. 20/30)."""
    G = (
        current_loop(cfg).Gcq0_prime
        if resonator_def(cfg, name).loop == "current"
        else speed_loop(cfg).Gcv0_prime
    )
    num, den = np.asarray(G.num[0][0], dtype=float), np.asarray(G.den[0][0], dtype=float)
    left = np.polymul([1.0, 0.0, w0_rad_s**2], den)
    out = []
    for th in np.atleast_1d(thetas):
        right = gain * np.polymul([math.cos(th), -w0_rad_s * math.sin(th)], num)
        out.append(np.roots(np.polyadd(left, right)).real.max())
    return np.array(out)


def check_measured_band(
    cfg: Config, measured: dict[str, MeasuredResponse], ranges: dict, points: int = SCHEDULE_MAX
) -> None:
    """InputError (before any loop model is built) unless ``measured`` covers every positive
    breakpoint of every table `auto_schedules` fills (a current resonator needs both loops)."""
    for group in schedule_groups(cfg, ranges):
        freqs, owners = table_points(cfg, group, points, ranges)
        for name in dict.fromkeys(owners):
            w = freqs[(np.array(owners) == name) & (freqs > 0)]
            if w.size:
                measured_phases(cfg, name, w[[0, -1]], measured)


@dataclass(frozen=True)
class _Table:
    freqs: np.ndarray
    owners: tuple[str, ...]  # the resonator whose loop and gain set each point
    phase: np.ndarray  # arg G' [rad]
    theta: np.ndarray  # chosen theta [rad]
    correction: np.ndarray  # theta - (-phase) [rad]


def measured_table_phases(
    cfg: Config,
    freqs: np.ndarray,
    owners: tuple[str, ...],
    measured: dict[str, MeasuredResponse],
    model_phase,
) -> tuple[np.ndarray, np.ndarray]:
    """arg G' at each breakpoint from ``measured`` (`measured_phases`, in its owner's loop), and the
    half-width of its interval [rad]; at w0 = 0 (the rotor at rest, where G' vanishes and nothing can be
    measured) the model's phase with a zero half-width. The measured phase is unwrapped onto the
    model's branch (within pi of it)."""
    phase, ci = np.array(model_phase, dtype=float), np.zeros(len(freqs))
    owners_arr = np.array(owners)
    for name in dict.fromkeys(owners):
        mask = (owners_arr == name) & (freqs > 0)
        if mask.any():
            phase[mask], ci[mask] = measured_phases(cfg, name, freqs[mask], measured)
    phase = model_phase + wrap_angle(phase - model_phase)
    return phase, ci


def _auto_table(
    cfg: Config,
    group: tuple[str, ...],
    model: str,
    corrected: bool,
    max_correction_deg: float,
    min_improvement: float,
    points: int,
    ranges: dict,
    measured: dict[str, MeasuredResponse] | None,
) -> _Table:
    freqs, owners = table_points(cfg, group, points, ranges)
    phase = table_phases(cfg, freqs, owners, model)
    theta0 = -phase  # the model's small-gain phase: the correction is the model's departure from it
    table_phase, bound = phase, None
    if measured is not None:
        table_phase, ci = measured_table_phases(cfg, freqs, owners, measured, phase)
        bound = np.maximum(math.radians(max_correction_deg) - ci, 0.0)
    correction = np.zeros_like(theta0)
    if corrected and max_correction_deg > 0:
        coarse = np.radians(np.linspace(-max_correction_deg, max_correction_deg, 31))
        step = coarse[1] - coarse[0]
        shared = len(group) > 1
        for i, (w0, th0, name) in enumerate(zip(freqs, theta0, owners)):
            gain = resonator_gain(cfg, name)
            if w0 <= 0 or gain <= 0 or (shared and not by_name(cfg)[name].external):
                continue  # the shared band keeps the small-gain phase (see auto_schedules)
            if model == "discrete":
                loop = resonator_loop(cfg, name, float(w0))

                def rate(d, loop=loop, gain=gain, th0=th0):  # decay rate of the slowest mode [1/s]
                    return -np.log(loop.spectral_radius(gain, th0 + d)) / loop.T_speed_s
            else:

                def rate(d, name=name, w0=w0, gain=gain, th0=th0):
                    return -_continuous_max_real(cfg, name, float(w0), gain, th0 + np.atleast_1d(d))

            r = rate(coarse)
            k = int(np.argmax(r))
            fine = np.clip(coarse[k] + np.linspace(-step, step, 17), coarse[0], coarse[-1])
            rf = rate(fine)
            best, best_rate = float(fine[np.argmax(rf)]), float(rf.max())
            small_gain = float(rate(np.array([0.0]))[0])
            if best_rate > small_gain + min_improvement * abs(small_gain):
                correction[i] = best if bound is None else np.clip(best, -bound[i], bound[i])
    return _Table(freqs, owners, table_phase, -table_phase + correction, correction)


def auto_schedules(
    cfg: Config,
    model: str = "discrete",
    corrected: bool = True,
    *,
    max_correction_deg: float = 25.0,
    min_improvement: float = 0.02,
    points: int = SCHEDULE_MAX,
    omega_range_rad_s=GIMBAL_RANGE_RAD_S,
    rotor_range_rad_s=ROTOR_RANGE_RAD_S,
    measured: dict[str, MeasuredResponse] | None = None,
) -> dict[str, Schedule]:
    """Phase schedules theta(w0) = -arg G'(w0) as interpolated lookup tables, one per resonator.

    The small-gain choice ``-arg G'`` damps each resonant mode most for small eps (eqs. 22, 32).
    With ``corrected``, at each table point the phase within ``max_correction_deg`` of it that
    gives the frozen loop with that resonator at the configured eps the fastest slowest mode
    (smallest spectral radius; in the continuous model, the largest decay rate of the roots of
    eq. 20/30) replaces it where it decays at least ``min_improvement`` faster. The bound keeps
    the schedule at least ``90 - max_correction_deg`` degrees inside the +-90 degree condition at
    the table points (65 by default, and above 60 between them), so it stays stable when the
    gain shrinks (the low-speed fade) and is robust to phase errors of the model.

    The two speed resonators get one table, the speed loop's: their ranges overlap (6p omega
    up to 120 rad/s, Omega from 0), and two resonators on one loop near one frequency with
    different phases are unstable on one side of the coincidence (each one's G' is then
    dominated by the other's resonance). Over the 6p omega range its points are speed_mech_60's
    (geometric) and keep the small-gain phase: a correction there, however good for one
    resonator alone, misaligns the two when Omega passes 6p omega (with the corrected preset,
    speed_mech_60's best correction, -30 degrees, leaves the complete loop unstable at omega = 2
    rad/s for Omega = 125-175 rad/s). Above it the points are the rotor resonator's (linear,
    corrected with eps_v eps_Omega). G'cv0 depends on the gimbal speed by less than 0.002
    degree, so both resonators see the same phase.

    Parameters
    ----------
    cfg : Config
        Loop, gains and speed chain.
    model : {"discrete", "continuous"}
        Loop model for arg G' (discrete: the simulator's structure).
    corrected : bool
        Apply the large-gain correction.
    max_correction_deg : float
        Largest departure from -arg G' [deg].
    min_improvement : float
        Relative gain in decay rate that a correction must bring.
    points : int
        Table points per table, at most ``SCHEDULE_MAX`` (48, the C limit).
    omega_range_rad_s, rotor_range_rad_s : (float, float)
        Operating ranges of the gimbal and of the rotor [rad/s].
    measured : dict of str -> MeasuredResponse, optional
        Measured responses (`mprc.config.frf_file.read_frf`): arg G' at each table point is then the
        measured one (`measured_table_phases`), ``theta = -arg G'measured + correction`` with the
        correction found on the model as above, bounded by ``max_correction_deg`` less the measured
        phase's half-width (so the margin kept at the table points holds over the whole interval).

    Returns
    -------
    dict of str -> Schedule
        Every resonator of the bank, by name; interpolated, clamped
        outside the tables.
    """
    check_model(model)
    if not (isinstance(points, (int, np.integer)) and 6 <= points <= SCHEDULE_MAX):
        raise ValueError(f"points = {points!r} is invalid: expected an integer in [6, {SCHEDULE_MAX}]")
    ranges = {"omega_range_rad_s": omega_range_rad_s, "rotor_range_rad_s": rotor_range_rad_s}
    out = {}
    with one_blas_thread():  # the same schedules whatever the machine's load (see one_blas_thread)
        groups = [
            (
                g,
                _auto_table(
                    cfg, g, model, corrected, max_correction_deg, min_improvement, points, ranges, measured
                ),
            )
            for g in schedule_groups(cfg, ranges)
        ]
    for group, table in groups:
        schedule = Schedule(tuple(table.freqs), tuple(table.theta), interpolate=True)
        out |= {name: schedule for name in group}
    return {d.name: out[d.name] for d in bank(cfg)}


def one_blas_thread():
    """BLAS on one thread: the loop matrices are 4x4 to 30x30, so OpenBLAS's threads only cost time (on
    a loaded 2-core machine they double it), and their reductions in another order change the last
    bits of an eigenvalue, which can move a correction's argmax to the next grid point (the schedules
    of a design would then depend on the machine's load)."""
    return threadpool_limits(limits=1, user_api="blas")
