"""Pure-Python twin of the C controllers: the oracle the C core is tested against.

Each class does the arithmetic of its C counterpart in the same order (in double), so the
double build of the C core must agree with it to the last bit or nearly; see
``core/control/include/mprc/*.h`` for the continuous forms and the difference equations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mprc.config.bank import ResonatorDef
from mprc.config.capacities import PI_FORMS
from mprc.config.schedules import Schedule
from mprc.controllers.params import EsoParams, ServoParams

__all__ = ["PI", "Rotation", "Resonator", "schedule_eval", "schedule_eval_near", "Eso", "eso_frequencies", "Rc",
           "table_read", "Servo"]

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


@dataclass(frozen=True)
class Rotation:
    """e^{j phi} as (cos phi - 1, sin phi)."""

    cm1: float
    sn: float

    @classmethod
    def of(cls, phi_rad: float) -> "Rotation":
        if not math.isfinite(phi_rad):  # C's sin and cos give NaN here; Python's raise
            return cls(math.nan, math.nan)
        sh, ch = math.sin(0.5 * phi_rad), math.cos(0.5 * phi_rad)
        return cls(-2.0 * sh * sh, 2.0 * sh * ch)

    def doubled(self) -> "Rotation":
        return Rotation(2.0 * self.cm1 * (self.cm1 + 2.0), 2.0 * self.sn * (self.cm1 + 1.0))

    def composed(self, b: "Rotation") -> "Rotation":
        """e^{j(a+b)}, as ``mprc_rotation_compose``."""
        return Rotation(self.cm1 + b.cm1 + (self.cm1 * b.cm1 - self.sn * b.sn),
                        self.sn + b.sn + (self.sn * b.cm1 + self.cm1 * b.sn))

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
        r = cls(-x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0))),
                x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0))))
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
        self.tune_cs(rot, math.cos(theta_rad), math.sin(theta_rad), eps, ts, fade)

    def tune_cs(self, rot: Rotation, cos_theta: float, sin_theta: float, eps: float, ts: float, fade: float) -> None:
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


def eso_frequencies(p: EsoParams, pole_pairs: float, omega_abs_rad_s: float, rotor_speed_rad_s: float) -> list[float]:
    """The ESO's harmonics' frequencies [rad/s] at |omega| and |Omega|, as servo.c's ``eso_tune``: order p
    |omega| (electrical), order |omega| (mechanical), order |Omega| (external)."""
    w = []
    for angle, order in p.harmonics:
        o = float(order)
        w.append(o * rotor_speed_rad_s if angle == "external" else
                 (o * pole_pairs) * omega_abs_rad_s if angle == "electrical" else o * omega_abs_rad_s)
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

    def __init__(self, bandwidth_rad_s: float, b0: float, ts: float, n_harmonics: int = 0,
                 harmonic_bandwidth_rad_s: float = 0.0, harmonic_min_rad_s: float = 0.0):
        self.ts, self.b0 = ts, b0
        self.beta = math.exp(-bandwidth_rad_s * ts)
        self.beta_h, self.phi_min = self.beta, 0.0
        self.inv_b0 = 1.0 / b0 if b0 else 0.0
        self.n_harm = n_harmonics
        if n_harmonics:
            self.beta_h = math.exp(-harmonic_bandwidth_rad_s * ts)
            self.phi_min = harmonic_min_rad_s * ts
        self.reset()

    @classmethod
    def of(cls, p: EsoParams, ts: float) -> "Eso":
        """The observer of ``p`` (mprc_eso_params) at the speed period ``ts`` [s], as the servo's init makes it."""
        return cls(p.bandwidth_rad_s, p.b0_rad_s2_per_A, ts, len(p.harmonics), p.harmonic_bandwidth_rad_s,
                   p.harmonic_min_rad_s)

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


TWO_PI = 6.283185307179586


def wrap_pi(d: float) -> float:
    """d in (-2 pi, 2 pi) wrapped into [-pi, pi], as servo.c's ``wrap_pi``."""
    return d - TWO_PI if d > math.pi else (d + TWO_PI if d < -math.pi else d)


