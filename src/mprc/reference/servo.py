"""The servo of ``mprc_servo`` (core/control/src/servo.c) in pure Python: the speed PI with the speed
resonators, the observer, the repetitive controllers and the feedforward table over the d/q current PIs
with the current resonators."""

from __future__ import annotations

import math

from mprc.config.bank import ResonatorDef
from mprc.config.capacities import PI_FORMS
from mprc.config.schedules import Schedule
from mprc.controllers.params import ServoParams
from mprc.reference.eso import Eso, eso_frequencies
from mprc.reference.pi import PI
from mprc.reference import trig
from mprc.reference.rc import TWO_PI, Rc, table_read
from mprc.reference.resonator import Resonator, Rotation, schedule_eval_near

__all__ = ["Servo", "wrap_pi", "mod_2pi"]


def wrap_pi(d: float) -> float:
    """d in (-2 pi, 2 pi) wrapped into [-pi, pi], as servo.c's ``wrap_pi``."""
    return d - TWO_PI if d > math.pi else (d + TWO_PI if d < -math.pi else d)


def mod_2pi(a: float) -> float:
    """a mod 2 pi in [0, 2 pi) as servo.c's ``mod_2pi`` (0 where that fails: a non-finite angle)."""
    if not math.isfinite(a):
        return 0.0
    r = a - TWO_PI * math.floor(a / TWO_PI)
    return r if 0.0 <= r < TWO_PI else 0.0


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
        points = [trig.sincos(t) for t in schedule.theta_rad]  # as mprc_servo_init
        self.cos_point = [c for _, c in points]
        self.sin_point = [s for s, _ in points]


class Servo:
    """``mprc_servo`` in Python: speed PI + speed resonators over d/q current PI + current resonators."""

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
        self.hold_rm1 = [trig.expm1(-ts / p.hold_decay_s) for ts in self.ts]
        self.eso = Eso.of(p.eso, p.ts_speed_s) if p.eso.on else None
        self.adrc = bool(p.eso.on) and p.eso.gain_As_per_rad > 0.0
        self.eso_bump_decay = (
            trig.exp(-p.eso.gain_As_per_rad * p.eso.b0_rad_s2_per_A * p.ts_speed_s) if p.eso.on else 0.0
        )
        self.rc = [Rc(d.n_bins, d.gain, d.q, d.lead_samples) for d in p.rc]
        # c = order N / 2 pi [bins/rad of the table's angle], as mprc_servo_init
        self.rc_bins_per_rad = [float(d.order * d.n_bins) / TWO_PI for d in p.rc]
        self.ff_bins_per_rad = float(p.ff.order * len(p.ff.table_A)) / TWO_PI
        # rows a current step retunes: ceil(rows / (M - 1)), M = ts_speed / ts_current rounded, none in the
        # speed step's own tick (M = 1: all rows in it)
        m = p.ts_speed_s / p.ts_current_s + 0.5
        self.retune_per_step = -(-len(self.entries) // (1 if m < 2.0 else int(m) - 1))
        self.retune_start = 0 if m < 2.0 else -self.retune_per_step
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
        self._tune_groups(0.0)  # every row at once
        self._tune_rows(len(self.entries) - self.retune_next)

    def preload(self, iq_A: float, ud_V: float, uq_V: float) -> int:
        """0, or 6 (MPRC_ERR_PARAM) leaving everything as it was, as ``mprc_servo_preload``."""
        vmax = self.p.v_max_V
        if (
            not all(math.isfinite(v) for v in (iq_A, ud_V, uq_V))
            or abs(iq_A) > self.p.iq_max_A
            or (vmax > 0.0 and ud_V * ud_V + uq_V * uq_V > vmax * vmax)
        ):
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

    def _tune_groups(self, omega: float) -> None:
        """As servo.c ``tune_groups``: each group's rotation for the signed measured gimbal speed
        ``omega`` [rad/s] and |Omega|, kept for the rows' retune that the current steps make."""
        self.base_rot = [
            Rotation.of(b * (self.rotor_speed_rad_s if g & 1 else omega) * self.ts[g]) if b else None
            for g, b in enumerate(self.base)
        ]
        self.retune_omega, self.retune_rotor = omega, self.rotor_speed_rad_s
        self.retune_next = self.retune_start  # negative: the speed step's own tick retunes no row

    def _tune_rows(self, n: int) -> None:
        """As servo.c ``tune_rows``: ``n`` steps of the pending retune, a row each, none while
        ``retune_next`` is negative (the speed step's own tick)."""
        while n > 0 and self.retune_next < len(self.entries):
            if self.retune_next >= 0:
                self._tune_row(self.entries[self.retune_next])
            self.retune_next += 1
            n -= 1

    def _tune_row(self, e: _BankEntry) -> None:
        """As servo.c ``tune_row``, at the speeds of the last `_tune_groups`."""
        omega = self.retune_omega
        omega_abs = abs(omega)
        base = self.base_rot
        d, ts, r = e.d, self.ts[e.group], e.r
        w = e.multiple * (self.retune_rotor if d.external else omega_abs)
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
                r[0].tune_cs(
                    rot, e.cos_theta, -e.sin_theta if negative else e.sin_theta, d.gain * fade, ts, 1.0
                )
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
        self._tune_rows(len(self.entries) - self.retune_next)  # the last period's rows not yet retuned
        self._tune_groups(omega_meas)  # the rows follow in the current steps
        e = omega_ref - omega_meas
        rotor_prev = self.rotor_angle_rad
        if self.rc:  # for the repetitive controllers only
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
                    self.pi_speed.x, self.pi_speed.x_prev = (
                        self.pi_speed.x - delta,
                        self.pi_speed.x_prev - delta,
                    )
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
        u = self._current_control(iq_ref, i_d, i_q)
        self._tune_rows(self.retune_per_step)  # after the outputs, the speed step's retune, spread
        return u

    def _current_control(self, iq_ref: float, i_d: float, i_q: float) -> tuple[float, float]:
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
