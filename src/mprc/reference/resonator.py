"""The phase-shift resonator of ``mprc_resonator`` and its schedule table (core/control/include/mprc/resonator.h)
in pure Python: the rotation e^{j phi}, the resonator's step and theta(w0) read from the table."""

from __future__ import annotations

from dataclasses import dataclass

from mprc.config.schedules import Schedule
from mprc.reference import trig

__all__ = ["Rotation", "Resonator", "schedule_eval", "schedule_eval_near"]


@dataclass(frozen=True)
class Rotation:
    """e^{j phi} as (cos phi - 1, sin phi)."""

    cm1: float
    sn: float

    @classmethod
    def of(cls, phi_rad: float) -> "Rotation":
        sh, ch = trig.sincos(0.5 * phi_rad)
        return cls(-2.0 * sh * sh, 2.0 * sh * ch)

    def doubled(self) -> "Rotation":
        return Rotation(2.0 * self.cm1 * (self.cm1 + 2.0), 2.0 * self.sn * (self.cm1 + 1.0))

    def composed(self, b: "Rotation") -> "Rotation":
        """e^{j(a+b)}, as ``mprc_rotation_compose``."""
        return Rotation(
            self.cm1 + b.cm1 + (self.cm1 * b.cm1 - self.sn * b.sn),
            self.sn + b.sn + (self.sn * b.cm1 + self.cm1 * b.sn),
        )

    def power(self, n: int) -> "Rotation":
        """e^{j n a} by binary powering, as ``mprc_rotation_power``."""
        acc, sq = None, self
        while n > 0:
            if n & 1:
                acc = sq if acc is None else acc.composed(sq)
            n >>= 1
            if n > 0:
                sq = sq.doubled()
        return acc

    @classmethod
    def of_series(cls, phi_rad: float) -> "Rotation":
        """e^{j phi} without libm, as ``mprc_rotation_of_series``: Taylor series at phi / 2^k, doubled k times."""
        x, k = phi_rad, 0
        while k < 64 and (x > 0.0625 or x < -0.0625):
            x, k = 0.5 * x, k + 1
        x2 = x * x
        r = cls(
            -x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0))),
            x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0))),
        )
        for _ in range(k):
            r = r.doubled()
        return r

    def mirrored(self) -> "Rotation":
        return Rotation(self.cm1, -self.sn)


@dataclass
class Resonator:
    """z[n] = e^{j w0 Ts} z[n-1] + Ts eps f e^{j th} e[n];  u[n] = f Re z[n]."""

    rot: Rotation = Rotation(0.0, 0.0)
    gc: float = 0.0
    gs: float = 0.0
    fade: float = 0.0
    x: float = 0.0
    y: float = 0.0

    def reset(self) -> None:
        self.x = self.y = 0.0

    def tune(self, rot: Rotation, theta_rad: float, eps: float, ts: float, fade: float) -> None:
        sin_theta, cos_theta = trig.sincos(theta_rad)
        self.tune_cs(rot, cos_theta, sin_theta, eps, ts, fade)

    def tune_cs(
        self, rot: Rotation, cos_theta: float, sin_theta: float, eps: float, ts: float, fade: float
    ) -> None:
        g = ts * eps * fade
        self.rot, self.gc, self.gs, self.fade = rot, g * cos_theta, g * sin_theta, fade

    def silence(self) -> None:
        self.reset()
        self.gc = self.gs = self.fade = 0.0

    def step(self, e: float, hold: bool) -> float:
        xr = self.x + (self.rot.cm1 * self.x - self.rot.sn * self.y)
        yr = self.y + (self.rot.sn * self.x + self.rot.cm1 * self.y)
        dx, dy = self.gc * e, self.gs * e
        if hold and (xr * dx + yr * dy) > 0.0:
            self.x, self.y = xr, yr
        else:
            self.x, self.y = xr + dx, yr + dy
        return self.fade * self.x


def schedule_eval(s: Schedule, w: float) -> float:
    """theta(w0) exactly as the C ``mprc_schedule_eval`` computes it."""
    return schedule_eval_near(s, w)[0]


def schedule_eval_near(s: Schedule, w: float) -> tuple[float, int]:
    """theta(w0) and the index of the nearest table point, as ``mprc_schedule_eval_near``."""
    f, th = s.frequency_rad_s, s.theta_rad
    last = len(f) - 1
    if w < f[0]:
        return th[0], 0
    if w >= f[last]:
        return th[last], last
    i = 0
    while i + 1 < last and w >= f[i + 1]:
        i += 1
    if not s.interpolate:
        return th[i], i
    frac = (w - f[i]) / (f[i + 1] - f[i])
    return th[i] + (th[i + 1] - th[i]) * frac, (i if frac < 0.5 else i + 1)
