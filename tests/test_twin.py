"""The C controllers equal their pure-Python twins sample for sample (random gains and inputs)."""

import ctypes as C
import dataclasses
import math

import numpy as np
import pytest

from mprc.sim.binding import core
from mprc.config import preset
from mprc.sim.kernel import c_servo_params
from mprc.controllers.from_config import controller_params
from mprc.config.schedules import Schedule
from mprc.reference.pi import PI
from mprc.reference.resonator import Rotation, Resonator, schedule_eval
from mprc.reference.servo import Servo


def random_bank(rng) -> list[dict]:
    """A random bank: 1 to 10 rows of any loop, angle, order, axes and low-speed mode (no repeats)."""
    rows, seen = [], set()
    for _ in range(int(rng.integers(1, 11))):
        loop = str(rng.choice(["current", "speed"]))
        angle = str(rng.choice(["electrical", "mechanical", "external"]))
        order = int(rng.choice([1, 2, 3, 6, 12, 30, 60]))
        if (loop, angle, order) in seen:
            continue
        seen.add((loop, angle, order))
        rows.append(
            {
                "loop": loop,
                "angle": angle,
                "order": order,
                "axes": str(rng.choice(["d", "q", "dq"])),
                "low_speed": str(rng.choice(["auto", "none", "fade", "hold"])),
                "gain": float(rng.uniform(0, 2e4 if loop == "current" else 1e4)),
            }
        )
    return rows


def random_params(rng, paper_bank: bool = False):
    """Random loop gains and limits; the paper's bank (its eps and axes random) or a random bank, with
    random schedules (interpolated or not)."""
    values = {
        "current.K_p_V_per_A": rng.uniform(5, 60),
        "current.K_i_V_per_As": rng.uniform(1e3, 8e4),
        "speed.K_p_As_per_rad": rng.uniform(1, 20),
        "speed.K_i_A_per_rad": rng.uniform(100, 9000),
        "speed.i_q_max_A": rng.uniform(0.5, 3),
        "inverter.V_dc_V": rng.uniform(5, 40),
        "mprc.eps_i": rng.uniform(0, 2e4),
        "mprc.eps_v": rng.uniform(0, 1e4),
        "mprc.eps_Omega": rng.uniform(0, 1),
        "motor.pole_pairs": int(rng.choice([10, 10, 4, 5])),
    }
    if paper_bank:
        values |= {
            "resonator[1].axes": str(rng.choice(["d", "q", "dq"])),
            "resonator[2].gain": float(rng.uniform(0, 2e4)),
        }
    else:
        values["resonator"] = random_bank(rng)
    cfg = preset("paper").replace(values)
    schedules = {}
    for row in cfg["resonator"]:
        name = f"{row['loop']}_{ {'electrical': 'elec', 'mechanical': 'mech', 'external': 'ext'}[row['angle']] }_{row['order']}"
        w = np.sort(rng.uniform(0, 2000, 5))
        schedules[name] = Schedule(tuple(w), tuple(rng.uniform(-3, 3, 5)), interpolate=bool(rng.integers(2)))
    return controller_params(cfg, schedules)


class CServo:
    """The C servo through ctypes, with the twin's method names."""

    def __init__(self, params, precision="double"):
        self.k = core(precision)
        self.buf = self.k.new_servo()
        self.c_params = c_servo_params(params, precision)
        assert self.k.lib.mprc_servo_init(self.buf, C.byref(self.c_params)) == 0
        self.u = (self.k.real * 2)()

    def preload(self, iq, ud, uq):
        return self.k.lib.mprc_servo_preload(self.buf, iq, ud, uq)

    def enable(self, cur, spd):
        self.k.lib.mprc_servo_enable(self.buf, cur, spd)

    def set_rotor_speed(self, w):
        self.k.lib.mprc_servo_set_rotor_speed(self.buf, w)

    def speed_step(self, ref, meas):
        return self.k.lib.mprc_servo_speed_step(self.buf, ref, meas)

    def current_step(self, iq_ref, i_d, i_q):
        self.k.lib.mprc_servo_current_step(self.buf, iq_ref, i_d, i_q, self.u)
        return self.u[0], self.u[1]

    @property
    def fault(self):
        return self.k.lib.mprc_servo_fault(self.buf)


