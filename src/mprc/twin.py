"""Pure-Python twin of the C controllers: the oracle the C core is tested against.

Each class does the arithmetic of its C counterpart in the same order (in double), so the
double build of the C core must agree with it to the last bit or nearly; see
``core/include/mprc/*.h`` for the continuous forms and the difference equations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mprc.schedules import Schedule

__all__ = ["PI", "PI_FORMS", "Rotation", "Resonator", "schedule_eval", "Servo", "ServoParams", "RESONATORS"]

#: discretizations of the PIs C(s) = Kp + Ki/s, in the order of the C enum mprc_pi_form (pi.h)
PI_FORMS = ("backward", "forward", "tustin")

#: resonator names in the order of the C enum MPRC_RES_* (and of ``enable_mask`` bits)
RESONATORS = ("current_6p", "current_12p", "speed_60", "speed_rotor")




@dataclass
class PI:
    """The PI ``C(s) = Kp + Ki/s`` in one of `PI_FORMS`, with undo (core/include/mprc/pi.h).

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
        g = ts * eps * fade
        self.rot, self.gc, self.gs, self.fade = rot, g * math.cos(theta_rad), g * math.sin(theta_rad), fade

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
    f, th = s.frequency_rad_s, s.theta_rad
    last = len(f) - 1
    if w < f[0]:
        return th[0]
    if w >= f[last]:
        return th[last]
    i = 0
    while i + 1 < last and w >= f[i + 1]:
        i += 1
    if not s.interpolate:
        return th[i]
    return th[i] + (th[i + 1] - th[i]) * ((w - f[i]) / (f[i + 1] - f[i]))


def _res_step(r: Resonator, e: float, hold: bool) -> float:
    """As servo.c: a faded-out resonator (zero state and gains) is skipped and gives +0."""
    return 0.0 if r.fade == 0.0 else r.step(e, hold)


@dataclass
class ServoParams:
    """Mirror of ``mprc_servo_params`` (units in core/include/mprc/servo.h)."""

    ts_current_s: float
    ts_speed_s: float
    kp_current_V_per_A: float
    ki_current_V_per_As: float
    kp_speed_As_per_rad: float
    ki_speed_A_per_rad: float
    v_max_V: float
    iq_max_A: float
    pole_pairs: float
    eps_i: float
    eps_v: float
    eps_rotor: float
    fade_low_rad_s: float
    fade_high_rad_s: float
    hold_decay_s: float
    enable_mask: int
    current_q: bool
    current_d: bool
    schedules: dict[str, Schedule] = field(default_factory=dict)
    current_form: str = "backward"  # one of PI_FORMS (mprc_pi_form in C)
    speed_form: str = "backward"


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
        self.res_d = [Resonator(), Resonator()]
        self.res_q = [Resonator(), Resonator()]
        self.res_speed = [Resonator(), Resonator()]
        self.hold_rm1 = math.expm1(-p.ts_speed_s / p.hold_decay_s)  # held phasor: exp(-Ts/tau) - 1
        self.reset()

    def reset(self) -> None:
        for pi in (self.pi_d, self.pi_q, self.pi_speed):
            pi.x = pi.x_prev = pi.e_prev = 0.0
        for r in self.res_d + self.res_q + self.res_speed:
            r.reset()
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
        switched = (self.res_q + self.res_d if current_on != self.current_on else []) + (
            self.res_speed if speed_on != self.speed_on else [])
        for r in switched:
            r.reset()
            r.gc = r.gs = r.fade = 0.0
        self.current_on, self.speed_on = current_on, speed_on

    def set_rotor_speed(self, w: float) -> None:
        if not math.isfinite(w):
            self.fault |= 4
            return
        self.rotor_speed_rad_s = abs(w)

    def _tune(self, omega: float) -> None:
        """As servo.c ``tune``: ``omega`` is the signed measured gimbal speed [rad/s]."""
        p = self.p
        omega_abs = abs(omega)
        w6 = 6.0 * p.pole_pairs * omega_abs
        wr = self.rotor_speed_rad_s
        fade = min(1.0, max(0.0, (omega_abs - p.fade_low_rad_s) / (p.fade_high_rad_s - p.fade_low_rad_s)))
        rot6 = Rotation.of(w6 * p.ts_current_s)
        rot12 = rot6.doubled()
        f = [  # output weights; the 6p omega speed resonator's input fades instead
            fade if self.current_on and w6 * p.ts_current_s < math.pi else 0.0,
            fade if self.current_on and 2.0 * w6 * p.ts_current_s < math.pi else 0.0,
            1.0 if self.speed_on and w6 * p.ts_speed_s < math.pi else 0.0,
            1.0 if self.speed_on and wr * p.ts_speed_s < math.pi else 0.0,
        ]
        f = [fi if p.enable_mask & (1 << i) else 0.0 for i, fi in enumerate(f)]
        for i in range(2):
            w = w6 if i == 0 else 2.0 * w6
            th = schedule_eval(p.schedules[RESONATORS[i]], w)
            rot = rot6 if i == 0 else rot12
            self.res_q[i].tune(rot, th, p.eps_i, p.ts_current_s, f[i] if p.current_q else 0.0)
            self.res_d[i].tune(rot, th, p.eps_i, p.ts_current_s, f[i] if p.current_d else 0.0)
        # the 6p omega speed handover: the phasor turns with the signed angle; below fade_low it
        # is held (no input) and decays by exp(-Ts/tau) per sample
        th60 = schedule_eval(p.schedules["speed_60"], w6)
        rot60 = Rotation.of(6.0 * p.pole_pairs * omega * p.ts_speed_s)
        if f[2] == 0.0:
            self.res_speed[0].tune(rot60, th60, p.eps_v, p.ts_speed_s, 0.0)
        else:
            if fade == 0.0:
                rot60 = Rotation(rot60.cm1 + self.hold_rm1 * (1.0 + rot60.cm1), rot60.sn * (1.0 + self.hold_rm1))
            self.res_speed[0].tune(rot60, -th60 if omega < 0.0 else th60, p.eps_v * fade, p.ts_speed_s, 1.0)
        self.res_speed[1].tune(Rotation.of(wr * p.ts_speed_s), schedule_eval(p.schedules["speed_rotor"], wr),
                               p.eps_v * p.eps_rotor, p.ts_speed_s, f[3])
        for r in self.res_q + self.res_d + self.res_speed:
            if r.fade == 0.0:
                r.reset()

    def speed_step(self, omega_ref: float, omega_meas: float) -> float:
        lim = self.p.iq_max_A
        if not (math.isfinite(omega_ref) and math.isfinite(omega_meas)):
            self.fault |= 2
            return self.iq_ref_A
        self._tune(omega_meas)
        e = omega_ref - omega_meas
        u = (self.pi_speed.step(e) + _res_step(self.res_speed[0], e, self.speed_saturated)
             + _res_step(self.res_speed[1], e, self.speed_saturated))
        out = lim if u > lim else (-lim if u < -lim else u)
        self.speed_saturated = out != u
        if self.speed_saturated and e * u > 0.0:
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
        ud = self.pi_d.step(ed) + _res_step(self.res_d[0], ed, hold) + _res_step(self.res_d[1], ed, hold)
        uq = self.pi_q.step(eq) + _res_step(self.res_q[0], eq, hold) + _res_step(self.res_q[1], eq, hold)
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
