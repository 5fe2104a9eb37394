"""The alternatives' loops on the discrete model: the ESO-compensated speed loop's margins and the
repetitive controller's per-harmonic stability condition (issue 13).

Both use the lifted 1 kHz plant of `mprc.analysis.DiscreteLoop` (the simulator's structure: the
20 kHz current loop, delays and speed chain), so that they say what the simulator will do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from mprc.analysis.discrete import lifted_state_space
from mprc.analysis.lifted import PeriodicLoop
from mprc.config import Config
from mprc.sim.kernel import rc_defs

__all__ = ["EsoLoop", "eso_loop", "RcCheck", "rc_check", "rc_checks"]


def _plant(cfg: Config, omega_rad_s: float) -> ct.StateSpace:
    """iq_ref at the speed instants [A] -> measured speed [rad/s], the speed PI out of the loop."""
    plant = PeriodicLoop(cfg, omega_rad_s, (), speed_pi=False)
    return lifted_state_space(plant, plant.monodromy())


def _pi_c(cfg: Config) -> float:
    """c of the speed PI's form: ``Gv(z) = Kvp + c Kvi Tv + Kvi Tv / (z - 1)`` (DiscreteLoop.speed_open_loop_ss)."""
    return {"backward": 1.0, "forward": 0.0, "tustin": 0.5}[cfg["speed.form"]]


def _speed_pi_response(cfg: Config, z: np.ndarray) -> np.ndarray:
    """Gv(z) of the speed PI [A per rad/s]."""
    tv, kvi = cfg.T_speed_s, cfg["speed.K_i_A_per_rad"]
    return cfg["speed.K_p_As_per_rad"] + _pi_c(cfg) * kvi * tv + kvi * tv / (z - 1.0)


@dataclass(frozen=True)
class EsoLoop:
    """The speed loop with the ESO's compensation, broken at iq_ref, on the lifted discrete model.

    Attributes
    ----------
    bandwidth_rad_s : float - the observer's w_o [rad/s]
    spectral_radius : float - of the closed loop's eigenvalues; below 1: stable [-]
    phase_margin_deg : float - at the gain crossover wcp (NaN: no crossover) [deg]
    crossover_rad_s : float - wcp, where |L| = 1 [rad/s]
    gain_margin_db : float - at the phase crossover (inf: none) [dB]
    """

    bandwidth_rad_s: float
    spectral_radius: float
    phase_margin_deg: float
    crossover_rad_s: float
    gain_margin_db: float

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0


def _eso_controller(cfg: Config, bandwidth_rad_s: float, b0: float) -> ct.StateSpace:
    """u = Gv(-y) - z2 / b0 (ref = 0) as a state space y [rad/s] -> u [A], states z1, z2, w, u[n-1]:
    exactly the twin's arithmetic (mprc.sim.twin.Eso, the PI in its form), linear once primed."""
    ts, kvi = cfg.T_speed_s, cfg["speed.K_i_A_per_rad"]
    beta = math.exp(-bandwidth_rad_s * ts)
    l1, l2 = 1.0 - beta * beta, (1.0 - beta) ** 2 / ts
    kp = cfg["speed.K_p_As_per_rad"] + _pi_c(cfg) * kvi * ts
    # p = z1 + Ts z2 + Ts b0 up; z1' = (1 - l1) p + l1 y; z2' = z2 + l2 (y - p); w' = w - Kvi Ts y;
    # u = -kp y + w - z2' / b0; up' = u
    p_row = np.array([1.0, ts, 0.0, ts * b0])
    z1n = (1 - l1) * p_row
    z2n = np.array([0.0, 1.0, 0.0, 0.0]) - l2 * p_row
    u_row = np.array([0.0, 0.0, 1.0, 0.0]) - z2n / b0
    A = np.vstack([z1n, z2n, [0.0, 0.0, 1.0, 0.0], u_row])
    B = np.array([[l1], [l2], [-kvi * ts], [-kp - l2 / b0]])
    C = u_row[None, :]
    D = np.array([[-kp - l2 / b0]])
    return ct.ss(A, B, C, D, ts)


