"""Continuous-time baseline loops and the resonator stability analysis of eqs. (18)-(33)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from mprc.config import Config
from mprc.config.schedules import Schedule

__all__ = [
    "CURRENT_MODELS",
    "CurrentLoop",
    "SpeedLoop",
    "current_loop",
    "speed_loop",
    "phase_shift_resonator",
    "stability_margin",
    "emergence_angle",
    "root_locus",
    "largest_stable_gain",
    "auto_schedule_continuous",
]

CURRENT_MODELS = ("full", "first_order")

_S = ct.tf("s")


@dataclass(frozen=True)
class CurrentLoop:
    """The baseline PI q-axis current loop (Fig. 4 without the resonators).

    Attributes
    ----------
    Gi : control.TransferFunction
        Closed loop iq_ref [A] -> iq [A], Giq Gp Pe / (1 + Giq Gp Pe).
    Gcq0 : control.TransferFunction
        Eq. (18): back-EMF disturbance de [V] -> iq [A], -Pe / (1 + Pe Giq Gp).
    Gcq0_prime : control.TransferFunction
        Eq. (19): voltage injected at uq [V] (the resonators' output) -> iq [A],
        Gp Pe / (1 + Pe Giq Gp).
    """

    Gi: ct.TransferFunction
    Gcq0: ct.TransferFunction
    Gcq0_prime: ct.TransferFunction


@dataclass(frozen=True)
class SpeedLoop:
    """The baseline PI speed loop with the current loop closed (Fig. 5 without the resonators).

    Attributes
    ----------
    Gi : control.TransferFunction
        Current-loop model iq_ref [A] -> iq [A] used inside the speed loop.
    Gcv0 : control.TransferFunction
        Eq. (28): disturbance torque [N m] -> omega [rad/s], -Pm / (1 + KT Pm Gi Gv).
    Gcv0_prime : control.TransferFunction
        Eq. (29) with KT: current injected at iq_ref [A] (the resonators' output) -> omega
        [rad/s], KT Gi Pm / (1 + KT Pm Gi Gv). The paper's eq. (29) omits KT, which scales
        the magnitude (and so the resonator gain) but leaves every phase unchanged.
    open_loop : control.TransferFunction
        Speed loop gain KT Pm Gi Gv [dimensionless], for margins.
    """

    Gi: ct.TransferFunction
    Gcv0: ct.TransferFunction
    Gcv0_prime: ct.TransferFunction
    open_loop: ct.TransferFunction


def current_loop(cfg: Config) -> CurrentLoop:
    """Baseline current-loop transfer functions, eqs. (18) and (19).

    Giq = Kqp + Kqi/s, Gp = 1/(Tpwm s + 1) with Tpwm = 1/``sampling.f_current_Hz`` (the
    paper's Kpwm = 1: the inverter is unity gain with a lag), Pe = 1/(L_q s + R_s).

    Parameters
    ----------
    cfg : Config
        Uses ``motor.L_q_H``, ``motor.R_s_ohm``, ``current.K_p_V_per_A``,
        ``current.K_i_V_per_As`` and ``sampling.f_current_Hz``.

    Returns
    -------
    CurrentLoop
    """
    Giq = cfg["current.K_p_V_per_A"] + cfg["current.K_i_V_per_As"] / _S
    Gp = 1 / (cfg.T_current_s * _S + 1)
    Pe = 1 / (cfg["motor.L_q_H"] * _S + cfg["motor.R_s_ohm"])
    return CurrentLoop(
        Gi=ct.feedback(Giq * Gp * Pe, 1),
        Gcq0=-ct.feedback(Pe, Giq * Gp),
        Gcq0_prime=ct.feedback(Gp * Pe, Giq),
    )


def speed_loop(cfg: Config, current_model: str = "full") -> SpeedLoop:
    """Baseline speed-loop transfer functions, eqs. (28) and (29).

    Pm = 1/(J s + B), Gv = Kvp + Kvi/s, KT the torque constant.

    Parameters
    ----------
    cfg : Config
        Uses the fields of `current_loop` and ``gimbal.J_kgm2``, ``gimbal.B_Nms_per_rad``,
        ``motor.K_T_Nm_per_A``, ``speed.K_p_As_per_rad``, ``speed.K_i_A_per_rad``.
    current_model : {"full", "first_order"}
        ``full``: Gi is the closed PI current loop of `current_loop`. ``first_order``: Gi =
        1/(s/w_b + 1) with w_b the full loop's -3 dB bandwidth [rad/s], the paper's "current
        loop taken as a first-order system" (section 3.3).

    Returns
    -------
    SpeedLoop
    """
    if current_model not in CURRENT_MODELS:
        raise ValueError(
            f"current_model = {current_model!r} is invalid: expected one of {', '.join(CURRENT_MODELS)}"
        )
    Gi = current_loop(cfg).Gi
    if current_model == "first_order":
        Gi = 1 / (_S / float(ct.bandwidth(Gi)) + 1)
    KT = cfg["motor.K_T_Nm_per_A"]
    Pm = 1 / (cfg["gimbal.J_kgm2"] * _S + cfg["gimbal.B_Nms_per_rad"])
    Gv = cfg["speed.K_p_As_per_rad"] + cfg["speed.K_i_A_per_rad"] / _S
    return SpeedLoop(
        Gi=Gi,
        Gcv0=-ct.feedback(Pm, KT * Gi * Gv),
        Gcv0_prime=ct.feedback(KT * Gi * Pm, Gv),
        open_loop=KT * Pm * Gi * Gv,
    )


def phase_shift_resonator(w0_rad_s: float, theta_rad: float) -> ct.TransferFunction:
    """Eq. (12): (s cos theta - w0 sin theta) / (s^2 + w0^2) [s].

    Parameters
    ----------
    w0_rad_s : float
        Resonant frequency w0 [rad/s].
    theta_rad : float
        Phase shift theta [rad].
    """
    return ct.tf([math.cos(theta_rad), -w0_rad_s * math.sin(theta_rad)], [1.0, 0.0, w0_rad_s**2])


def _response(G: ct.TransferFunction, w_rad_s) -> np.ndarray:
    """G(j w) for any shape of ``w_rad_s`` [rad/s]."""
    w = np.asarray(w_rad_s, dtype=float)
    return np.asarray(ct.evalfr(G, 1j * w.ravel()), dtype=complex).reshape(w.shape)


def _wrap_pi(angle_rad):
    """Angle wrapped to (-pi, pi] [rad]."""
    return math.pi - np.mod(math.pi - angle_rad, 2 * math.pi)


def stability_margin(G_prime: ct.TransferFunction, w0_rad_s, theta_rad):
    """Emergence condition of eqs. (23) and (33) for a resonator at w0 with phase theta.

    The resonator's root leaves +-j w0 into the left half-plane iff
    -pi/2 < arg G'(j w0) + theta < pi/2.

    Parameters
    ----------
    G_prime : control.TransferFunction
        Baseline loop from the resonator's injection point to the controlled variable,
        e.g. ``CurrentLoop.Gcq0_prime`` or ``SpeedLoop.Gcv0_prime``.
    w0_rad_s : float or array_like
        Resonant frequency [rad/s].
    theta_rad : float or array_like
        Phase shift [rad], broadcast against ``w0_rad_s``.

    Returns
    -------
    phase_rad : ndarray
        arg G'(j w0) + theta wrapped to (-pi, pi] [rad].
    margin_rad : ndarray
        pi/2 - |phase_rad| [rad]: positive when the condition holds. Use `numpy.degrees`
        for degrees.
    """
    phase = _wrap_pi(np.angle(_response(G_prime, w0_rad_s)) + np.asarray(theta_rad, dtype=float))
    return phase, math.pi / 2 - np.abs(phase)


def emergence_angle(G_prime: ct.TransferFunction, w0_rad_s, theta_rad):
    """Angle of emergence of the root at +j w0, eqs. (22) and (32).

    ds/deps at eps = 0 is -(cos theta + j sin theta)/2 G'(j w0); the root enters the left
    half-plane iff its argument lies in (pi/2, 3 pi/2) (eqs. 21, 31).

    Parameters
    ----------
    G_prime : control.TransferFunction
        Baseline loop from the resonator's injection point to the controlled variable.
    w0_rad_s : float or array_like
        Resonant frequency [rad/s].
    theta_rad : float or array_like
        Phase shift [rad].

    Returns
    -------
    ndarray
        arg(ds/deps) in [0, 2 pi) [rad].
    """
    slope = -np.exp(1j * np.asarray(theta_rad, dtype=float)) / 2 * _response(G_prime, w0_rad_s)
    return np.mod(np.angle(slope), 2 * math.pi)


def _resonator_loop(G_prime, w0_rad_s, theta_rad):
    """Open loop Gr(s) G'(s) whose root locus in eps is eq. (20)/(30) for one resonator."""
    return phase_shift_resonator(w0_rad_s, theta_rad) * G_prime


def root_locus(G_prime: ct.TransferFunction, w0_rad_s: float, theta_rad: float, eps) -> np.ndarray:
    """Closed-loop roots of one resonator on the baseline loop, for each gain in ``eps``.

    The roots of (s^2 + w0^2) + eps (s cos theta - w0 sin theta) G'(s) = 0 with G''s
    denominator multiplied through (eq. 20/30 with one resonator), so the baseline poles are
    included.

    Parameters
    ----------
    G_prime : control.TransferFunction
        Baseline loop from the resonator's injection point to the controlled variable.
    w0_rad_s : float
        Resonant frequency [rad/s].
    theta_rad : float
        Phase shift [rad].
    eps : array_like
        Resonator gains eps [unit of G''s input per unit of its output, per second].

    Returns
    -------
    ndarray of complex, shape (len(eps), n)
        Roots [rad/s], one row per gain.
    """
    gains = np.atleast_1d(np.asarray(eps, dtype=float))
    return ct.root_locus_map(_resonator_loop(G_prime, w0_rad_s, theta_rad), gains=gains).loci


def largest_stable_gain(
    G_prime: ct.TransferFunction, w0_rad_s: float, theta_rad: float, eps_max: float = 1e9, rtol: float = 1e-6
) -> float:
    """Largest eps for which one resonator keeps all closed-loop roots in the left half-plane.

    Scans gains from ``eps_max * 1e-12`` to ``eps_max`` (20 per decade) for the first one with
    a root in the closed right half-plane, then bisects (geometrically) on the sign of the
    largest real part of `root_locus`.

    Parameters
    ----------
    G_prime, w0_rad_s, theta_rad
        The loop, resonant frequency [rad/s] and phase shift [rad], as `root_locus` takes them.
    eps_max : float
        Upper end of the search [unit of eps].
    rtol : float
        Relative width of the final bracket.

    Returns
    -------
    float
        The stability limit [unit of eps]; 0.0 if the smallest gain scanned is already
        unstable (the emergence condition fails), ``inf`` if no gain up to ``eps_max`` is.
    """
    loop = _resonator_loop(G_prime, w0_rad_s, theta_rad)

    def unstable(gains):
        return ct.root_locus_map(loop, gains=np.atleast_1d(gains)).loci.real.max(axis=1) >= 0

    grid = np.geomspace(eps_max * 1e-12, eps_max, 12 * 20 + 1)
    bad = np.flatnonzero(unstable(grid))
    if bad.size == 0:
        return math.inf
    if bad[0] == 0:
        return 0.0
    lo, hi = grid[bad[0] - 1], grid[bad[0]]
    while hi / lo - 1 > rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if unstable(mid)[0] else (mid, hi)
    return float(lo)


def auto_schedule_continuous(G_prime: ct.TransferFunction, freqs_rad_s) -> Schedule:
    """Phase schedule theta(w0) = -arg G'(j w0), the most damped resonant mode (docs/model.md).

    Parameters
    ----------
    G_prime : control.TransferFunction
        Baseline loop from the resonator's injection point to the controlled variable.
    freqs_rad_s : array_like
        Increasing resonant frequencies to tabulate [rad/s], dense enough to unwrap the phase.

    Returns
    -------
    Schedule
        Linearly interpolated theta [rad] with the phase unwrapped along ``freqs_rad_s``.
    """
    w = np.asarray(freqs_rad_s, dtype=float)
    theta = -np.unwrap(np.angle(_response(G_prime, w)))
    return Schedule(tuple(w), tuple(theta), interpolate=True)
