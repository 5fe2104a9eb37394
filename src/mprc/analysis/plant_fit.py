"""Physical parameters fitted to measured frequency responses, with their uncertainty.

- The mechanics from the response of the measured speed to the measured q current,
  ``K_T e^{-s tau} / (J s + B)`` with the current held over each sample of the log (period T:
  the zero-order-hold form ``K_T (1 - c) / (B (e^{sT} - c)) e^{-s tau}``, c = e^{-B T / J}): the gain sets ``J / K_T`` (K_T is taken from the
  configuration: a speed log alone cannot tell it from J; B given), the phase the loop's delay tau
  (sensor chain, sample and hold, speed-command delay).
- The closed current loop ``iq / iq_ref`` as ``e^{-s tau_i} / (s / w_b + 1)``, its bandwidth w_b.
- Viscous and Coulomb friction from the static balance over speed plateaus, ``K_T mean(iq) =
  B mean(omega) + T_c sign(omega)`` (`static_friction`: two speeds at least).

Each fit is ``scipy.optimize.least_squares`` of the log-ratio of model to measurement, its real
part the gain's relative error and its imaginary part the phase error, each point weighted by
the inverse of its random error (`mprc.analysis.frf_estimate.Frf.relative_error`); the
covariance of the parameters is ``s^2 (J^T J)^-1`` with J the Jacobian at the optimum and s^2
the residuals' variance per degree of freedom.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from mprc.analysis.frf_estimate import Frf
from mprc.analysis.order_tracking import track_orders

__all__ = ["Estimate", "fit_mechanics", "fit_current_loop", "static_friction"]


@dataclass(frozen=True)
class Estimate:
    """A fitted parameter: its value and standard deviation, in the unit its name gives."""

    value: float
    std: float

    def as_dict(self) -> dict:
        return {"value": self.value, "std": self.std}


def _fit(model, frf: Frf, mask, x0, lower, upper) -> tuple[list[Estimate], float]:
    """Weighted log-ratio least squares of ``model(params, s)`` to ``frf`` at ``mask``; the
    estimates and the residuals' rms (1 when the errors are as the coherence predicts)."""
    s = 1j * frf.frequency_rad_s[mask]
    weight = 1.0 / np.maximum(frf.relative_error[mask], 1e-6)
    measured = frf.response[mask]

    def residuals(p):
        e = np.log(model(p, s) / measured)
        return np.concatenate([e.real * weight, e.imag * weight])

    scale = np.asarray(x0, dtype=float)
    fit = least_squares(
        lambda q: residuals(q * scale),
        np.ones(len(x0)),
        bounds=(np.array(lower) / scale, np.array(upper) / scale),
    )
    dof = max(fit.fun.size - len(x0), 1)
    s2 = float(fit.fun @ fit.fun) / dof
    cov = s2 * np.linalg.pinv(fit.jac.T @ fit.jac)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0)) * scale
    return [Estimate(float(v), float(d)) for v, d in zip(fit.x * scale, std)], float(np.sqrt(s2))


def fit_mechanics(
    frf: Frf, K_T_Nm_per_A: float, J0_kgm2: float, B_Nms_per_rad: float, hold_s: float, mask=None
) -> dict:
    """J [kg m^2] and tau [s] of ``K_T e^{-s tau} / (J s + B)``, the current held over ``hold_s`` [s]
    (the log's period), fitted to ``frf`` (measured speed per measured q current), starting from the
    configuration's J0, with B given (`static_friction`'s, or the configuration's: above B / J the
    response does not show it, and a free B trades against tau and J).

    Returns
    -------
    dict
        ``J_kgm2``, ``delay_s`` (each an `Estimate`) and ``residual_rms``.
    """
    mask = np.ones(frf.frequency_rad_s.size, bool) if mask is None else mask
    B = max(B_Nms_per_rad, 1e-12)

    def model(p, s):
        J, tau = p
        a = B * hold_s / J
        step = -np.expm1(-a) / B if a > 1e-9 else hold_s / J * (1 - a / 2)  # (1 - c) / B
        return K_T_Nm_per_A * step * np.exp(-s * tau) / (np.exp(s * hold_s) - np.exp(-a))

    (J, tau), rms = _fit(model, frf, mask, [J0_kgm2, 1e-3], [0, 0], [np.inf, 1.0])
    return {"J_kgm2": J, "delay_s": tau, "residual_rms": rms}


