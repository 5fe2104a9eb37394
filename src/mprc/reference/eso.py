"""The extended state observer of ``mprc_eso`` (core/control/include/mprc/eso.h) in pure Python, with its
optional harmonic states."""

from __future__ import annotations

import math

from mprc.controllers.params import EsoParams
from mprc.reference import trig
from mprc.reference.resonator import Rotation

__all__ = ["Eso", "eso_frequencies"]


def eso_frequencies(
    p: EsoParams, pole_pairs: float, omega_abs_rad_s: float, rotor_speed_rad_s: float
) -> list[float]:
    """The ESO's harmonics' frequencies [rad/s] at |omega| and |Omega|, as servo.c's ``eso_tune``: order p
    |omega| (electrical), order |omega| (mechanical), order |Omega| (external)."""
    w = []
    for angle, order in p.harmonics:
        o = float(order)
        w.append(
            o * rotor_speed_rad_s
            if angle == "external"
            else (o * pole_pairs) * omega_abs_rad_s
            if angle == "electrical"
            else o * omega_abs_rad_s
        )
    return w


def _cmul(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    return a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]


def _cdiv(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    den = b[0] * b[0] + b[1] * b[1]
    return (a[0] * b[0] + a[1] * b[1]) / den, (a[1] * b[0] - a[0] * b[1]) / den


class Eso:
    """The discrete extended state observer of ``mprc_eso`` (core/control/include/mprc/eso.h), with its
    optional harmonic states (an internal-model ESO):

    - p[n] = z1[n-1] + Ts (z2[n-1] + sum_k x_k[n-1] + b0 u[n-1]);  e[n] = y[n] - p[n]
    - (x_k, y_k)[n] = e^{j w_k Ts} (x_k, y_k)[n-1] + (lx_k, ly_k) e[n]
    - z1[n] = p[n] + l1 e[n];  z2[n] = z2[n-1] + l2 e[n];  f^[n] = z2[n] + sum_k x_k[n]
    - every pole of the estimation error at beta = exp(-w_o Ts) (z1, z2) and beta_h = exp(-w_h Ts)
      (each harmonic's pair), the gains in closed form (`gains`); the first step after a reset starts
      at z1 = y, z2 = 0, x = y = 0.
    """

    def __init__(
        self,
        bandwidth_rad_s: float,
        b0: float,
        ts: float,
        n_harmonics: int = 0,
        harmonic_bandwidth_rad_s: float = 0.0,
        harmonic_min_rad_s: float = 0.0,
    ):
        self.ts, self.b0 = ts, b0
        self.beta = trig.exp(-bandwidth_rad_s * ts)
        self.beta_h, self.phi_min = self.beta, 0.0
        self.inv_b0 = 1.0 / b0 if b0 else 0.0
        self.n_harm = n_harmonics
        if n_harmonics:
            self.beta_h = trig.exp(-harmonic_bandwidth_rad_s * ts)
            self.phi_min = harmonic_min_rad_s * ts
        self.reset()

    @classmethod
    def of(cls, p: EsoParams, ts: float) -> "Eso":
        """The observer of ``p`` (mprc_eso_params) at the speed period ``ts`` [s], as the servo's init makes it."""
        return cls(
            p.bandwidth_rad_s,
            p.b0_rad_s2_per_A,
            ts,
            len(p.harmonics),
            p.harmonic_bandwidth_rad_s,
            p.harmonic_min_rad_s,
        )

    def reset(self) -> None:
        n = self.n_harm
        self.z1 = self.z2 = 0.0
        self.x, self.y = [0.0] * n, [0.0] * n
        self.w = [math.nan] * n
        self.active = [False] * n
        self.cm1, self.sn, self.lx, self.ly = [0.0] * n, [0.0] * n, [0.0] * n, [0.0] * n
        self.primed = False
        self.gains()  # those of no active harmonic: Gao's

    def _gao_gains(self) -> None:
        """Gao's ESO, no active harmonic: l1 = 1 - beta^2, l2 = (1 - beta)^2 / Ts (eso.c's ``gao_gains``)."""
        omb = 1.0 - self.beta
        self.l1 = 1.0 - self.beta * self.beta
        self.l2 = omb * omb / self.ts

    def gains(self) -> None:
        """l1, l2, lx_k, ly_k: the characteristic polynomial of the estimation error evaluated at the
        roots of a(z) (eso.h), exactly as eso.c's ``gains``."""
        omb, omb_h = 1.0 - self.beta, 1.0 - self.beta_h
        d1, p1, n_act = omb * omb, 1.0, 0.0
        act = [k for k in range(self.n_harm) if self.active[k]]
        for k in act:
            n_act = n_act + 1.0
            d1 = d1 * (omb_h * omb_h)
            p1 = p1 * (self.cm1[k] * self.cm1[k] + self.sn[k] * self.sn[k])
        if n_act == 0.0:
            self._gao_gains()
            return
        try:
            total = self._harmonic_gains(act, omb, omb_h, d1, p1, n_act)
        except ZeroDivisionError:  # C's division gives inf or NaN there: the same fallback below
            total = math.nan
        if not (math.isfinite(self.l1) and math.isfinite(self.l2) and math.isfinite(total)):  # as eso.c
            for k in range(self.n_harm):
                self._drop(k)
            self._gao_gains()

    def _harmonic_gains(self, act, omb, omb_h, d1, p1, n_act) -> float:
        """l2, l1 and the active harmonics' lx, ly; returns the sum of eso.c's l1 (its finiteness checked)."""
        total = 0.0
        self.l2 = d1 / (self.ts * p1)
        for k in act:
            cm1, sn = self.cm1[k], self.sn[k]
            pk = (1.0 + cm1, sn)
            num = (omb + cm1, sn)
            num = _cmul(num, num)
            b2 = (omb_h + cm1, sn)
            b2 = _cmul(b2, b2)
            for _ in act:
                num = _cmul(num, b2)
            den = _cmul(pk, (cm1, sn))
            den = (den[0] * (self.ts * sn), den[1] * (self.ts * sn))
            for j in act:
                if j == k:
                    continue
                u = (cm1 - self.cm1[j], sn - self.sn[j])
                v = (cm1 - self.cm1[j], sn + self.sn[j])
                den = _cmul(den, _cmul(u, v))
            g = _cdiv(num, den)
            self.lx[k], self.ly[k] = g[1], -g[0]
            total = total + (self.lx[k] - self.ly[k] * sn / (-cm1))
        self.l1 = (d1 * (2.0 / omb + 2.0 * n_act / omb_h) - (1.0 + n_act) * d1) / p1 - 0.5 * self.ts * total
        return total

    def tune(self, w_rad_s) -> None:
        """The harmonics' frequencies [rad/s] and the gains of the active set, as ``mprc_eso_tune``."""
        if all(w == old for w, old in zip(w_rad_s, self.w)):
            return
        for k in range(self.n_harm):
            w = float(w_rad_s[k])
            phi = w * self.ts
            act = math.isfinite(w) and phi >= self.phi_min and phi <= math.pi - self.phi_min
            for j in range(k):
                if not act:
                    break
                if self.active[j] and abs(w - self.w[j]) * self.ts < self.phi_min:
                    act = False
            self.w[k] = w
            if act:
                r = Rotation.of(phi)
                self.active[k] = True
                self.cm1[k], self.sn[k] = r.cm1, r.sn
            else:
                self._drop(k)
        self.gains()

    def _drop(self, k: int) -> None:
        """Harmonic k inactive, as eso.c's ``drop``: its estimate handed to z2 (f^ unchanged), its state,
        rotation and gains zero."""
        if self.active[k]:
            self.z2 = self.z2 + self.x[k]
        self.x[k] = self.y[k] = self.cm1[k] = self.sn[k] = self.lx[k] = self.ly[k] = 0.0
        self.active[k] = False

    def estimate(self) -> float:
        f = self.z2
        for k in range(self.n_harm):
            if self.active[k]:
                f = f + self.x[k]
        return f

    def step(self, y: float, u_prev: float) -> float:
        if not self.primed:
            self.primed, self.z1, self.z2 = True, y, 0.0
            self.x, self.y = [0.0] * self.n_harm, [0.0] * self.n_harm
            return 0.0
        p = self.z1 + self.ts * (self.estimate() + self.b0 * u_prev)
        e = y - p
        for k in range(self.n_harm):
            if not self.active[k]:
                continue
            x, yy, cm1, sn = self.x[k], self.y[k], self.cm1[k], self.sn[k]
            xr = x + (cm1 * x - sn * yy)
            yr = yy + (sn * x + cm1 * yy)
            self.x[k] = xr + self.lx[k] * e
            self.y[k] = yr + self.ly[k] * e
        self.z1 = p + self.l1 * e
        self.z2 = self.z2 + self.l2 * e
        return self.estimate()