def mod_2pi(a: float) -> float:
    """a mod 2 pi in [0, 2 pi) as servo.c's ``mod_2pi`` (0 where that fails: a non-finite angle)."""
    if not math.isfinite(a):
        return 0.0
    r = a - TWO_PI * math.floor(a / TWO_PI)
    return r if 0.0 <= r < TWO_PI else 0.0


def table_read(t, mask: int, x: float) -> float:
    """``mprc_table_read_inline``: T[i] + (x - i) (T[i+1] - T[i]), i = floor x, indices mod N."""
    i0 = int(x)
    i = i0 & mask
    i1 = (i + 1) & mask
    return t[i] + (x - float(i0)) * (t[i1] - t[i])


class Rc:
    """The angle-domain plug-in repetitive controller of ``mprc_rc`` (core/control/include/mprc/rc.h), with
    its table: read u = T[i] + f (T[i+1] - T[i]) at x = phi N / 2 pi; write at x - m dx [bins] with
    the weights s - s g, s g of k_r e - (1 - q) T, s = min(1, |dx|), dx the wrapped x[n] - x[n-1]."""

    def __init__(self, n_bins: int, gain: float, q: float, lead: float):
        self.n_bins, self.mask = n_bins, n_bins - 1
        self.bins_per_rad = float(n_bins) / TWO_PI
        self.n_bins_r, self.half_bins = float(n_bins), 0.5 * float(n_bins)
        self.gain, self.forget, self.lead = gain, 1.0 - q, lead
        self.reset()

    def reset(self) -> None:
        self.table = [0.0] * self.n_bins
        self.x_prev, self.primed = 0.0, False

    def step(self, phi: float, e: float, learn: bool) -> float:
        """``mprc_rc_step_inline``: the read, dx = x - x_prev wrapped into [-N/2, N/2], the update."""
        x = phi * self.bins_per_rad
        u = table_read(self.table, self.mask, x)
        dx = x - self.x_prev
        if not self.primed:
            self.primed, self.x_prev = True, x
            return u
        self.x_prev = x
        if abs(dx) > self.half_bins:
            dx = dx - self.n_bins_r if dx > 0.0 else dx + self.n_bins_r
        if learn:
            self.update(x, dx, e)
        return u

    def update(self, x: float, dx: float, e: float) -> None:
        """``mprc_rc_update_inline`` at the read's position x [bins], moved dx [bins] since the last sample."""
        t = self.table
        s = abs(dx)
        s = s if s < 1.0 else 1.0
        ke, xw = self.gain * e, x - self.lead * dx
        j0 = int(xw)
        if xw < float(j0):
            j0 = j0 - 1
        g = xw - float(j0)
        j = j0 & self.mask
        j1 = (j + 1) & self.mask
        b = s * g
        a = s - b
        t0, t1 = t[j], t[j1]
        t[j] = t0 + a * (ke - self.forget * t0)
        t[j1] = t1 + b * (ke - self.forget * t1)


def _res_step(r: Resonator, e: float, hold: bool) -> float:
    """As servo.c: a faded-out resonator (zero state and gains) is skipped and gives +0."""
    return 0.0 if r.fade == 0.0 else r.step(e, hold)


class _BankEntry:
    """A row's derived data and state, as ``mprc_servo_resonator``."""

    def __init__(self, d: ResonatorDef, schedule: Schedule, group: int, multiple: int):
        self.d, self.schedule, self.group, self.multiple = d, schedule, group, multiple
        self.power = 1
        self.r = [Resonator(), Resonator()]  # current loop: d, q; speed loop: [0]
        self.theta, self.cos_theta, self.sin_theta = math.nan, 0.0, 0.0
        self.cos_point = [math.cos(t) for t in schedule.theta_rad]  # as mprc_servo_init
        self.sin_point = [math.sin(t) for t in schedule.theta_rad]


