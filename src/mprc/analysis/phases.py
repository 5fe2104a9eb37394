"""arg G' per resonator, the emergence margin of eqs. (23)/(33), and the runs of frequencies where it holds.

Each resonator of the bank sees the baseline loop G' from its injection point to its error (eqs.
19, 29): a current-loop one the current loop (`DiscreteLoop.current_prime`, the q axis), a speed-loop
one the speed loop (`DiscreteLoop.speed_prime`). Its resonant root
leaves +-j w0 into the stable region iff ``-pi/2 < arg G'(w0) + theta < pi/2`` (eqs. 23, 33),
and the small-gain damping is largest at ``theta = -arg G'(w0)``.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from mprc.analysis.continuous import current_loop, speed_loop
from mprc.analysis.loop_cache import baseline, g_prime
from mprc.analysis.resonators import NOMINAL_OMEGA_RAD_S, operating_speed, resonator_def
from mprc.config import Config

__all__ = [
    "MODELS",
    "check_model",
    "resonator_phases",
    "wrap_angle",
    "phase_margin_deg",
    "admissible_intervals",
]

#: the loop models a design can use
MODELS = ("discrete", "continuous")


def check_model(model: str) -> None:
    """ValueError unless ``model`` is one of `MODELS`."""
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is invalid: expected one of {', '.join(MODELS)}")


def resonator_phases(
    cfg: Config,
    name: str,
    freqs_rad_s,
    model: str = "discrete",
    nominal_omega_rad_s: float = NOMINAL_OMEGA_RAD_S,
) -> np.ndarray:
    """arg G'(w0) [rad] that resonator ``name`` sees at each resonant frequency, unwrapped along ``freqs_rad_s``.

    Discrete (default): `DiscreteLoop.current_prime` (to ``i_q - iq_ref``) or `DiscreteLoop.speed_prime`
    (to the measured speed) of the PI loop at the operating speed of `operating_speed`; continuous:
    eq. (19) or eq. (29). At ``w0 = 0`` (the rotor at rest) G' vanishes and the phase is its limit
    from above (taken at 1e-3 of the largest frequency, or 1e-3 rad/s).

    Parameters
    ----------
    cfg : Config
    name : str
        A resonator of the bank.
    freqs_rad_s : array_like
        Increasing resonant frequencies [rad/s], below the resonator loop's Nyquist frequency.
    model : {"discrete", "continuous"}
    nominal_omega_rad_s : float
        Gimbal speed for the external-angle resonators [rad/s].

    Returns
    -------
    ndarray
        Phase [rad], the shape of ``freqs_rad_s``.
    """
    d = resonator_def(cfg, name)
    check_model(model)
    w = np.atleast_1d(np.asarray(freqs_rad_s, dtype=float))
    if np.any(np.diff(w) <= 0) or np.any(w < 0):
        raise ValueError("freqs_rad_s must be non-negative and strictly increasing")
    floor = 1e-3 * max(float(w.max()), 1.0)
    w_eval = np.maximum(w, floor)
    current = d.loop == "current"
    if model == "continuous":
        G = current_loop(cfg).Gcq0_prime if current else speed_loop(cfg).Gcv0_prime
        response = np.asarray(ct.evalfr(G, 1j * w_eval), dtype=complex)
    elif d.external and not current:
        response = baseline(cfg, nominal_omega_rad_s).speed_prime(w_eval)
    else:
        omegas = operating_speed(cfg, name, w, nominal_omega_rad_s)
        response = np.array([g_prime(cfg, d.loop, float(o), float(x)) for o, x in zip(omegas, w_eval)])
    phase = np.unwrap(np.angle(response))
    return phase.reshape(np.shape(freqs_rad_s)) if np.ndim(freqs_rad_s) else float(phase[0])


def wrap_angle(angle_rad):
    return math.pi - np.mod(math.pi - np.asarray(angle_rad, dtype=float), 2 * math.pi)


def phase_margin_deg(phase_rad, theta_rad):
    """Margin of eqs. (23)/(33): 90 - |arg G' + theta| in degrees (wrapped), positive when stable for small eps."""
    return 90.0 - np.degrees(np.abs(wrap_angle(np.asarray(phase_rad) + np.asarray(theta_rad))))


def admissible_intervals(freqs_rad_s, ok) -> list[tuple[float, float]]:
    """Maximal runs of ``freqs_rad_s`` where ``ok`` holds, as ``[(first, last), ...]`` [rad/s]."""
    w, ok = np.asarray(freqs_rad_s, dtype=float), np.asarray(ok, dtype=bool)
    out, start = [], None
    for i, flag in enumerate(ok):
        if flag and start is None:
            start = i
        if start is not None and (not flag or i == len(ok) - 1):
            end = i if flag else i - 1
            out.append((float(w[start]), float(w[end])))
            start = None
    return out