def drive(servo, rng_inputs, n_speed=300, enabled=lambda k: (k >= 20, k >= 40)):
    """A random multirate input sequence (with speed sweeps, reversals, saturation, switch-on);
    ``enabled(k)``: the (current, speed) switches at speed sample k."""
    out = []
    servo.preload(0.1, -0.2, 1.0)
    for k in range(n_speed):
        r = rng_inputs[k]
        servo.enable(*enabled(k))
        servo.set_rotor_speed(r[0])
        iq_ref = servo.speed_step(r[1], r[2])
        out.append(iq_ref)
        for j in range(20):
            out.extend(servo.current_step(iq_ref, r[3 + j % 3] * 0.1, r[4 + j % 3]))
    return np.array(out)


def inputs(rng, n_speed=300):
    omega = 2.0 * np.sin(np.linspace(0, 6 * np.pi, n_speed))  # reversals, through the fade band
    cols = [
        rng.choice([0.0, 628.3, 1047.2, 5000.0], n_speed),
        omega + rng.normal(0, 0.3, n_speed),
        omega + rng.normal(0, 0.01, n_speed),
    ]
    cols += [rng.normal(0, 2.0, n_speed) for _ in range(5)]
    return np.column_stack(cols)


@pytest.mark.parametrize("seed", range(6))
def test_c_servo_equals_python_twin_in_double(seed):
    rng = np.random.default_rng(seed)
    params = random_params(rng, paper_bank=seed % 2 == 0)
    u = inputs(rng)
    c_out = drive(CServo(params), u)
    py_out = drive(Servo(params), u)
    assert np.all(np.isfinite(c_out))
    # the same operations in the same order in IEEE double: equal to round-off of libm at most
    np.testing.assert_allclose(c_out, py_out, rtol=1e-12, atol=1e-12)
    assert np.ptp(c_out) > 0.1  # the sequence did exercise the controller


@pytest.mark.parametrize("divider", [1, 2, 3, 7])
def test_the_spread_retune_equals_the_twin_for_any_divider_and_call_pattern(divider):
    """The retune spread over the current steps (mprc/servo.h) for speed periods of 1 to 7 current
    periods, 1 to 10 rows (several rows a step when rows > M - 1), and after each speed step a random
    number of current steps, fewer than M (the next speed step finishes the retune) or more."""
    rng = np.random.default_rng(100 + divider)
    params = random_params(rng)
    params = dataclasses.replace(params, ts_speed_s=divider * params.ts_current_s)
    u = inputs(rng, 150)
    steps = rng.integers(0, divider + 3, 150)
    outs = []
    for servo in (CServo(params), Servo(params)):
        servo.preload(0.1, -0.2, 1.0)
        out = []
        for k, (r, n) in enumerate(zip(u, steps)):
            servo.enable(k >= 10, k >= 20)
            servo.set_rotor_speed(r[0])
            out.append(servo.speed_step(r[1], r[2]))
            for j in range(n):
                out.extend(servo.current_step(out[-1] if j == 0 else 0.5, r[3 + j % 3] * 0.1, r[4 + j % 3]))
        outs.append(np.array(out))
    assert np.all(np.isfinite(outs[0])) and np.ptp(outs[0]) > 0.1
    np.testing.assert_allclose(outs[0], outs[1], rtol=1e-12, atol=1e-12)


def test_a_row_takes_its_new_tune_two_ticks_after_the_speed_step_plus_its_place():
    """Paper bank (4 rows), M = 20: row r is retuned in the current step r + 1 ticks after the speed
    step's own (whose current step retunes none), so its coefficients change in that step and no other."""
    servo = Servo(controller_params(preset("paper")))
    servo.enable(True, True)
    servo.set_rotor_speed(1000.0)
    servo.speed_step(1.0, 1.0)
    for _ in range(20):
        servo.current_step(0.0, 0.0, 0.0)
    servo.set_rotor_speed(1001.0)
    servo.speed_step(1.5, 1.5)  # new speeds: new rotations for every row
    changed_at = {}
    for j in range(1, 21):
        before = [(e.r[0].rot.cm1, e.r[0].rot.sn) for e in servo.entries]
        servo.current_step(0.0, 0.0, 0.0)
        for i, e in enumerate(servo.entries):
            if (e.r[0].rot.cm1, e.r[0].rot.sn) != before[i]:
                changed_at.setdefault(i, []).append(j)
    assert changed_at == {i: [i + 2] for i in range(len(servo.entries))}