class Servo:
    """Twin of ``mprc_servo``: speed PI + speed resonators over d/q current PI + current resonators."""

    def __init__(self, p: ServoParams):
        self.p = p
        for form in (p.current_form, p.speed_form):
            if form not in PI_FORMS:
                raise ValueError(f"PI form {form!r} is invalid: expected one of {', '.join(PI_FORMS)}")
        self.pi_d = PI(p.kp_current_V_per_A, p.ki_current_V_per_As, p.ts_current_s, p.current_form)
        self.pi_q = PI(p.kp_current_V_per_A, p.ki_current_V_per_As, p.ts_current_s, p.current_form)
        self.pi_speed = PI(p.kp_speed_As_per_rad, p.ki_speed_A_per_rad, p.ts_speed_s, p.speed_form)
        # groups: loop x (gimbal, external), each row at a multiple of its group's base (their gcd)
        self.base = [0, 0, 0, 0]
        self.entries = []
        for d in p.resonators:
            g = 2 * (d.loop == "speed") + d.external
            e = _BankEntry(d, p.schedules[d.name], g, d.multiple(int(p.pole_pairs)))
            self.base[g] = math.gcd(self.base[g], e.multiple)
            self.entries.append(e)
        for e in self.entries:
            e.power = e.multiple // self.base[e.group]
        self.ts = [p.ts_current_s, p.ts_current_s, p.ts_speed_s, p.ts_speed_s]
        # a held phasor's decay per sample of its loop: exp(-Ts/tau) - 1
        self.hold_rm1 = [math.expm1(-ts / p.hold_decay_s) for ts in self.ts]
        self.eso = Eso.of(p.eso, p.ts_speed_s) if p.eso.on else None
        self.adrc = bool(p.eso.on) and p.eso.gain_As_per_rad > 0.0
        self.eso_bump_decay = (math.exp(-p.eso.gain_As_per_rad * p.eso.b0_rad_s2_per_A * p.ts_speed_s)
                               if p.eso.on else 0.0)
        self.rc = [Rc(d.n_bins, d.gain, d.q, d.lead_samples) for d in p.rc]
        # c = order N / 2 pi [bins/rad of the table's angle], as mprc_servo_init
        self.rc_bins_per_rad = [float(d.order * d.n_bins) / TWO_PI for d in p.rc]
        self.ff_bins_per_rad = float(p.ff.order * len(p.ff.table_A)) / TWO_PI
        self.reset()

    def reset(self) -> None:
        for pi in (self.pi_d, self.pi_q, self.pi_speed):
            pi.x = pi.x_prev = pi.e_prev = 0.0
        for e in self.entries:
            for r in e.r:
                r.silence()
            e.theta = math.nan
        if self.eso:
            self.eso.reset()
        self.eso_engage = False
        self.eso_bump_A = 0.0
        for rc in self.rc:
            rc.reset()
        self.rc_primed = False
        self.gimbal_angle_rad = self.rotor_angle_rad = self.rc_gimbal_prev_rad = 0.0
        self.rotor_speed_rad_s = 0.0
        self.iq_ref_A = 0.0
        self.current_on = self.speed_on = False
        self.current_saturated = self.speed_saturated = False
        self.fault = 0
        self._tune(0.0)

    def preload(self, iq_A: float, ud_V: float, uq_V: float) -> int:
        """0, or 6 (MPRC_ERR_PARAM) leaving everything as it was, as ``mprc_servo_preload``."""
        vmax = self.p.v_max_V
        if (not all(math.isfinite(v) for v in (iq_A, ud_V, uq_V)) or abs(iq_A) > self.p.iq_max_A
                or (vmax > 0.0 and ud_V * ud_V + uq_V * uq_V > vmax * vmax)):
            return 6
        self.pi_speed.x = self.pi_speed.x_prev = iq_A
        self.pi_d.x = self.pi_d.x_prev = ud_V
        self.pi_q.x = self.pi_q.x_prev = uq_V
        for pi in (self.pi_d, self.pi_q, self.pi_speed):  # zero error holds the outputs in every form
            pi.e_prev = 0.0
        self.iq_ref_A = iq_A
        return 0

    def enable(self, current_on: bool, speed_on: bool) -> None:
        """A switched resonator starts silent: state and gains zero until the next retune."""
        for e in self.entries:
            if (current_on != self.current_on) if e.d.loop == "current" else (speed_on != self.speed_on):
                for r in e.r:
                    r.silence()
        if speed_on != self.speed_on:
            for rc in self.rc:
                rc.reset()
            self.rc_primed = False
        if self.eso and speed_on != self.speed_on:  # the bumpless switch (servo.c's mprc_servo_enable)
            self.eso_engage = speed_on
            self.eso_bump_A = 0.0
            if not speed_on:
                pi = self.pi_speed
                if self.adrc:
                    pi.x = pi.x_prev = self.iq_ref_A
                    pi.e_prev = 0.0
                else:
                    comp = -self.eso.inv_b0 * self.eso.estimate()
                    pi.x, pi.x_prev = pi.x + comp, pi.x_prev + comp
        self.current_on, self.speed_on = current_on, speed_on

    def set_rotor_speed(self, w: float) -> None:
        if not math.isfinite(w):
            self.fault |= 4
            return
        self.rotor_speed_rad_s = abs(w)

    def set_angle(self, theta_m: float) -> None:
        if not math.isfinite(theta_m):
            self.fault |= 2
            return
        self.gimbal_angle_rad = theta_m

    def _tune(self, omega: float) -> None:
        """As servo.c ``tune``: ``omega`` is the signed measured gimbal speed [rad/s]."""
        omega_abs = abs(omega)
        base = [Rotation.of(b * (self.rotor_speed_rad_s if g & 1 else omega) * self.ts[g]) if b else None
                for g, b in enumerate(self.base)]
        for e in self.entries:
            d, ts, r = e.d, self.ts[e.group], e.r
            w = e.multiple * (self.rotor_speed_rad_s if d.external else omega_abs)
            loop_on = self.current_on if d.loop == "current" else self.speed_on
            on = loop_on and w * ts < math.pi
            fade = d.fade(omega_abs)
            th, near = schedule_eval_near(e.schedule, w)
            rot = base[e.group] if e.power == 1 else base[e.group].power(e.power)
            if th != e.theta:  # the nearest point's cos/sin turned by the rest (no libm, as servo.c)
                c0, s0, rest = e.cos_point[near], e.sin_point[near], th - e.schedule.theta_rad[near]
                e.theta = th
                if rest == 0.0:
                    e.cos_theta, e.sin_theta = c0, s0
                else:
                    t = Rotation.of_series(rest)
                    e.cos_theta, e.sin_theta = c0 + (t.cm1 * c0 - t.sn * s0), s0 + (t.sn * c0 + t.cm1 * s0)
            negative = not d.external and omega < 0.0
            if d.low_speed == "hold":  # the handover: signed angle; held and decaying below the band
                if not on:
                    r[0].tune_cs(rot, e.cos_theta, e.sin_theta, d.gain, ts, 0.0)
                else:
                    if fade == 0.0:
                        rm1 = self.hold_rm1[e.group]
                        rot = Rotation(rot.cm1 + rm1 * (1.0 + rot.cm1), rot.sn * (1.0 + rm1))
                    r[0].tune_cs(rot, e.cos_theta, -e.sin_theta if negative else e.sin_theta, d.gain * fade, ts, 1.0)
                if d.loop == "current":
                    r[1].rot, r[1].gc, r[1].gs, r[1].fade = r[0].rot, r[0].gc, r[0].gs, r[0].fade
                    for axis, res in (("d", r[0]), ("q", r[1])):
                        if axis not in d.axes:
                            res.gc = res.gs = res.fade = 0.0
            else:
                f = (fade if d.low_speed == "fade" else 1.0) if on else 0.0
                if negative:
                    rot = rot.mirrored()
                if d.loop == "current":
                    r[0].tune_cs(rot, e.cos_theta, e.sin_theta, d.gain, ts, f if "d" in d.axes else 0.0)
                    r[1].tune_cs(rot, e.cos_theta, e.sin_theta, d.gain, ts, f if "q" in d.axes else 0.0)
                else:
                    r[0].tune_cs(rot, e.cos_theta, e.sin_theta, d.gain, ts, f)
            for res in r:
                if res.fade == 0.0:
                    res.reset()

    def _eso_tune(self, omega_abs: float) -> None:
        self.eso.tune(eso_frequencies(self.p.eso, self.p.pole_pairs, omega_abs, self.rotor_speed_rad_s))

    def speed_step(self, omega_ref: float, omega_meas: float) -> float:
        lim = self.p.iq_max_A
        hold = self.speed_saturated
        if not (math.isfinite(omega_ref) and math.isfinite(omega_meas)):
            self.fault |= 2
            return self.iq_ref_A
        self._tune(omega_meas)
        e = omega_ref - omega_meas
        rotor_prev = self.rotor_angle_rad
        self.rotor_angle_rad = mod_2pi(rotor_prev + self.rotor_speed_rad_s * self.p.ts_speed_s)
        e_pi, ff = e, 0.0
        ff_def = self.p.ff
        if self.speed_on and (self.rc or ff_def.table_A):
            theta = mod_2pi(self.gimbal_angle_rad)  # once per sample for every table
            if self.rc:
                learn = not hold and self.rc_primed
                d_theta = wrap_pi(theta - self.rc_gimbal_prev_rad)
                d_rotor = wrap_pi(self.rotor_angle_rad - rotor_prev)
                for d, rc, c in zip(self.p.rc, self.rc, self.rc_bins_per_rad):
                    external = d.angle == "external"
                    x = c * (self.rotor_angle_rad if external else theta)
                    e_pi = e_pi + table_read(rc.table, rc.mask, x)
                    if learn:
                        rc.update(x, c * (d_rotor if external else d_theta), e)
                self.rc_gimbal_prev_rad = theta
                self.rc_primed = True
            if ff_def.table_A:
                ff = table_read(ff_def.table_A, len(ff_def.table_A) - 1, self.ff_bins_per_rad * theta)
        f, u_pi, pi_stepped = 0.0, 0.0, True
        if self.eso:  # the observer runs from init
            if self.eso.n_harm:
                self._eso_tune(abs(omega_meas))
            f = self.eso.step(omega_meas, self.iq_ref_A)
        if self.adrc and self.speed_on and not self.eso_engage:
            u, pi_stepped = self.p.eso.gain_As_per_rad * e_pi, False
        else:
            u = u_pi = self.pi_speed.step(e_pi)
        for entry in self.entries:
            if entry.d.loop == "speed":
                u = u + _res_step(entry.r[0], e, hold)
        if ff_def.table_A and self.speed_on:
            u = u + ff
        if self.eso and self.speed_on:
            if self.eso_engage:  # the bumpless switch: this step gives the PI law's command
                delta = (self.p.eso.gain_As_per_rad * e_pi - u_pi if self.adrc else 0.0) - self.eso.inv_b0 * f
                self.eso_engage = False
                if self.adrc:
                    self.eso_bump_A = -delta
                else:
                    self.pi_speed.x, self.pi_speed.x_prev = self.pi_speed.x - delta, self.pi_speed.x_prev - delta
            else:  # ADRC: the switch's difference decays, b[n] = exp(-w_c Ts) b[n-1]
                u = u - self.eso.inv_b0 * f
                if self.adrc:
                    self.eso_bump_A = self.eso_bump_decay * self.eso_bump_A
                    u = u + self.eso_bump_A
        if not math.isfinite(u):  # as servo.c: a state overflowed; hold, MPRC_FAULT_SPEED_STATE
            self.fault |= 8
            return self.iq_ref_A
        out = lim if u > lim else (-lim if u < -lim else u)
        self.speed_saturated = out != u
        if self.speed_saturated and e_pi * u > 0.0 and pi_stepped:
            self.pi_speed.undo()
        self.iq_ref_A = out
        return out

    def current_step(self, iq_ref: float, i_d: float, i_q: float) -> tuple[float, float]:
        vmax = self.p.v_max_V
        hold = self.current_saturated
        if not (math.isfinite(iq_ref) and math.isfinite(i_d) and math.isfinite(i_q)):
            self.fault |= 1
            return 0.0, 0.0
        ed, eq = -i_d, iq_ref - i_q
        ud, uq = self.pi_d.step(ed), self.pi_q.step(eq)
        for entry in self.entries:
            if entry.d.loop == "current":
                ud = ud + _res_step(entry.r[0], ed, hold)
                uq = uq + _res_step(entry.r[1], eq, hold)
        mag2 = ud * ud + uq * uq
        self.current_saturated = vmax > 0.0 and mag2 > vmax * vmax
        if self.current_saturated:
            k = vmax / math.sqrt(mag2)
            if ed * ud > 0.0:
                self.pi_d.undo()
            if eq * uq > 0.0:
                self.pi_q.undo()
            ud, uq = ud * k, uq * k
        return ud, uq
