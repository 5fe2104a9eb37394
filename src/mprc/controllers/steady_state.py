"""The PI loop's steady state at a constant speed: the initial state of a run, and the operating
point of the loop analysis."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mprc.config import Config

__all__ = ["SteadyState", "steady_state"]


@dataclass(frozen=True)
class SteadyState:
    """The PI loop's steady state at constant speed, used as the initial state of a run."""

    omega_rad_s: float
    i_q_A: float
    u_d_V: float
    u_q_V: float


def steady_state(cfg: Config, omega_rad_s: float) -> SteadyState:
    """Currents and voltages that hold ``omega_rad_s`` against friction and load (no ripple)."""
    friction = cfg["disturbance.friction"]
    torque = cfg["gimbal.T_load_Nm"]
    if friction:
        torque += cfg["gimbal.B_Nms_per_rad"] * omega_rad_s + cfg["gimbal.T_coulomb_Nm"] * math.tanh(
            omega_rad_s / cfg["gimbal.omega_coulomb_rad_s"]
        )
    i_q = torque / cfg["motor.K_T_Nm_per_A"]
    we = cfg["motor.pole_pairs"] * omega_rad_s
    return SteadyState(
        omega_rad_s, i_q, -we * cfg["motor.L_q_H"] * i_q, cfg["motor.R_s_ohm"] * i_q + we * cfg.psi_f_Wb
    )
