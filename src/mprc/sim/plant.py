"""The plant on its own, hardware-in-the-loop style: sampled dq voltages in, currents and speed out."""

from __future__ import annotations

import ctypes as C
from dataclasses import dataclass

import numpy as np

from mprc.sim.binding import PlantState, core
from mprc.config import Config, DEFAULT_PRESET, preset
from mprc.errors import InputError
from mprc.sim.kernel import plant_params

__all__ = ["Plant", "PlantOutput"]


@dataclass
class PlantOutput:
    """States at the end of each period, one array per state [SI units in the names]."""

    t_s: np.ndarray
    i_d_A: np.ndarray
    i_q_A: np.ndarray
    omega_rad_s: np.ndarray
    theta_rad: np.ndarray
    rotor_angle_rad: np.ndarray


class Plant:
    """The gimbal PMSM with its disturbances (docs/loop-structure.md), integrated by the C core.

    Parameters
    ----------
    config : Config or str - parameters (or a preset name); the disturbance switches apply
    i_d_A, i_q_A, omega_rad_s, theta_rad, rotor_angle_rad : float - initial state
    """

    def __init__(
        self,
        config: Config | str = DEFAULT_PRESET,
        i_d_A=0.0,
        i_q_A=0.0,
        omega_rad_s=0.0,
        theta_rad=0.0,
        rotor_angle_rad=0.0,
    ):
        self.config = preset(config) if isinstance(config, str) else config
        self._params = plant_params(self.config)
        self._state = PlantState(i_d_A, i_q_A, omega_rad_s, theta_rad, rotor_angle_rad)
        self.t_s = 0.0
        self._lib = core("double").lib

    @property
    def state(self) -> dict[str, float]:
        return {name: getattr(self._state, name) for name, _ in PlantState._fields_}

    def run(self, u_d_V, u_q_V, dt_s: float, rotor_speed_rad_s=0.0, substeps: int = 1) -> PlantOutput:
        """Hold ``u_d_V[k], u_q_V[k]`` over period k of ``dt_s`` [s] and integrate (RK4, ``substeps``
        steps per period). ``rotor_speed_rad_s``: a constant or one value per period boundary
        (len + 1), linear in between. The state carries over to the next call."""
        ud = np.ascontiguousarray(u_d_V, dtype=np.float64)
        uq = np.ascontiguousarray(u_q_V, dtype=np.float64)
        if ud.ndim != 1 or ud.shape != uq.shape:
            raise InputError(
                f"u_d_V and u_q_V must be 1-D arrays of one length: got {ud.shape} and {uq.shape}"
            )
        if not (np.all(np.isfinite(ud)) and np.all(np.isfinite(uq))):
            raise InputError("u_d_V and u_q_V must be finite")
        if not (np.isfinite(dt_s) and dt_s > 0) or substeps < 1:
            raise InputError(
                f"dt_s = {dt_s!r}, substeps = {substeps!r} are invalid: expected dt_s > 0, substeps >= 1"
            )
        n = ud.size
        rotor = np.ascontiguousarray(np.broadcast_to(rotor_speed_rad_s, (n + 1,)), dtype=np.float64)
        out = [np.empty(n) for _ in range(5)]
        self._lib.mprc_plant_run(
            C.byref(self._params), C.byref(self._state), ud, uq, rotor, n, dt_s, substeps, *out
        )
        t = self.t_s + dt_s * np.arange(1, n + 1)
        self.t_s = float(t[-1]) if n else self.t_s
        return PlantOutput(t, *out)
