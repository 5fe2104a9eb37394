"""Where a scenario leaves what its design covers: the analysis' warnings before a run is simulated."""

from __future__ import annotations

import numpy as np

from mprc.config import Config
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S, DesignRecord
from mprc.controllers.from_config import v_max_V
from mprc.controllers.methods import method as registered
from mprc.errors import InputError
from mprc.sim.scenario import Scenario
from mprc.units import RPM

__all__ = ["scenario_warnings", "check_before_run", "check_rc_stable"]

#: speeds of a profile sampled for the checks
_SAMPLES = 2001
#: gimbal and rotor speeds at which the loop's stability is checked, at most, for a profile
_STABILITY_POINTS = 6


def scenario_warnings(
    cfg: Config, scenario: Scenario, schedules, mprc: bool, record: DesignRecord | None = None
) -> list[str]:
    """One line for each way ``scenario`` leaves what the design of ``cfg`` covers.

    Parameters
    ----------
    cfg, scenario, schedules
        The run (schedules None: the paper's).
    mprc : bool
        The resonators run in the scenario.
    record : DesignRecord, optional
        What the schedules were designed for (a schedule file's ``[design]`` table); None: the
        default envelope of `mprc design`.

    Returns
    -------
    list of str
        Where the reference has content above the speed loop's Nyquist frequency; with the
        resonators: a recorded design that its analysis found unstable or saturating, where the
        speeds leave the envelope, where the frozen-frequency analysis
        (`mprc.analysis.envelope.stability_scan`) finds the loop unstable or marginal
        (`mprc.analysis.envelope_verdict`) at the scenario's speeds, and where the MPRC will need more voltage or current than the limits
        (`mprc.analysis.saturation.needed_peaks`).
    """
    out = []
    nyquist_hz = 0.5 / cfg.T_speed_s
    if scenario.speed_ref.sine_frequency_Hz > nyquist_hz:
        f = scenario.speed_ref.sine_frequency_Hz
        alias = abs(f - round(f / (2 * nyquist_hz)) * 2 * nyquist_hz)
        out.append(
            f"the speed reference's {f:g} Hz sine is above the speed loop's Nyquist frequency "
            f"{nyquist_hz:g} Hz: the loop samples it as {alias:g} Hz"
        )
    if not mprc:
        return out
    t = np.linspace(0.0, scenario.duration_s, _SAMPLES)
    on_s = min(scenario.speed_compensation_on_s, scenario.current_compensation_on_s)
    on = t >= on_s
    if not on.any():
        out.append(
            f"the compensation switches on at {on_s:g} s, "
            f"after the run's {scenario.duration_s:g} s: the run is PI alone"
        )
        return out
    omega = np.abs(scenario.speed_ref(t[on]))
    rotor = np.abs(scenario.rotor_speed(t[on]))
    if record is not None and not record.stable:
        out.append(
            f"the design was found unstable in its own envelope (spectral radius "
            f"{record.worst_spectral_radius:.4f})"
        )
    (w_lo, w_hi), (r_lo, r_hi) = (
        (record.omega_range_rad_s, record.rotor_range_rad_s)
        if record
        else (GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S)
    )
    if omega.max() > w_hi * (1 + 1e-9):
        out.append(
            f"the gimbal speed reaches {omega.max():g} rad/s, above the {w_lo:g}-{w_hi:g} rad/s the "
            f"schedules were designed for"
        )
    if rotor.max() > r_hi * (1 + 1e-9) or rotor.min() < r_lo * (1 - 1e-9):
        worst = rotor.max() if rotor.max() > r_hi else rotor.min()
        out.append(
            f"the rotor speed reaches {worst:g} rad/s ({worst / RPM:.0f} rpm), outside the "
            f"{r_lo:g}-{r_hi:g} rad/s the schedules were designed for (a table holds its end value beyond)"
        )
    from mprc.analysis.envelope import stability_scan  # the loop models: only for a run with the resonators
    from mprc.analysis.envelope_verdict import envelope_verdict
    from mprc.analysis.saturation import needed_peaks

    fade = cfg["mprc.fade_high_rad_s"]
    omegas = np.unique(np.linspace(max(omega.min(), fade), max(omega.max(), fade), _STABILITY_POINTS))
    rotors = np.unique(np.linspace(rotor.min(), rotor.max(), _STABILITY_POINTS))
    scan = stability_scan(cfg, schedules, omegas, rotors)
    if not scan.stable:
        w = scan.worst
        out.append(
            f"the loop is unstable at the scenario's speeds by the frozen-frequency analysis: spectral "
            f"radius {w['spectral_radius']:.4f} at omega {w['omega_rad_s']:.3g} rad/s, Omega "
            f"{w['Omega_rad_s']:.4g} rad/s (mprc design)"
        )
        return out
    verdict = envelope_verdict(cfg, scan)
    if verdict.verdict == "marginal":
        out.append(
            f"the loop is marginal at the scenario's speeds by the frozen-frequency analysis: "
            f"{verdict.detail()} (mprc design)"
        )
    # the fastest speeds need the most: the gimbal's and the rotor's largest together
    u_V, i_A = needed_peaks(cfg, float(omegas[-1]), float(rotors[-1]), schedules)
    vmax, imax = v_max_V(cfg), cfg["speed.i_q_max_A"]
    need = []
    if vmax and u_V > vmax:
        need.append(f"|u_dq| = {u_V:.3g} V against V_dc/sqrt(3) = {vmax:.3g} V")
    if i_A > imax:
        need.append(f"|i_q_ref| = {i_A:.3g} A against i_q_max = {imax:.3g} A")
    if need:
        out.append(
            f"at omega {omegas[-1]:.3g} rad/s and Omega {rotors[-1]:.4g} rad/s the MPRC needs "
            f"{' and '.join(need)}: it will saturate, and may leave more ripple than PI alone "
            f"(mprc design --rotor-rpm-max shows where)"
        )
    return out


def check_before_run(cfg: Config, scenario: Scenario) -> None:
    """Refuse (InputError, exit code 2) a run of ``scenario`` whose method's checks
    (`mprc.controllers.methods.Method.checks`) rule it out before it starts: ``rc_condition``
    (`check_rc_stable`). The bank's ``envelope`` scan warns instead (`scenario_warnings`); the observer's
    loop (``eso_loop``) is judged by mprc design and mprc export-c."""
    if "rc_condition" in registered(scenario.method).checks:
        check_rc_stable(cfg, scenario)


def check_rc_stable(cfg: Config, scenario: Scenario) -> None:
    """InputError (exit code 2) when the repetitive controller's condition (`mprc.analysis.alternatives.rc_check`)
    fails at a speed of ``scenario`` (its largest |omega_ref| and rotor speed, and half of them)."""
    from mprc.analysis.alternatives import rc_check, rc_unstable_message

    t = np.linspace(0.0, scenario.duration_s, 2001)
    w = float(np.max(np.abs(scenario.speed_ref(t))))
    rotor = float(np.max(np.abs(scenario.rotor_speed(t))))
    for frac in (1.0, 0.5):
        check = rc_check(cfg, max(w * frac, 1e-3), rotor * frac)
        if not check.stable:
            raise InputError(rc_unstable_message(cfg, check, max(w * frac, 1e-3), rotor * frac))