def eso_loop(cfg: Config, omega_rad_s: float = 1.0, bandwidth_rad_s: float | None = None,
             model: Config | None = None) -> EsoLoop:
    """Stability and margins of the ESO-compensated speed loop at gimbal speed ``omega_rad_s``.

    Parameters
    ----------
    cfg : Config
        The plant (and, without ``model``, the controller's b0 = K_T / J).
    omega_rad_s : float
        Operating gimbal speed [rad/s].
    bandwidth_rad_s : float, optional
        w_o [rad/s]; default ``eso.bandwidth_rad_s``.
    model : Config, optional
        The configuration the controller is designed from (a plant mismatch).

    Returns
    -------
    EsoLoop
    """
    ctrl = model or cfg
    w_o = float(bandwidth_rad_s if bandwidth_rad_s is not None else ctrl["eso.bandwidth_rad_s"])
    b0 = ctrl["motor.K_T_Nm_per_A"] / ctrl["gimbal.J_kgm2"]
    plant = _plant(cfg, omega_rad_s)
    k = _eso_controller(ctrl, w_o, b0)
    closed = ct.feedback(plant, k, sign=1)  # u = K y: positive feedback of K
    rho = float(np.abs(np.linalg.eigvals(closed.A)).max())
    gm, pm, wcg, wcp = ct.margin(-k * plant)
    return EsoLoop(w_o, rho, float(pm) if np.isfinite(wcp) else math.nan, float(wcp),
                   20 * math.log10(gm) if np.isfinite(gm) and gm > 0 else math.inf)


@dataclass(frozen=True)
class RcCheck:
    """The repetitive controller's stability condition on one table at one speed.

    ``factor[h]`` = |q (1 - k_r a_h T(e^{j w_h Ts}) e^{j w_h m Ts})| for the table's harmonics
    h = 1 .. N/2 below the speed loop's Nyquist frequency, a_h = sinc^4(h / N) (linear interpolation,
    read and written), T the complementary sensitivity of the discrete loop (from the PI's error
    input to the measured speed). Each harmonic's per-period update converges when its factor is
    below 1 (the small-gain condition of plug-in RC, per harmonic; Tomizuka et al. 1989).

    Attributes
    ----------
    angle : str - the table's angle (mechanical, external)
    order : int - periods per turn of that angle
    speed_rad_s : float - the angle source's speed (|omega| or |Omega|) [rad/s]
    harmonics : ndarray of int - h
    frequency_rad_s : ndarray - w_h = h order speed [rad/s]
    factor : ndarray - the convergence factor per period [-]
    bins_per_sample : float - |dphi| N / 2 pi; above 1 the update skips bins [-]
    """

    angle: str
    order: int
    speed_rad_s: float
    harmonics: np.ndarray
    frequency_rad_s: np.ndarray
    factor: np.ndarray
    bins_per_sample: float

    @property
    def worst(self) -> tuple[int, float, float]:
        """(h, w_h [rad/s], factor) of the largest factor."""
        if not self.factor.size:
            return (0, math.nan, 0.0)
        i = int(np.argmax(self.factor))
        return int(self.harmonics[i]), float(self.frequency_rad_s[i]), float(self.factor[i])

    @property
    def stable(self) -> bool:
        return bool(np.all(self.factor < 1.0))


def rc_check(cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float = 0.0, index: int = 0) -> RcCheck:
    """The condition for table ``index`` of `mprc.sim.kernel.rc_defs` at the given speeds."""
    d = rc_defs(cfg)[index]
    ts = cfg.T_speed_s
    speed = abs(rotor_speed_rad_s if d.angle == "external" else omega_rad_s)
    h = np.arange(1, d.n_bins // 2 + 1)
    w = h * d.order * speed
    keep = (w * ts < math.pi) & (w > 0)
    h, w = h[keep], w[keep]
    z = np.exp(1j * w * ts)
    plant = _plant(cfg, omega_rad_s)
    p = np.array([complex(plant(zz)) for zz in z])
    gv = _speed_pi_response(cfg, z)
    t = gv * p / (1.0 + gv * p)
    a = np.sinc(h / d.n_bins) ** 4
    factor = np.abs(d.q * (1.0 - d.gain * a * t * np.exp(1j * w * d.lead_samples * ts)))
    return RcCheck(d.angle, d.order, speed, h, w, factor, d.order * speed * ts * d.n_bins / (2 * math.pi))


def rc_checks(cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float = 0.0) -> list[RcCheck]:
    """`rc_check` of every table of ``cfg``."""
    return [rc_check(cfg, omega_rad_s, rotor_speed_rad_s, i) for i in range(len(rc_defs(cfg)))]
