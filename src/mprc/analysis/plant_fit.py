"""Physical parameters fitted to measured frequency responses, with their uncertainty.

- The mechanics from the response of the measured speed to the measured q current,
  ``K_T e^{-s tau} / (J s + B)`` with the current held over each sample of the log (period T:
  the zero-order-hold form ``K_T (1 - c) / (B (e^{sT} - c)) e^{-s tau}``, c = e^{-B T / J}): the gain sets ``J / K_T`` and ``B / K_T`` (K_T is taken from the
  configuration: a speed log alone cannot tell it from J), the phase the loop's delay tau
  (sensor chain, sample and hold, speed-command delay).
- The closed current loop ``iq / iq_ref`` as ``e^{-s tau_i} / (s / w_b + 1)``, its bandwidth w_b.
- Coulomb friction from the static balance over the run, ``K_T mean(iq) = B mean(omega) + T_c``
  (the excitation has zero mean; cogging and the other ripple average out over whole periods).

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

__all__ = ["Estimate", "fit_mechanics", "fit_current_loop", "coulomb_from_balance"]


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
    frf: Frf, K_T_Nm_per_A: float, J0_kgm2: float, B0_Nms_per_rad: float, hold_s: float, mask=None
) -> dict:
    """J [kg m^2], B [N m s/rad] and tau [s] of ``K_T e^{-s tau} / (J s + B)``, the current held
    over ``hold_s`` [s] (the log's period), fitted to ``frf`` (measured speed per measured q
    current), starting from the configuration's J0 and B0.

    Returns
    -------
    dict
        ``J_kgm2``, ``B_Nms_per_rad``, ``delay_s`` (each an `Estimate`) and ``residual_rms``.
    """
    mask = np.ones(frf.frequency_rad_s.size, bool) if mask is None else mask

    def model(p, s):
        J, B, tau = p
        a = B * hold_s / J
        step = -np.expm1(-a) / B if a > 1e-9 else hold_s / J * (1 - a / 2)  # (1 - c) / B
        return K_T_Nm_per_A * step * np.exp(-s * tau) / (np.exp(s * hold_s) - np.exp(-a))

    (J, B, tau), rms = _fit(
        model, frf, mask, [J0_kgm2, max(B0_Nms_per_rad, 1e-9), 1e-3], [0, 0, 0], [np.inf, np.inf, 1.0]
    )
    return {"J_kgm2": J, "B_Nms_per_rad": B, "delay_s": tau, "residual_rms": rms}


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


def coulomb_from_balance(omega_rad_s, iq_A, K_T_Nm_per_A: float, B: Estimate) -> Estimate:
    """T_c [N m] from ``K_T mean(iq) = B mean(omega) + T_c sign(mean(omega))``, its std from B's
    and from the means' standard errors (the samples taken as independent)."""
    w, i = np.asarray(omega_rad_s, float), np.asarray(iq_A, float)
    sign = 1.0 if w.mean() >= 0 else -1.0
    value = sign * (K_T_Nm_per_A * i.mean() - B.value * w.mean())
    var = (K_T_Nm_per_A * i.std() / np.sqrt(i.size)) ** 2 + (B.std * w.mean()) ** 2
    return Estimate(float(value), float(np.sqrt(var)))
