"""The ESO's resonant terms (harmonic oscillator states at the known frequencies, an internal-model ESO:
core/control/include/mprc/eso.h) and the bumpless switch from the PI to the ESO law at the switch-on.

C against its twin bit for bit in double (alone, and in the servo with the frequencies following the
speeds); every pole of the estimation error where the bandwidths put it; the estimate of a sinusoidal
disturbance without lag; the loop's margins with the terms, against simulated sines; the command at the
switch-on."""

import ctypes as C
import math

import numpy as np
import pytest

import mprc
from mprc import RPM, Profile, Scenario
from mprc.config import ConfigError, preset
from mprc.sim.binding import core
from mprc.controllers.from_config import controller_params, eso_harmonics
from mprc.analysis.alternatives import eso_error_matrix
from mprc.reference.eso import Eso
from mprc.reference.servo import Servo

from test_alternatives import loop_gain_by_simulating_a_sine
from test_twin import CServo, drive, inputs


class CEso:
    """mprc_eso with harmonics through ctypes."""

    def __init__(self, w_o, b0, ts, n=0, w_h=0.0, w_min=0.0):
        self.k = core("double")
        self.buf = C.create_string_buffer(self.k.layout["mprc_eso"][None][1])
        self.status = self.k.lib.mprc_eso_init(self.buf, w_o, b0, ts)
        if self.status == 0:
            self.status = self.k.lib.mprc_eso_init_harmonics(self.buf, n, w_h, w_min)
        self.n = n

    def tune(self, w):
        self.k.lib.mprc_eso_tune(self.buf, (self.k.real * max(self.n, 1))(*w))

    def step(self, y, u):
        return self.k.lib.mprc_eso_step(self.buf, y, u)


