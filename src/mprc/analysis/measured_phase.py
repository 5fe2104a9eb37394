"""arg G' of a resonator's loop from measured frequency responses (``frf.csv``, `mprc.config.frf_file`),
with the half-width of its 95 % interval.

A speed resonator adds its output to the current reference and sees the measured speed with the speed
PI closed: its G' is the measured ``speed_plant`` itself (current reference injection -> speed, the loop
closed, eq. 29), and its phase interval the measured one. A current resonator adds a voltage to ``u_q``
and sees ``i_q - iq_ref`` with the speed loop closed (`DiscreteLoop.current_prime`): that needs the
open current plant ``H`` (u_q -> i_q), which follows from the measured closed current loop
``Gi = H C / (1 + H C)`` and the configured current PI ``C(z)`` at ``Ti``; with the speed loop's
reaction (its PI ``Gv(z)`` at ``Tv``, `speed_pi_c`'s form, and the measured ``G'v``),
``G'q = (Gi + Gv G'v (1 - Gi)) / C``. Where the speed loop's gain is large this tends to ``1 / C``: the
current resonators' phase then depends little on the measurement. Its interval propagates to first
order from the relative errors of ``Gi`` and ``G'v`` (phase and log-gain half-widths combined).
"""

from __future__ import annotations

import numpy as np

from mprc.analysis.discrete import speed_pi_c
from mprc.analysis.resonators import resonator_def
from mprc.config import Config
from mprc.config.frf_file import MeasuredResponse
from mprc.errors import InputError

__all__ = ["measured_phases", "pi_response"]

_FORM_C = {"backward": 1.0, "forward": 0.0, "tustin": 0.5}


def pi_response(kp: float, ki: float, period_s: float, c: float, w_rad_s) -> np.ndarray:
    """``Kp + c Ki T + Ki T / (z - 1)`` at ``z = exp(j w T)`` (the forms of `speed_pi_c`)."""
    z = np.exp(1j * np.asarray(w_rad_s, dtype=float) * period_s)
    return kp + c * ki * period_s + ki * period_s / (z - 1.0)


def _needed(measured: dict[str, MeasuredResponse], loop: str, name: str) -> MeasuredResponse:
    if loop not in measured:
        raise InputError(
            f"--frf: loop {loop!r} is missing; expected it for the resonator {name} (rows with loop = {loop})"
        )
    return measured[loop]


def measured_phases(
    cfg: Config, name: str, freqs_rad_s, measured: dict[str, MeasuredResponse]
) -> tuple[np.ndarray, np.ndarray]:
    """arg G' [rad] that resonator ``name`` sees at each of ``freqs_rad_s`` (positive, inside the
    measured band) from ``measured``, and the half-width of its 95 % interval [rad]."""
    w = np.atleast_1d(np.asarray(freqs_rad_s, dtype=float))
    gv_prime, ci_v, rel_v = _needed(measured, "speed_plant", name).at(w)
    if resonator_def(cfg, name).loop == "speed":
        return np.unwrap(np.angle(gv_prime)), np.minimum(ci_v, np.pi / 2)
    gi, ci_i, rel_i = _needed(measured, "current_closed", name).at(w)
    Gv = pi_response(
        cfg["speed.K_p_As_per_rad"], cfg["speed.K_i_A_per_rad"], cfg.T_speed_s, speed_pi_c(cfg), w
    )
    C = pi_response(
        cfg["current.K_p_V_per_A"],
        cfg["current.K_i_V_per_As"],
        cfg.T_current_s,
        _FORM_C[cfg["current.form"]],
        w,
    )
    speed_part = Gv * gv_prime
    num = gi * (1.0 - speed_part) + speed_part
    ci = (
        np.abs(gi * (1.0 - speed_part)) * np.hypot(ci_i, rel_i)
        + np.abs(speed_part * (1.0 - gi)) * np.hypot(ci_v, rel_v)
    ) / np.abs(num)
    return np.unwrap(np.angle(num / C)), np.minimum(ci, np.pi / 2)
