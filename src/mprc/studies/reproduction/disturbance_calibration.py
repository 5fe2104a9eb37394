"""Disturbance amplitudes from the paper's PI results: the predicted PI amplitudes, inverted.

Under PI the loop is linear in the disturbance, so a harmonic of amplitude T [N m] at w gives a
speed harmonic |G(w)| T, with G the discrete loop's torque-to-true-speed response
(``DiscreteLoop.torque_to_speed``, the loop the simulator runs). The paper reports the speed
amplitudes; dividing by |G| gives the torques:

- the 60 omega torque (cogging) from the 60 rad/s ripple at omega = 1 rad/s;
- J_r A_r of the gyro torque J_r A_r Omega^2 sin(Omega t) from the ripple at Omega, separately
  at 6000 and 10000 rpm (the paper's numbers do not follow Omega^2 through the 1 kHz loop).

The linear inversion leaves out what the flux harmonics add at 60 omega (their torque through the
60 omega current the speed loop sets against the cogging, about 3%); two fixed-point passes with
the full prediction (`mprc.analysis.prediction.predict_harmonics`, every configured disturbance and its
second-order products) take that out.

One calibration targets the simulation section (4.2: peak-to-peak values, halved), the other
the experiment's Tables 3-4, on the loop of the ``realistic`` sensors.
"""

from __future__ import annotations

from dataclasses import dataclass

from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.prediction import predict_harmonics
from mprc.config import Config
from mprc.studies.reproduction.paper import SIMULATION, TABLE3
from mprc.units import RPM

__all__ = ["DisturbanceCalibration", "calibrate_disturbances", "ROTOR_RPMS"]

ROTOR_RPMS = (6000, 10000)


@dataclass(frozen=True)
class DisturbanceCalibration:
    """Calibrated disturbance amplitudes and the paper values they reproduce.

    Attributes
    ----------
    source : str - ``simulation`` (section 4.2) or ``experiment`` (Tables 3-4)
    cogging_T_Nm : float - amplitude of the 60 omega torque [N m]
    JrAr_kgm2 : dict of int -> float - J_r A_r at each rotor speed [kg m^2], keyed by rpm
    targets_rad_s : dict of str -> float - the speed amplitudes used [rad/s]
    gains_rad_s_per_Nm : dict of str -> float - |G(w)| at each target [rad/s per N m]
    """

    source: str
    cogging_T_Nm: float
    JrAr_kgm2: dict[int, float]
    targets_rad_s: dict[str, float]
    gains_rad_s_per_Nm: dict[str, float]

    def config(self, cfg: Config, rotor_rpm: float) -> Config:
        """``cfg`` with these amplitudes (J_r A_r of the nearest calibrated rotor speed)."""
        rpm = min(self.JrAr_kgm2, key=lambda r: abs(r - rotor_rpm))
        return cfg.replace({"cogging[1].T_Nm": self.cogging_T_Nm, "rotor.JrAr_kgm2": self.JrAr_kgm2[rpm]})

    def as_dict(self) -> dict:
        return {
            "source": self.source,
            "cogging_T_Nm": self.cogging_T_Nm,
            "JrAr_kgm2": {str(k): v for k, v in self.JrAr_kgm2.items()},
            "targets_rad_s": self.targets_rad_s,
            "gains_rad_s_per_Nm": self.gains_rad_s_per_Nm,
        }


def _targets(source: str) -> dict[str, float]:
    if source == "simulation":
        return {
            "60": SIMULATION["pp_60_at_1"] / 2,
            **{str(rpm): SIMULATION["pp_rotor"][rpm] / 2 for rpm in ROTOR_RPMS},
        }
    if source == "experiment":
        pi = {rpm: amps for method, rpm, amps in TABLE3 if method == "PI"}
        return {"60": pi[10000][60.0], "6000": pi[6000][628.0], "10000": pi[10000][1047.0]}
    raise ValueError(f"source = {source!r} is invalid: expected 'simulation' or 'experiment'")


def calibrate_disturbances(cfg: Config, source: str, passes: int = 2) -> DisturbanceCalibration:
    """Invert the predicted PI amplitudes of ``cfg``'s loop at omega = 1 rad/s onto ``source``'s values."""
    targets = _targets(source)
    gains: dict[str, float] = {}
    jrar: dict[int, float] = {}
    for rpm in ROTOR_RPMS:
        w_rotor = rpm * RPM
        loop = DiscreteLoop(cfg, 1.0, w_rotor)
        gains["60"] = float(abs(loop.torque_to_speed(60.0)))
        gains[str(rpm)] = float(abs(loop.torque_to_speed(w_rotor)))
        jrar[rpm] = targets[str(rpm)] / (gains[str(rpm)] * w_rotor**2)
    cal = DisturbanceCalibration(source, targets["60"] / gains["60"], jrar, targets, gains)
    w60 = 6.0 * cfg["motor.pole_pairs"]
    for _ in range(passes):
        scale60 = []
        for rpm in ROTOR_RPMS:
            w_rotor = rpm * RPM
            pred = predict_harmonics(cal.config(cfg, rpm), 1.0, w_rotor, signals=("omega_rad_s",))
            scale60.append(targets["60"] / pred.amplitude("omega_rad_s", w60))
            jrar[rpm] *= targets[str(rpm)] / pred.amplitude("omega_rad_s", w_rotor)
        cal = DisturbanceCalibration(
            source, cal.cogging_T_Nm * sum(scale60) / len(scale60), jrar, targets, gains
        )
    return cal