def _frequencies(rng, n, steps):
    """Frequencies [rad/s] that wander, cross each other, pass w_min and Nyquist and go non-finite."""
    w = np.cumsum(rng.normal(0, 3.0, (steps, n)), axis=0) + rng.uniform(10, 900, n)
    w[steps // 3, 0] = math.nan
    w[steps // 2 : steps // 2 + 10, 1 % n] = w[steps // 2 : steps // 2 + 10, 0] + 1.0  # two modes meet
    w[-20:, -1] = 3200.0  # past Nyquist (1 kHz)
    return w


def test_c_eso_with_harmonics_equals_its_twin_bit_for_bit():
    rng = np.random.default_rng(11)
    for n, w_h, w_min in ((1, 50.0, 20.0), (2, 200.0, 5.0), (4, 30.0, 20.0)):
        c, py = CEso(2500.0, 45.8, 1e-3, n, w_h, w_min), Eso(2500.0, 45.8, 1e-3, n, w_h, w_min)
        assert c.status == 0
        ws, y, u = _frequencies(rng, n, 600), rng.normal(0, 1, 600), rng.normal(0, 2, 600)
        out_c, out_py, active = [], [], 0
        for k in range(600):
            c.tune(ws[k]), py.tune(ws[k])
            out_c.append(c.step(y[k], u[k]))
            out_py.append(py.step(y[k], u[k]))
            active += sum(py.active)
        assert np.array_equal(out_c, out_py)
        assert np.ptp(out_c) > 0 and 0 < active < 600 * n  # the terms acted, and switched


def test_eso_init_harmonics_refuses_a_count_bandwidth_or_minimum_out_of_range():
    for n, w_h, w_min, status in (
        (5, 50.0, 20.0, 6),
        (-1, 50.0, 20.0, 6),
        (2, 0.0, 20.0, 3),
        (2, 50.0, 0.0, 3),
        (2, 3e4, 20.0, 3),
        (2, math.nan, 20.0, 3),
        (0, 0.0, 0.0, 0),
    ):
        assert CEso(2500.0, 45.8, 1e-3, n, w_h, w_min).status == status, (n, w_h, w_min)


@pytest.mark.parametrize("w", [[60.0], [60.0, 1047.2], [30.0, 60.0, 628.3, 1047.2]])
def test_every_pole_of_the_estimation_error_is_where_the_bandwidths_put_it(w):
    # the characteristic polynomial of (I - L C) A is (z - beta)^2 (z - beta_h)^(2K), coefficient by
    # coefficient (the multiple roots themselves split by rounding); a gain 0.1 % off is caught
    o = Eso(2500.0, 45.8, 1e-3, len(w), 50.0, 20.0)
    o.tune(w)
    assert all(o.active)
    want = np.poly([math.exp(-2.5)] * 2 + [math.exp(-0.05)] * (2 * len(w)))
    np.testing.assert_allclose(np.poly(eso_error_matrix(o)), want, rtol=0, atol=1e-9)
    o.lx[0] *= 1.001
    assert np.max(np.abs(np.poly(eso_error_matrix(o)) - want)) > 1e-7


def test_the_estimate_tracks_a_sinusoidal_disturbance_without_lag_and_gao_s_eso_lags():
    # the observer's own model (Euler, Ts) with f = d0 + A sin(w t): with the term at w the estimate's
    # error decays to rounding; without it (Gao's ESO at the same w_o) it stays a fraction of A
    ts, b0, w, amp = 1e-3, 45.8, 60.0, 5.0
    rng = np.random.default_rng(2)
    errors = {}
    for n in (0, 1):
        o = Eso(2500.0, b0, ts, n, 50.0, 20.0)
        if n:
            o.tune([w])
        y, err = 0.3, []
        o.step(y, 0.0)
        for k in range(3000):
            u = float(rng.normal(0, 0.1))
            f = 2.0 + amp * math.sin(w * k * ts)
            y = y + ts * (f + b0 * u)
            f_next = 2.0 + amp * math.sin(
                w * (k + 1) * ts
            )  # the model's f at t_{n+1}, which z2 + x estimates
            err.append(o.step(y, u) - f_next)
        errors[n] = np.max(np.abs(err[-500:]))
    assert errors[1] < 1e-10 * amp  # measured 9.5e-13 rad/s^2 (rounding), 500 times below
    assert errors[0] > 0.01 * amp  # measured 0.35 rad/s^2


@pytest.mark.parametrize("which", ["bank", "orders"])
def test_c_servo_with_resonant_terms_equals_its_twin_bit_for_bit(which):
    cfg = preset("corrected").replace(
        {"eso.harmonics": which, "eso.mechanical_orders": [60, 120], "eso.external_orders": [1]}
    )
    params = controller_params(cfg, method="eso")
    assert len(params.eso.harmonics) == (2 if which == "bank" else 3)
    u = inputs(np.random.default_rng(21), 600)
    c_out, py_out = drive(CServo(params), u), drive(Servo(params), u)
    assert np.array_equal(c_out, py_out)
    import dataclasses

    plain = drive(Servo(dataclasses.replace(params, eso=dataclasses.replace(params.eso, harmonics=()))), u)
    assert np.max(np.abs(plain - py_out)) > 1e-3  # the terms acted


def test_the_harmonics_field_bad_input():
    with pytest.raises(
        ConfigError, match=r"eso.harmonics = 'orders' is invalid with eso.mechanical_orders = \[\]"
    ):
        preset("corrected").replace({"eso.harmonics": "orders"})
    with pytest.raises(
        ConfigError, match=r"eso.mechanical_orders = \[60.5\] is invalid: expected integer orders"
    ):
        preset("corrected").replace({"eso.mechanical_orders": [60.5]})
    with pytest.raises(ConfigError, match=r"hold 5 orders: expected at most 4"):
        preset("corrected").replace({"eso.mechanical_orders": [1, 2, 3], "eso.external_orders": [1, 2]})
    assert eso_harmonics(preset("corrected")) == ()  # none by default: every earlier result unchanged
    assert eso_harmonics(preset("corrected").replace({"eso.harmonics": "bank"})) == (
        ("mechanical", 60),
        ("external", 1),
    )


def test_the_switch_to_the_eso_law_is_bumpless():
    # Case 2 at 10000 rpm: the PI until 0.25 s, then the ADRC law with the resonant terms. The command at
    # the switch sample is the PI's own, bit for bit (the runs are the same until then), and the
    # difference to the ESO law's command then decays at w_c: the steps of the 20 samples after it stay
    # within the PI's own sample-to-sample steps of the 0.1 s before (measured: 0.232 A against 0.300 A;
    # with the estimate's constant part shifted instead, as first built, 0.425 A), and the law does take
    # over (up to 0.36 A from the PI's command over those 20 samples).
    cfg = preset("corrected").replace({"eso.harmonics": "bank"})
    base = dict(
        duration_s=0.4,
        speed_ref=Profile.constant(1.0),
        rotor_speed=Profile.constant(10000 * RPM),
        current_compensation_on_s=math.inf,
    )
    r = mprc.simulate(cfg, Scenario(**base, speed_compensation_on_s=0.25, method="eso"))
    p = mprc.simulate(cfg, Scenario(**base, speed_compensation_on_s=math.inf, method="mprc"))
    idx = np.arange(0, len(r.t_s), round(cfg.T_speed_s / cfg.T_current_s))
    iq, iq_pi = r["i_q_ref_A"][idx], p["i_q_ref_A"][idx]
    k = int(np.argmax(r.t_s[idx] >= 0.25))
    assert np.array_equal(iq[: k + 1], iq_pi[: k + 1])
    before = np.max(np.abs(np.diff(iq[k - 100 : k])))
    assert np.max(np.abs(np.diff(iq[k : k + 20]))) <= before
    assert np.max(np.abs(iq[k + 1 : k + 21] - iq_pi[k + 1 : k + 21])) > 0.1


def test_the_margin_with_the_resonant_terms_holds_on_the_discrete_loop_and_in_the_simulator():
    # The bank's terms (60 omega, Omega) at omega 1 rad/s, 10000 rpm (w_h = w_o / 25 = 100 rad/s): the
    # discrete loop's smallest margin is at a crossover at 215.8 rad/s (between the two terms), 33.67 deg
    # (gain margin 7.4 dB). The simulator's loop gain at 0.9 and 1.1 times it (sines of 0.01 rad/s on the
    # reference, no periodic disturbance) is the model's to 3.2e-6 in |L| and 4.5e-5 deg in phase
    # (measured); tolerances 1e-4 and 1e-3 deg. The crossover lies between the two sines.
    from mprc.analysis.alternatives import eso_loop, eso_loop_parts

    cfg = preset("corrected").replace(
        {"eso.harmonics": "bank", "cogging": [], "flux": [], "load": [], "rotor.JrAr_kgm2": 0.0}
    )
    rotor = 10000 * RPM
    e = eso_loop(cfg, 1.0, rotor_speed_rad_s=rotor)
    assert e.stable and e.phase_margin_deg >= 30.0 and e.harmonics_rad_s == pytest.approx((60.0, rotor))
    f = np.array([0.9, 1.1]) * e.crossover_rad_s / (2 * np.pi)
    l_sim = np.array([loop_gain_by_simulating_a_sine(cfg, x, rotor, duration_s=1.5, skip=1 / 3) for x in f])
    p, _, k_y = eso_loop_parts(cfg, 1.0, 2 * np.pi * f, rotor_speed_rad_s=rotor)
    l_model = -k_y * p
    np.testing.assert_allclose(np.abs(l_sim), np.abs(l_model), rtol=1e-4)
    assert np.max(np.abs(np.degrees(np.angle(l_sim / l_model)))) < 1e-3
    assert (abs(l_sim[0]) - 1.0) * (abs(l_sim[1]) - 1.0) < 0  # |L| = 1 between them


def test_a_command_that_comes_out_non_finite_is_held_and_raises_the_fault():
    """Review finding: four terms crowded near Nyquist (orders 60, 120 and Omega, 2 Omega at 20 rad/s and
    10000 rpm) overflow the float observer; its NaN passed the speed task's clamp into iq_ref. Now the
    command is held and MPRC_FAULT_SPEED_STATE raised (sticky), in C as in the twin."""
    cfg = preset("corrected").replace(
        {"eso.harmonics": "orders", "eso.mechanical_orders": [60, 120], "eso.external_orders": [1, 2]}
    )
    sc = Scenario(
        duration_s=0.5,
        method="eso",
        speed_ref=Profile.constant(20.0),
        rotor_speed=Profile.constant(10000 * RPM),
        speed_compensation_on_s=0.25,
        current_compensation_on_s=0.25,
    )
    r = mprc.simulate(cfg, sc, precision="float")
    assert np.all(np.isfinite(r["i_q_ref_A"]))
    assert r.summary([60.0])["faults"] == ["non-finite speed command (a controller state overflowed)"]
    # a finite but absurd speed reading (1e307 rad/s) overflows the observer in double too
    params = controller_params(preset("corrected"), method="eso")
    outs = []
    for servo in (CServo(params), Servo(params)):
        servo.enable(True, True)
        held = [servo.speed_step(1.0, 0.5) for _ in range(3)]
        held += [servo.speed_step(1.0, 1e307) for _ in range(12)]
        outs.append((held, servo.fault))
    assert outs[0] == outs[1] and outs[0][1] == 8, outs
    assert all(math.isfinite(v) for v in outs[0][0])


@pytest.mark.parametrize("w_c, harmonics", [(500.0, "none"), (0.0, "none"), (500.0, "bank"), (0.0, "bank")])
def test_switching_the_eso_off_and_on_again_equals_the_twin_bit_for_bit(w_c, harmonics):
    """The switch-off path (the ADRC's last command handed to the PI's integrator; beside the PI, the
    compensation taken out), toggled every 37 speed samples, in C as in the twin."""
    cfg = preset("corrected").replace({"eso.controller_bandwidth_rad_s": w_c, "eso.harmonics": harmonics})
    params = controller_params(cfg, method="eso")
    u = inputs(np.random.default_rng(5), 600)

    def toggled(k):
        return k >= 20, k >= 40 and (k // 37) % 2 == 0

    c_out, py_out = drive(CServo(params), u, 600, toggled), drive(Servo(params), u, 600, toggled)
    assert np.all(np.isfinite(c_out)) and np.array_equal(c_out, py_out)
    always = drive(Servo(params), u, 600)
    assert np.max(np.abs(always - py_out)) > 1e-3  # the switch acted


def test_design_refuses_resonant_terms_so_crowded_that_the_observer_s_poles_move(tmp_path, capsys):
    """Review finding: four terms (orders 60, 120 omega and Omega, 2 Omega) pass the spectral radius
    (0.988 at omega 1 rad/s, 10000 rpm) while the simulator diverges; their poles, placed at one radius,
    move under rounding by 0.05 of the way to the unit circle (the bank's: at most 4.1e-4)."""
    from mprc.analysis.alternatives import OBSERVER_SLACK, eso_loop
    from mprc.cli import main as cli

    crowded = {"eso.harmonics": "orders", "eso.mechanical_orders": [60, 120], "eso.external_orders": [1, 2]}
    for changes, placed in (({"eso.harmonics": "bank"}, True), (crowded, False)):
        e = eso_loop(preset("corrected").replace(changes), 1.0, rotor_speed_rad_s=10000 * RPM)
        moved = (e.observer_radius - e.observer_placed_radius) / (1 - e.observer_placed_radius)
        assert e.stable and e.observer_well_placed == placed, (changes, moved)
        assert (moved < OBSERVER_SLACK / 10) if placed else (moved > 3 * OBSERVER_SLACK), moved
    argv = [
        "design",
        "--controller",
        "eso",
        "--set",
        "eso.harmonics=orders",
        "--set",
        "eso.mechanical_orders=[60,120]",
        "--set",
        "eso.external_orders=[1,2]",
        "--out",
        str(tmp_path),
    ]
    assert cli(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "eso.harmonics = 'orders' crowds the observer's resonant terms" in err[0], err
    assert cli(["export-c", "--controller", "eso", *argv[3:9], "--out", str(tmp_path / "c")]) == 2
    assert "the resonant terms crowd: observer poles moved" in capsys.readouterr().err