def fit_current_loop(frf: Frf, bandwidth0_rad_s: float, mask=None) -> dict:
    """w_b [rad/s] and tau_i [s] of ``e^{-s tau_i} / (s / w_b + 1)`` fitted to ``frf`` (iq / iq_ref).

    Returns
    -------
    dict
        ``bandwidth_rad_s``, ``delay_s`` (each an `Estimate`) and ``residual_rms``.
    """
    mask = np.ones(frf.frequency_rad_s.size, bool) if mask is None else mask

    def model(p, s):
        wb, tau = p
        return np.exp(-s * tau) / (s / wb + 1)

    (wb, tau), rms = _fit(model, frf, mask, [bandwidth0_rad_s, 1e-4], [1e-3, 0], [np.inf, 1.0])
    return {"bandwidth_rad_s": wb, "delay_s": tau, "residual_rms": rms}


def static_friction(
    omega_ref_rad_s,
    omega_rad_s,
    iq_A,
    K_T_Nm_per_A,
    min_samples: int = 100,
    t_s=None,
    angle_rad=None,
    orders=(),
) -> dict | None:
    """B [N m s/rad] and T_c [N m] of ``K_T mean(iq) = B mean(omega) + T_c sign(mean(omega))`` over the
    speed plateaus of a log: the runs of a constant speed reference of at least ``min_samples``
    samples (NaN: none), each its second half (the step's transient out), the torque's ripple at ``orders`` of
    ``angle_rad`` (at the times ``t_s``) fitted and taken out of each (a mean over a part of a
    period of the cogging would not be its mean). Weighted least squares, each plateau's weight the inverse variance of its
    mean torque (its samples taken as independent). None with fewer than two plateaus whose mean
    speeds differ by 10 % or more: a dynamic excitation at one speed does not show B (B / J is far
    below the band) nor tell T_c from B omega. ``K_T_Nm_per_A``: the torque per ampere [N m/A], a
    number or one per sample (where it varies with the angle).

    Returns
    -------
    dict or None
        ``B_Nms_per_rad``, ``T_coulomb_Nm`` (each an `Estimate`) and ``plateaus`` (how many).
    """
    ref = np.asarray(omega_ref_rad_s, float)
    w, torque = np.asarray(omega_rad_s, float), K_T_Nm_per_A * np.asarray(iq_A, float)
    edges = np.concatenate(([0], np.flatnonzero(np.diff(ref) != 0) + 1, [ref.size]))
    rows = []
    for a, b in zip(edges[:-1], edges[1:]):
        if b - a >= min_samples and np.isfinite(ref[a]) and ref[a] != 0:
            half = slice((a + b) // 2, b)
            n = b - (a + b) // 2
            x = torque[half]
            if angle_rad is not None and len(orders):
                angle = np.asarray(angle_rad, float)[half]
                tracked = [k for k in orders if np.ptp(k * angle) >= 2 * np.pi]
                for c in track_orders(np.asarray(t_s, float)[half], x, angle, tracked) if tracked else []:
                    x = x - c.amplitude * np.sin(c.order * angle + c.phase_rad)
            rows.append((w[half].mean(), x.mean(), x.std() / np.sqrt(n)))
    speeds = sorted(abs(r[0]) for r in rows)
    if len(rows) < 2 or speeds[-1] < 1.1 * speeds[0]:
        return None
    w_mean, t_mean, se = (np.array(c) for c in zip(*rows))
    A = np.column_stack([w_mean, np.sign(w_mean)]) / np.maximum(se, 1e-300)[:, None]
    x, *_ = np.linalg.lstsq(A, t_mean / np.maximum(se, 1e-300), rcond=None)
    cov = np.linalg.pinv(A.T @ A)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return {
        "B_Nms_per_rad": Estimate(float(x[0]), float(std[0])),
        "T_coulomb_Nm": Estimate(float(x[1]), float(std[1])),
        "plateaus": len(rows),
    }
