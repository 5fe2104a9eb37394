"""Why the realistic-sensor suppression is deeper than the paper's experiment: candidate imperfections, measured.

Case 2 (omega = 1 rad/s, both rotor speeds) is rerun on the realistic-sensor configuration, with
the experiment's calibrated disturbances, once per candidate imperfection that the paper's rig
may have and the configuration idealizes: coarser or finer sensors, another speed chain, delays,
a plant that differs from the model the controller is designed on, single-precision arithmetic,
a rippling rotor speed. Each run gives the MPRC+PI-against-PI change of the 60 omega and Omega
harmonics of the true speed (as Table 3) and the largest MPRC+PI speed error, to set beside the
as-modelled run's (the first candidate) and the paper's "within +-0.004 rad/s". A constant error of the resonant frequency (from an estimated
rotor or gimbal speed) cannot be given to the simulator, whose controller sees the plant's
speeds; its effect comes from the linear loop model (`mprc.analysis.discrete.DiscreteLoop`) with
the resonator frozen off its disturbance's frequency.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

from mprc.analysis.discrete import DiscreteLoop, frozen_resonators
from mprc.config import Config
from mprc.studies.reproduction.disturbance_calibration import ROTOR_RPMS, DisturbanceCalibration
from mprc.studies.reproduction.cases import run_steady_case
from mprc.units import RPM
from mprc.sim.scenario import Profile

__all__ = ["Candidate", "CANDIDATES", "DETUNINGS", "suppression_gap"]


@dataclass(frozen=True)
class Candidate:
    """One imperfection, as changes of the configuration.

    Attributes
    ----------
    name : str - what it is, in words
    fields : dict, or a function of the configuration giving one - fields set in both the plant and
        the controller's configuration
    plant_scale : dict - plant fields multiplied by a factor, the controller kept on the model
    precision : str - the controllers' scalar type (``double`` or ``float``)
    rotor_ripple : (float, float) or None - relative amplitude [-] and frequency [Hz] of a
        sinusoidal ripple of the rotor speed
    """

    name: str
    fields: dict | Callable[[Config], dict] = field(default_factory=dict)
    plant_scale: dict = field(default_factory=dict)
    precision: str = "double"
    rotor_ripple: tuple[float, float] | None = None

    def run(self, cfg: Config, rpm: int, quick: bool) -> dict:
        """Case 2 at ``rpm`` on ``cfg`` with this imperfection: the change of each harmonic [dB] and
        the largest MPRC+PI speed error [rad/s]."""
        fields = self.fields(cfg) if callable(self.fields) else self.fields
        model = cfg.replace(fields) if fields else cfg
        plant = (
            model.replace({k: model[k] * f for k, f in self.plant_scale.items()})
            if self.plant_scale
            else model
        )
        rotor = None
        if self.rotor_ripple:
            relative, hz = self.rotor_ripple
            rotor = Profile.sinusoid(relative * rpm * RPM, hz, rpm * RPM)
        run = run_steady_case(
            "case2",
            plant,
            1.0,
            rpm,
            quick=quick,
            precision=self.precision,
            controller=model if self.plant_scale else None,
            rotor_speed=rotor,
        )
        return {
            "change_dB": run.suppression_db(),
            "pi_rad_s": run.harmonics["PI"],
            "mprc_rad_s": run.harmonics["MPRC+PI"],
            "mprc_max_error_rad_s": run.extra["MPRC+PI"]["max_error_rad_s"],
        }


#: the candidates, the configuration as it is first
CANDIDATES = (
    Candidate("as modelled (16-bit current ADC, 20-bit resolver, tracking observer)"),
    Candidate("resolver of 18 bits", {"sensors.resolver_bits": 18}),
    Candidate("resolver of 23 bits", {"sensors.resolver_bits": 23}),
    Candidate("current ADC of 12 bits", {"sensors.current_adc_bits": 12}),
    Candidate(
        "speed as the resolver angle's difference over a speed period",
        {"sensors.speed_chain": "position_difference"},
    ),
    Candidate(
        "iq_ref applied one speed period after its speed sample",
        lambda cfg: {"sampling.speed_delay_ticks": cfg.speed_divider},
    ),
    Candidate("two PWM periods of inverter delay", {"inverter.delay_periods": 2}),
    Candidate("gimbal inertia 20 % above the model", plant_scale={"gimbal.J_kgm2": 1.2}),
    Candidate("torque constant 10 % below the model", plant_scale={"motor.K_T_Nm_per_A": 0.9}),
    Candidate("Coulomb friction 10 times the model's", plant_scale={"gimbal.T_coulomb_Nm": 10.0}),
    Candidate("single-precision controllers", precision="float"),
    Candidate("rotor speed rippling 0.5 % at 0.5 Hz", rotor_ripple=(0.005, 0.5)),
    Candidate("rotor speed rippling 2 % at 0.5 Hz", rotor_ripple=(0.02, 0.5)),
)

#: relative errors of a resonator's frequency [-] for the linear model
DETUNINGS = (0.001, 0.01, 0.03)


def _detuned_change_db(cfg: Config, rpm: int, w_rad_s: float, error: float) -> float:
    """The MPRC+PI-against-PI change [dB] of a torque harmonic at ``w_rad_s`` when the speed resonator
    at ``w_rad_s`` runs at ``w_rad_s (1 + error)`` (linear loop model at omega = 1 rad/s)."""
    w_rotor = rpm * RPM
    running = [
        dataclasses.replace(r, w0_rad_s=r.w0_rad_s * (1 + error))
        if r.site == "speed" and math.isclose(r.w0_rad_s, w_rad_s)
        else r
        for r in frozen_resonators(cfg, 1.0, w_rotor)
    ]
    pi = abs(DiscreteLoop(cfg, 1.0, w_rotor).torque_to_speed(w_rad_s))
    mprc = abs(DiscreteLoop(cfg, 1.0, w_rotor, running).torque_to_speed(w_rad_s))
    return float(20 * math.log10(mprc / pi))


def suppression_gap(cfg: Config, calibration: DisturbanceCalibration, quick: bool = False) -> dict:
    """Every candidate at both rotor speeds, and the detuned resonators of the linear model.

    Parameters
    ----------
    cfg : Config - the realistic-sensor configuration
    calibration : DisturbanceCalibration - the disturbances calibrated to the experiment
    quick : bool - the shorter case 2 runs

    Returns
    -------
    dict
        ``{"candidates": [{"name", "by_rpm": {rpm: {"change_dB": [60 omega, Omega], "pi_rad_s",
        "mprc_rad_s", "mprc_max_error_rad_s"}}}], "detuning": [{"error", "by_rpm": {rpm:
        {"change_dB": [60 omega, Omega]}}}]}``, rpm as text.
    """
    w60 = 6.0 * cfg["motor.pole_pairs"]  # at omega = 1 rad/s
    candidates = [
        {
            "name": c.name,
            "by_rpm": {str(rpm): c.run(calibration.config(cfg, rpm), rpm, quick) for rpm in ROTOR_RPMS},
        }
        for c in CANDIDATES
    ]
    detuning = [
        {
            "error": e,
            "by_rpm": {
                str(rpm): {"change_dB": [_detuned_change_db(cfg, rpm, w, e) for w in (w60, rpm * RPM)]}
                for rpm in ROTOR_RPMS
            },
        }
        for e in DETUNINGS
    ]
    return {"candidates": candidates, "detuning": detuning}