def test_non_finite_inputs_raise_fault_and_keep_states_finite():
    params = random_params(np.random.default_rng(3))
    for servo in (CServo(params), Servo(params)):
        assert servo.fault == 0
        servo.enable(True, True)
        servo.set_rotor_speed(1047.0)
        servo.speed_step(1.0, float("nan"))
        assert servo.current_step(0.5, float("inf"), 0.0) == (0.0, 0.0)
        servo.set_rotor_speed(float("nan"))
        assert math.isfinite(servo.speed_step(1.0, 0.9))
        assert all(math.isfinite(v) for v in servo.current_step(0.5, 0.0, 0.1))
        assert servo.fault == 1 | 2 | 4  # current, speed and rotor-speed input faults


def test_twin_resonator_has_its_pole_on_the_unit_circle():
    # free response after one impulse: |z| stays constant and z turns by w0 Ts per sample
    for phi in (1e-4, 0.3, 2.0):
        r = Resonator()
        r.tune(Rotation.of(phi), 0.0, 1.0, 1.0, 1.0)
        r.step(1.0, False)
        z0 = complex(r.x, r.y)
        for _ in range(1000):
            r.step(0.0, False)
        z = complex(r.x, r.y)
        assert abs(abs(z) - abs(z0)) < 1e-12
        assert abs(np.angle(z / z0) - math.remainder(1000 * phi, 2 * math.pi)) < 1e-9


def test_schedule_eval_matches_schedule_theta():
    s = Schedule((0.0, 382.0, 910.0), (-1.0, 0.0, 1.0))
    for w in (0.0, 100.0, 382.0, 500.0, 910.0, 2000.0, -1.0):
        assert schedule_eval(s, w) == s.theta(w)
    si = Schedule((0.0, 100.0, 300.0), (0.0, 1.0, -1.0), interpolate=True)
    for w in (-5.0, 0.0, 50.0, 100.0, 200.0, 300.0, 400.0):
        assert schedule_eval(si, w) == pytest.approx(si.theta(w), abs=1e-15)


@pytest.mark.parametrize("make", [CServo, Servo])
def test_switching_the_resonators_off_acts_at_once(make):
    """Disabled between two speed steps, the current resonators give nothing from the next tick:
    the servo then runs exactly like one that never switched them on."""
    params = random_params(np.random.default_rng(5))
    on_then_off, never = make(params), make(params)
    for servo, sequence in ((on_then_off, (True, False)), (never, (False, False))):
        servo.set_rotor_speed(628.3)
        servo.enable(sequence[0], sequence[0])
        servo.speed_step(1.0, 0.99)  # tunes the resonators while they are on
        servo.enable(sequence[1], sequence[1])
    a = [on_then_off.current_step(0.5, 0.01 * k, 0.4) for k in range(19)]
    b = [never.current_step(0.5, 0.01 * k, 0.4) for k in range(19)]
    assert a == b


def test_an_absurd_finite_speed_reading_gives_the_same_finite_outputs_in_c_and_twin():
    """6p omega overflows to inf: every gimbal-speed resonator fades out (above Nyquist) and is skipped."""
    params = random_params(np.random.default_rng(1))
    outs = []
    for servo in (CServo(params), Servo(params)):
        servo.enable(True, True)
        servo.set_rotor_speed(1047.0)
        outs.append(
            [
                servo.speed_step(1.0, 1e307),
                *servo.current_step(0.5, 0.0, 0.1),
                servo.speed_step(1.0, 0.99),
                *servo.current_step(0.5, 0.0, 0.1),
            ]
        )
    assert all(math.isfinite(v) for v in outs[0]) and outs[0] == outs[1]


