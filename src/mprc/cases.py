"""The paper's four cases (section 4.1) as runs of the simulator, and their harmonic tables.

- Case 1: omega = 1 rad/s, rotor at rest, speed PI; current PI, then current MPRC+PI from 0.25 s.
- Case 2: omega = 1 rad/s, rotor at 10000 and 6000 rpm; MPRC+PI in both loops from 0.25 s.
- Case 3: omega = 0.01 rad/s, rotor at 10000 and 6000 rpm; from 0.25 s (below 0.1 rad/s only the
  rotor-speed resonator runs).
- Case 4: omega_ref = sin(2 pi 3 t) rad/s, rotor at 10000 rpm; MPRC+PI from 0.5 s.

Harmonic amplitudes are those of the plant's true speed in a steady window of a PI-only run and of
a run with the resonators switched on; in case 3 the 60 omega component is at 0.6 rad/s, so its
runs last long enough to resolve it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mprc.config import Config
from mprc.harmonics import fit_harmonics
from mprc.result import Result
from mprc.scenario import RPM, Profile, Scenario
from mprc.simulation import simulate

__all__ = ["CaseRun", "run_case1", "run_steady_case", "run_case4", "DURATIONS"]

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


def _pair(cfg: Config, schedules, precision: str, on_s: float, mprc_loops: str, **scenario) -> tuple[Result, Result]:
    on = {"current": {"current_mprc_on_s": on_s}, "both": {"current_mprc_on_s": on_s, "speed_mprc_on_s": on_s}}
    pi = simulate(cfg, Scenario(**scenario), schedules, precision)
    mp = simulate(cfg, Scenario(**scenario, **on[mprc_loops]), schedules, precision)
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


def run_steady_case(name: str, cfg: Config, omega_rad_s: float, rotor_rpm: float, schedules=None,
                    quick: bool = False, precision: str = "double") -> CaseRun:
    """Cases 2 and 3: speed harmonics at 6p omega and Omega under PI and MPRC+PI."""
    duration, steady = DURATIONS[quick][name]
    w_rotor = rotor_rpm * RPM
    pi, mp = _pair(cfg, schedules, precision, 0.25, "both", duration_s=duration, steady_from_s=steady,
                   speed_ref=Profile.constant(omega_rad_s), rotor_speed=Profile.constant(w_rotor),
                   record_every=1 if duration <= 3 else 10)
    w60 = 6.0 * cfg["motor.pole_pairs"] * omega_rad_s
    fit = [w60, 2 * w60, 3 * w60, w_rotor] if name == "case2" else [w60, w_rotor]
    run = CaseRun(name, pi, mp, [w60, w_rotor], extra={"omega_rad_s": omega_rad_s, "rotor_rpm": rotor_rpm})
    for label, r in (("PI", pi), ("MPRC+PI", mp)):
        amps = [h.amplitude for h in r.harmonics("omega_rad_s", fit)]
        run.harmonics[label] = [amps[0], amps[-1]]
        m = r.t_s >= steady
        run.extra[label] = {"speed_range_rad_s": [float(r["omega_rad_s"][m].min()), float(r["omega_rad_s"][m].max())],
                            "max_error_rad_s": float(np.max(np.abs(r["omega_rad_s"][m] - omega_rad_s)))}
    return run


def run_case4(cfg: Config, schedules=None, quick: bool = False, precision: str = "double") -> CaseRun:
    """Case 4: 3 Hz, 1 rad/s sinusoidal reference at 10000 rpm; the maximum tracking error."""
    duration, steady = DURATIONS[quick]["case4"]
    w_rotor = 10000 * RPM
    pi, mp = _pair(cfg, schedules, precision, 0.5, "both", duration_s=duration, steady_from_s=steady,
                   speed_ref=Profile.sinusoid(1.0, 3.0), rotor_speed=Profile.constant(w_rotor))
    run = CaseRun("case4", pi, mp, [w_rotor])
    for label, r in (("PI", pi), ("MPRC+PI", mp)):
        m = r.t_s >= steady
        run.extra[label] = {"max_error_rad_s": float(np.max(np.abs(r["omega_rad_s"][m] - r["omega_ref_rad_s"][m])))}
        run.harmonics[label] = [h.amplitude for h in r.harmonics("omega_rad_s", [w_rotor])]
    return run
