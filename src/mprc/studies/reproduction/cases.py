"""The paper's four cases (section 4.1) as runs of the simulator, and their harmonic tables.

- Case 1: omega = 1 rad/s, rotor at rest, speed PI; current PI, then current MPRC+PI from 0.25 s.
- Case 2: omega = 1 rad/s, rotor at 10000 and 6000 rpm; MPRC+PI in both loops from 0.25 s.
- Case 3: omega = 0.01 rad/s, rotor at 10000 and 6000 rpm; from 0.25 s (below 0.1 rad/s only the
  rotor-speed resonator runs).
- Case 4: omega_ref = sin(2 pi 3 t) rad/s, rotor at 10000 rpm; MPRC+PI from 0.5 s.

Harmonic amplitudes are those of the plant's true speed in a steady window of a PI-only run and of
a run with the resonators switched on; in case 3 the 60 omega component is at 0.6 rad/s, so its
runs last long enough to resolve it. ``run_floor_check`` measures how much of that fit is noise
when the sensors are realistic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mprc.config import Config
from mprc.harmonics import fit_harmonics
from mprc.sim.result import Result
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.analysis.schedule_resolution import choose_schedules
from mprc.sim.run import run_scenario

__all__ = [
    "CaseRun",
    "run_case1",
    "run_steady_case",
    "run_case4",
    "run_floor_check",
    "DURATIONS",
    "FLOOR_DURATIONS",
    "FLOOR_BAND_RAD_S",
]

#: run lengths [s] and steady windows: (duration, steady from) per case, full and --quick
DURATIONS = {
    False: {"case1": (2.5, 1.5), "case2": (2.0, 1.0), "case3": (24.0, 12.0), "case4": (2.5, 1.5)},
    True: {"case1": (1.5, 1.0), "case2": (1.2, 0.7), "case3": (12.0, 1.0), "case4": (1.5, 1.0)},
}


@dataclass
class CaseRun:
    """A PI-only run and a run with the resonators switched on, and what was measured."""

    name: str
    pi: Result
    mprc: Result
    freqs_rad_s: list[float]
    harmonics: dict[str, list[float]] = field(default_factory=dict)  # "PI"/"MPRC+PI" -> amplitudes
    extra: dict = field(default_factory=dict)

    def suppression_db(self) -> list[float]:
        return [20 * math.log10(b / a) for a, b in zip(self.harmonics["PI"], self.harmonics["MPRC+PI"])]


def _pair(
    cfg: Config,
    schedules,
    precision: str,
    on_s: float,
    mprc_loops: str,
    controller: Config | None = None,
    **scenario,
) -> tuple[Result, Result]:
    on = {
        "current": {"current_compensation_on_s": on_s},
        "both": {"current_compensation_on_s": on_s, "speed_compensation_on_s": on_s},
    }
    schedules = choose_schedules(controller or cfg, schedules)
    pi = run_scenario(cfg, Scenario(**scenario), schedules, precision, controller=controller)
    mp = run_scenario(
        cfg, Scenario(**scenario, **on[mprc_loops]), schedules, precision, controller=controller
    )
    return pi, mp


def run_case1(cfg: Config, schedules=None, quick: bool = False, precision: str = "double") -> CaseRun:
    """Case 1: i_d and the q tracking error i_q_ref - i_q at 6p omega and 12p omega."""
    duration, steady = DURATIONS[quick]["case1"]
    pi, mp = _pair(cfg, schedules, precision, 0.25, "current", duration_s=duration, steady_from_s=steady)
    p = cfg["motor.pole_pairs"]
    freqs = [6.0 * p * n for n in (1, 2, 3, 4)]  # fit the further multiples so they do not leak
    run = CaseRun("case1", pi, mp, freqs[:2])
    for label, r in (("PI", pi), ("MPRC+PI", mp)):
        m = r.t_s >= steady
        err = r["i_q_ref_A"] - r["i_q_A"]
        run.extra[label] = {
            "id_A": [h.amplitude for h in r.harmonics("i_d_A", freqs)][:2],
            "iq_A": [h.amplitude for h in r.harmonics("i_q_A", freqs)][:2],
            "iq_error_A": [h.amplitude for h in fit_harmonics(r.t_s[m], err[m], freqs)][:2],
            "speed_pp_rad_s": float(np.ptp(r["omega_rad_s"][m])),
        }
        run.harmonics[label] = run.extra[label]["id_A"]
    return run


def run_steady_case(
    name: str,
    cfg: Config,
    omega_rad_s: float,
    rotor_rpm: float,
    schedules=None,
    quick: bool = False,
    precision: str = "double",
    controller: Config | None = None,
    rotor_speed: Profile | None = None,
) -> CaseRun:
    """Cases 2 and 3: speed harmonics at 6p omega and Omega under PI and MPRC+PI.

    ``controller``: the configuration the controller is designed from when the simulated plant
    ``cfg`` differs from it (a plant mismatch, as `mprc.simulate`'s). ``rotor_speed``: the
    rotor's speed profile [rad/s] (default constant at ``rotor_rpm``, at which the harmonic is fitted).
    """
    duration, steady = DURATIONS[quick][name]
    w_rotor = rotor_rpm * RPM
    pi, mp = _pair(
        cfg,
        schedules,
        precision,
        0.25,
        "both",
        controller,
        duration_s=duration,
        steady_from_s=steady,
        speed_ref=Profile.constant(omega_rad_s),
        rotor_speed=rotor_speed or Profile.constant(w_rotor),
        record_every=1 if duration <= 3 else 10,
    )
    w60 = 6.0 * cfg["motor.pole_pairs"] * omega_rad_s
    fit = [w60, 2 * w60, 3 * w60, w_rotor] if name == "case2" else [w60, w_rotor]
    run = CaseRun(name, pi, mp, [w60, w_rotor], extra={"omega_rad_s": omega_rad_s, "rotor_rpm": rotor_rpm})
    for label, r in (("PI", pi), ("MPRC+PI", mp)):
        amps = [h.amplitude for h in r.harmonics("omega_rad_s", fit)]
        run.harmonics[label] = [amps[0], amps[-1]]
        m = r.t_s >= steady
        run.extra[label] = {
            "speed_range_rad_s": [float(r["omega_rad_s"][m].min()), float(r["omega_rad_s"][m].max())],
            "max_error_rad_s": float(np.max(np.abs(r["omega_rad_s"][m] - omega_rad_s))),
        }
    return run


def run_case4(cfg: Config, schedules=None, quick: bool = False, precision: str = "double") -> CaseRun:
    """Case 4: 3 Hz, 1 rad/s sinusoidal reference at 10000 rpm; the maximum tracking error."""
    duration, steady = DURATIONS[quick]["case4"]
    w_rotor = 10000 * RPM
    pi, mp = _pair(
        cfg,
        schedules,
        precision,
        0.5,
        "both",
        duration_s=duration,
        steady_from_s=steady,
        speed_ref=Profile.sinusoid(1.0, 3.0),
        rotor_speed=Profile.constant(w_rotor),
    )
    run = CaseRun("case4", pi, mp, [w_rotor])
    for label, r in (("PI", pi), ("MPRC+PI", mp)):
        m = r.t_s >= steady
        run.extra[label] = {
            "max_error_rad_s": float(np.max(np.abs(r["omega_rad_s"][m] - r["omega_ref_rad_s"][m])))
        }
        run.harmonics[label] = [h.amplitude for h in r.harmonics("omega_rad_s", [w_rotor])]
    return run


#: the resolver-noise check of the realistic Table 4 row: (run length, quantization-off run length) [s]
FLOOR_DURATIONS = {False: (240.0, 60.0), True: (120.0, 36.0)}
#: band of the low-frequency speed wander [rad/s] around case 3's 0.6 rad/s component
FLOOR_BAND_RAD_S = (0.1, 5.0)


def _band(t_s: np.ndarray, x: np.ndarray, band_rad_s: tuple[float, float]) -> np.ndarray:
    """``x`` (uniformly sampled) with only the frequencies inside ``band_rad_s`` kept (FFT mask)."""
    w = 2 * math.pi * np.fft.rfftfreq(x.size, float(t_s[1] - t_s[0]))
    spectrum = np.fft.rfft(x - x.mean())
    return np.fft.irfft(np.where((w > band_rad_s[0]) & (w < band_rad_s[1]), spectrum, 0), x.size)


def run_floor_check(
    cfg: Config,
    omega_rad_s: float,
    rotor_rpm: float,
    schedules=None,
    quick: bool = False,
    precision: str = "double",
) -> dict:
    """Case 3's 60 omega component with the configured sensors: how much of its fit is noise.

    The case 3 runs are repeated, longer, with the resolver quantization as configured and
    switched off. Each run's 60 omega component is fitted in consecutive windows of the table's
    length (the first is the table's own window, so it gives the table's number) and over the
    whole run after the table's start; the spread of the window estimates is the fit's
    run-to-run noise. The low-frequency wander of the true speed (less the fitted components) and
    of the speed chain's error (measured minus true speed), both band-passed to ``FLOOR_BAND_RAD_S``, say where that noise
    comes from.

    Parameters
    ----------
    cfg : Config - the realistic-sensor configuration, disturbances calibrated
    omega_rad_s : float - gimbal speed [rad/s] (case 3: 0.01)
    rotor_rpm : float - rotor speed [rpm]
    schedules, precision : as for ``mprc.simulate``
    quick : bool - shorter runs

    Returns
    -------
    dict
        ``{"frequency_rad_s": w, "window_s": length, "resolver_quantization": {"on"/"off": {method: {...}}}}``
        with, per method (``PI``, ``MPRC+PI``): ``table_window`` (the fit over the table's window
        [rad/s]), ``windows`` (every window's fit [rad/s]), ``mean`` and ``sd`` of those, ``whole``
        (the fit over the whole run after the table's start [rad/s]), ``lf_true_rms`` (rms in the
        band of the true speed less the whole run's fitted components [rad/s]),
        ``lf_sensor_error_rms`` (rms in the band of the speed chain's error [rad/s]) and
        ``lf_correlation`` (of the two).
    """
    duration, steady = DURATIONS[quick]["case3"]
    length = duration - steady
    w_rotor = rotor_rpm * RPM
    w60 = 6.0 * cfg["motor.pole_pairs"] * omega_rad_s
    out = {
        "frequency_rad_s": w60,
        "window_s": length,
        "band_rad_s": list(FLOOR_BAND_RAD_S),
        "resolver_quantization": {},
    }
    for state, run_s in zip(("on", "off"), FLOOR_DURATIONS[quick]):
        c = cfg.replace(
            {"sensors.resolver_quantization": state == "on" and cfg["sensors.resolver_quantization"]}
        )
        pi, mp = _pair(
            c,
            schedules,
            precision,
            0.25,
            "both",
            duration_s=run_s,
            steady_from_s=steady,
            speed_ref=Profile.constant(omega_rad_s),
            rotor_speed=Profile.constant(w_rotor),
            record_every=10,
        )
        by_method = {}
        for label, r in (("PI", pi), ("MPRC+PI", mp)):
            t, w = r.t_s, r["omega_rad_s"]
            starts = np.arange(steady, run_s - length + 1e-9, length)
            half_step = 0.5 * float(
                t[1] - t[0]
            )  # windows [a, a + length): the samples a run of the table's length has
            windows = [
                fit_harmonics(t, w, [w60, w_rotor], window=(a, a + length - half_step))[0].amplitude
                for a in starts
            ]
            m = t >= steady
            whole = fit_harmonics(t, w, [w60, w_rotor], window=(steady, run_s))
            residual = w[m] - sum(h.amplitude * np.sin(h.frequency_rad_s * t[m] + h.phase_rad) for h in whole)
            lf_true = _band(t[m], residual, FLOOR_BAND_RAD_S)
            lf_err = _band(t[m], r["omega_meas_rad_s"][m] - w[m], FLOOR_BAND_RAD_S)
            by_method[label] = {
                "table_window": windows[0],
                "windows": windows,
                "mean": float(np.mean(windows)),
                "sd": float(np.std(windows, ddof=1)),
                "whole": whole[0].amplitude,
                "lf_true_rms": float(np.std(lf_true)),
                "lf_sensor_error_rms": float(np.std(lf_err)),
                "lf_correlation": float(np.corrcoef(lf_true, lf_err)[0, 1]),
            }
        out["resolver_quantization"][state] = by_method
    return out