@pytest.mark.parametrize("make", [CServo, Servo])
def test_preload_outside_the_limits_is_refused_and_changes_nothing(make):
    params = random_params(np.random.default_rng(2))
    servo, fresh = make(params), make(params)
    for bad in ((math.nan, 0.0, 0.0), (10 * params.iq_max_A, 0.0, 0.0), (0.0, 0.0, 10 * params.v_max_V)):
        assert servo.preload(*bad) == 6
    assert servo.preload(0.1, -0.2, 1.0) == 0 and fresh.preload(0.1, -0.2, 1.0) == 0
    assert servo.speed_step(1.0, 0.9) == fresh.speed_step(1.0, 0.9)
    assert servo.current_step(0.3, 0.0, 0.2) == fresh.current_step(0.3, 0.0, 0.2)


# --- the PI forms (core/control/include/mprc/pi.h): each one in C equals its twin ------------------------


@pytest.mark.parametrize(
    "current_form,speed_form,seed",
    [("forward", "forward", 0), ("tustin", "tustin", 1), ("tustin", "forward", 2), ("backward", "tustin", 3)],
)
def test_c_servo_equals_python_twin_in_each_pi_form(current_form, speed_form, seed):
    rng = np.random.default_rng(seed)
    params = dataclasses.replace(random_params(rng), current_form=current_form, speed_form=speed_form)
    u = inputs(rng)
    c_servo = CServo(params)
    c_out = drive(c_servo, u)
    py_out = drive(Servo(params), u)
    assert np.all(np.isfinite(c_out))
    np.testing.assert_allclose(c_out, py_out, rtol=1e-12, atol=1e-12)
    # and the form did change the run: the default form gives other numbers
    back = drive(CServo(dataclasses.replace(params, current_form="backward", speed_form="backward")), u)
    assert np.abs(back - c_out).max() > 1e-6


def test_pi_forms_difference_equations():
    """A unit step (e[0] = 0): backward 2 + 0.1 n, forward 2 + 0.1 (n - 1), Tustin 2 + 0.1 (n - 1/2);
    forward is sample for sample backward with Kp - Ki Ts; an undo takes the integration back."""
    kp, ki, ts = 2.0, 100.0, 1e-3
    e = [0.0] + [1.0] * 10
    for form, lag in (("backward", 0.0), ("forward", 1.0), ("tustin", 0.5)):
        pi = PI(kp, ki, ts, form)
        u = [pi.step(x) for x in e]
        assert u[-1] == pytest.approx(kp + ki * ts * (10 - lag), rel=1e-12)
        x = pi.x
        pi.step(3.0)
        pi.undo()
        assert pi.x == x
    rng = np.random.default_rng(0)
    fwd, back = PI(kp, ki, ts, "forward"), PI(kp - ki * ts, ki, ts, "backward")
    errs = rng.normal(size=200)
    np.testing.assert_allclose([fwd.step(x) for x in errs], [back.step(x) for x in errs], rtol=0, atol=1e-12)


@pytest.mark.parametrize("form", ["backward", "forward", "tustin"])
@pytest.mark.parametrize("make", [CServo, Servo])
def test_preload_holds_its_outputs_in_each_pi_form(make, form):
    params = dataclasses.replace(
        random_params(np.random.default_rng(4)), current_form=form, speed_form=form, resonators=()
    )
    servo = make(params)
    servo.speed_step(0.7, 0.2)  # leaves an e[n-1] that the preload must clear (Tustin)
    servo.current_step(0.3, 0.1, 0.0)
    assert servo.preload(0.2, -0.3, 0.5) == 0
    for _ in range(3):
        iq = servo.speed_step(1.0, 1.0)
        assert iq == 0.2
        assert servo.current_step(iq, 0.0, iq) == (-0.3, 0.5)


def test_an_unknown_pi_form_is_refused_by_c_and_twin():
    params = random_params(np.random.default_rng(0))
    k = core("double")
    for field_name in ("current_form", "speed_form"):
        c_params = c_servo_params(params)
        setattr(c_params, field_name, 3)
        assert k.lib.mprc_servo_init(k.new_servo(), C.byref(c_params)) == 6  # MPRC_ERR_PARAM
        with pytest.raises(ValueError, match="PI form 'trapezoid' is invalid"):
            Servo(dataclasses.replace(params, **{field_name: "trapezoid"}))
