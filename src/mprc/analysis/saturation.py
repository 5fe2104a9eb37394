"""Where the MPRC design will saturate: the predicted voltage and current it needs against the drive's limits.

The loop models (`DiscreteLoop`, the envelope scan) know no limits. At a constant operating
point the steady state of MPRC+PI is the PI cascade's steady state (`mprc.controllers.steady_state.steady_state`)
plus its response to each disturbance (`tick_responses`, first order), periodic over a speed
period: at tick ``j`` of the period the response at ``w`` has amplitude ``|Y_j|``, which holds
the images at ``w + 2 pi m / Tv`` (iq_ref is a staircase at the speed rate, and the current
PI's proportional gain turns each step into a voltage step: at 10000 rpm these steps add 5 V to
the 10 V the harmonics need). The peak is bounded by adding the responses in phase
(incommensurate frequencies come arbitrarily close to that over a long run):

- voltage: ``|u_dq| <= |u_0| + sum_w max_j sqrt(|U_d,j(w)|^2 + |U_q,j(w)|^2)``, against the
  circular limit ``V_dc / sqrt(3)`` (``inverter.V_dc_V``, when ``inverter.limit``);
- current: ``|i_q_ref| <= |i_q0| + sum_w max_j |I_qref,j(w)|``, against ``speed.i_q_max_A``.

Measured against the simulator (corrected preset, 28 V bus, paper schedules; peak |u_dq| after
the resonators have converged): 14.90 V predicted against 14.87 V simulated at 1 rad/s and
10000 rpm; at 2 rad/s and 9000 rpm 15.19 V against 16.13 V: the bound leaves out the
second-order lines (the flux harmonics times the current ripple, the cogging times the angle
ripple, at 12 p omega and up), about 0.7 V of mean amplitude there, which `predict_harmonics`
with ``second_order`` has but at five times the cost. Near the limit, keep a margin.

A point whose need exceeds either limit saturates: the servo clips its command there, the
resonators no longer see the loop they were designed for, and the ripple can grow (at
20000 rpm on the 28 V bus the MPRC doubles the PI's ripple). A point where MPRC+PI is unstable
counts as saturating too: its oscillation grows until a limit holds it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mprc.analysis.prediction import tick_responses
from mprc.config import Config
from mprc.controllers.steady_state import steady_state
from mprc.controllers.from_config import v_max_V
from mprc.config.schedules import Schedule

__all__ = ["LIMIT_SIGNALS", "LimitScan", "needed_peaks", "limit_scan"]

#: the signals whose harmonics the limits see: the voltage commands and the current reference
LIMIT_SIGNALS = ("u_d_V", "u_q_V", "i_q_ref_A")


def needed_peaks(
    cfg: Config, omega_rad_s: float, rotor_speed_rad_s: float, schedules: dict[str, Schedule] | None = None
) -> tuple[float, float]:
    """Peak ``|u_dq|`` [V] and peak ``|i_q_ref|`` [A] MPRC+PI needs in steady state at one point.

    Parameters
    ----------
    cfg : Config
        Disturbances, gains and limits.
    omega_rad_s, rotor_speed_rad_s : float
        Constant gimbal speed and rotor speed Omega [rad/s].
    schedules : dict of str -> Schedule, optional
        Phases of the resonators (default the paper's).

    Returns
    -------
    (float, float)
        The bounds of the module docstring; nan when MPRC+PI is unstable there.
    """
    ss = steady_state(cfg, omega_rad_s)
    responses = tick_responses(cfg, omega_rad_s, rotor_speed_rad_s, schedules, LIMIT_SIGNALS)
    if responses is None:
        return math.nan, math.nan
    voltage = math.hypot(ss.u_d_V, ss.u_q_V) + sum(
        float(np.max(np.hypot(np.abs(y["u_d_V"]), np.abs(y["u_q_V"])))) for y in responses.values()
    )
    current = abs(ss.i_q_A) + sum(float(np.max(np.abs(y["i_q_ref_A"]))) for y in responses.values())
    return voltage, current


@dataclass(frozen=True)
class LimitScan:
    """The voltage and current MPRC+PI needs over a grid of (omega, Omega), and where it saturates.

    Attributes
    ----------
    omegas_rad_s, rotor_speeds_rad_s : ndarray, shapes (n,) and (m,)
        The grid of gimbal speeds and rotor speeds Omega [rad/s].
    voltage_V : ndarray, shape (n, m)
        Predicted peak ``|u_dq|`` [V] (nan where MPRC+PI is unstable).
    current_A : ndarray, shape (n, m)
        Predicted peak ``|i_q_ref|`` [A] (nan where unstable).
    voltage_limit_V : float
        ``V_dc / sqrt(3)``, inf without ``inverter.limit`` [V].
    current_limit_A : float
        ``speed.i_q_max_A`` [A].
    saturates : ndarray of bool, shape (n, m)
        A need above its limit, or an unstable point.
    """

    omegas_rad_s: np.ndarray
    rotor_speeds_rad_s: np.ndarray
    voltage_V: np.ndarray
    current_A: np.ndarray
    voltage_limit_V: float
    current_limit_A: float

    @property
    def saturates(self) -> np.ndarray:
        """Per point: the predicted need exceeds a limit, or MPRC+PI is unstable there (bool, shape (n, m))."""
        with np.errstate(invalid="ignore"):
            fits = (self.voltage_V <= self.voltage_limit_V) & (self.current_A <= self.current_limit_A)
        return ~fits

    def as_dict(self) -> dict:
        """The JSON of ``mprc design``'s ``saturation``: the grid, the needs (``voltage_V``, ``current_A``,
        rows over ``omega_rad_s``), the limits, ``saturates_at`` per point, the verdict ``saturates``
        and the point of the largest voltage need (``largest_voltage``)."""
        sat = self.saturates
        worst = int(np.nanargmax(self.voltage_V)) if np.isfinite(self.voltage_V).any() else 0
        i, j = np.unravel_index(worst, sat.shape)
        return {
            "saturates": bool(sat.any()),
            "points_saturating": int(sat.sum()),
            "points": int(sat.size),
            "voltage_limit_V": self.voltage_limit_V,
            "current_limit_A": self.current_limit_A,
            "omega_rad_s": self.omegas_rad_s.tolist(),
            "Omega_rad_s": self.rotor_speeds_rad_s.tolist(),
            "voltage_V": self.voltage_V.tolist(),
            "current_A": self.current_A.tolist(),
            "saturates_at": sat.tolist(),
            "largest_voltage": {
                "omega_rad_s": float(self.omegas_rad_s[i]),
                "Omega_rad_s": float(self.rotor_speeds_rad_s[j]),
                "voltage_V": float(self.voltage_V[i, j]),
                "current_A": float(self.current_A[i, j]),
            },
        }


def limit_scan(
    cfg: Config, schedules: dict[str, Schedule] | None, omegas_rad_s, rotor_speeds_rad_s, progress=None
) -> LimitScan:
    """`needed_peaks` at every point of the grid.

    Parameters
    ----------
    cfg : Config
    schedules : dict of str -> Schedule or None
        Phases (None: the paper's).
    omegas_rad_s, rotor_speeds_rad_s : array_like
        The grid [rad/s] (e.g. the envelope scan's, `mprc.analysis.envelope.default_grid`).
    progress : callable, optional
        Called with no argument after each gimbal speed (a progress bar's ``update``).

    Returns
    -------
    LimitScan
    """
    omegas = np.atleast_1d(np.asarray(omegas_rad_s, dtype=float))
    rotors = np.atleast_1d(np.asarray(rotor_speeds_rad_s, dtype=float))
    voltage = np.empty((omegas.size, rotors.size))
    current = np.empty_like(voltage)
    for i, omega in enumerate(omegas):
        for j, rotor in enumerate(rotors):
            voltage[i, j], current[i, j] = needed_peaks(cfg, float(omega), float(rotor), schedules)
        if progress is not None:
            progress()
    return LimitScan(omegas, rotors, voltage, current, v_max_V(cfg) or math.inf, cfg["speed.i_q_max_A"])
