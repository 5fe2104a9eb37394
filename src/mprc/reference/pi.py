"""The PI of ``mprc_pi`` (core/control/include/mprc/pi.h) in pure Python."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PI"]


@dataclass
class PI:
    """The PI ``C(s) = Kp + Ki/s`` in one of `PI_FORMS`, with undo (core/control/include/mprc/pi.h).

    - ``backward``: x[n] = x[n-1] + Ki Ts e[n];  u[n] = Kp e[n] + x[n]
    - ``forward``:  u[n] = Kp e[n] + x[n-1];  x[n] = x[n-1] + Ki Ts e[n]
    - ``tustin``:   x[n] = x[n-1] + Ki Ts (e[n] + e[n-1]) / 2;  u[n] = Kp e[n] + x[n]
    """

    kp: float
    ki: float
    ts: float
    form: str = "backward"
    x: float = 0.0
    x_prev: float = 0.0
    e_prev: float = 0.0

    def step(self, e: float) -> float:
        ki_ts = self.ki * self.ts
        self.x_prev = self.x
        if self.form == "backward":
            self.x = self.x + ki_ts * e
            return self.kp * e + self.x
        if self.form == "forward":
            u = self.kp * e + self.x
            self.x = self.x + ki_ts * e
            return u
        self.x = self.x + ki_ts * (0.5 * (e + self.e_prev))
        self.e_prev = e
        return self.kp * e + self.x

    def undo(self) -> None:
        """x[n] = x[n-1]; e[n-1] stays (the next trapezoid is the next interval's)."""
        self.x = self.x_prev
