"""The alternatives to MPRC on the same plant, each a C controller with a Python twin.

- ``eso``: the discrete extended state observer (core/control/include/mprc/eso.h), C against its twin
  bit for bit in double, alone and inside the servo; its estimation error has both poles at
  exp(-w_o Ts); the simulator runs it with no Python per tick; its loop's phase margin on the
  discrete loop and in the simulator.
- ``rc``: the repetitive controller, C against its twin; what it learns; the stability condition on
  the discrete loop against the simulator; its cost per speed sample.
- ``ff``: the cogging feedforward table, its calibration from a move (`mprc calibrate`) and the ripple
  it takes off.
- Each one exported by `mprc export-c` and accepted by the C init; bad input refused in one line.
"""

import ctypes as C
import dataclasses
import math
import re

import numpy as np
import pytest

import mprc
from mprc import RPM, Profile, Scenario
from mprc.sim.binding import core
from mprc.config import preset
from mprc.controllers.from_config import controller_params
from mprc.reference.eso import Eso
from mprc.reference.rc import Rc
from mprc.reference.servo import Servo
from mprc.controllers.methods import CONTROLLERS

from systools import compiler
from test_twin import CServo, drive, inputs, random_params


class CEso:
    """mprc_eso through ctypes (a buffer of sizeof(mprc_eso) from the layout table)."""

    def __init__(self, w_o, b0, ts, precision="double"):
        self.k = core(precision)
        self.buf = C.create_string_buffer(self.k.layout["mprc_eso"][None][1])
        self.status = self.k.lib.mprc_eso_init(self.buf, w_o, b0, ts)

    def step(self, y, u_prev):
        return self.k.lib.mprc_eso_step(self.buf, y, u_prev)

    def reset(self):
        self.k.lib.mprc_eso_reset(self.buf)


def test_c_eso_equals_its_twin_bit_for_bit():
    rng = np.random.default_rng(1)
    for w_o, b0, ts in ((250.0, 45.8, 1e-3), (30.0, 2.0, 5e-5), (4000.0, 100.0, 1e-3)):
        c, py = CEso(w_o, b0, ts), Eso(w_o, b0, ts)
        assert c.status == 0
        y, u = rng.normal(0, 1, 500), rng.normal(0, 2, 500)
        out_c = [c.step(a, b) for a, b in zip(y, u)]
        out_py = [py.step(a, b) for a, b in zip(y, u)]
        c.reset(), py.reset()
        out_c += [c.step(a, b) for a, b in zip(y[:50], u[:50])]
        out_py += [py.step(a, b) for a, b in zip(y[:50], u[:50])]
        assert np.array_equal(out_c, out_py)  # the same operations in the same order: the same bits
        assert np.ptp(out_c) > 0


@pytest.mark.parametrize("w_o", [50.0, 250.0, 900.0])
def test_eso_estimation_error_has_both_poles_at_exp_minus_w_o_ts(w_o):
    # a plant that is the observer's own model (Euler, Ts), with a disturbance f stepping to f0: the
    # error e[n] = z[n] - x[n] obeys e[n+1] = M e[n] with M's eigenvalues both beta, so by
    # Cayley-Hamilton e[n+2] - 2 beta e[n+1] + beta^2 e[n] = 0
    ts, b0, f0 = 1e-3, 45.0, 3.0
    beta = math.exp(-w_o * ts)
    eso = Eso(w_o, b0, ts)
    rng = np.random.default_rng(0)
    y, f, err = 0.7, 0.0, []
    u = rng.normal(0, 0.1, 80)
    eso.step(y, 0.0)
    for n in range(80):
        y = y + ts * (f + b0 * u[n])  # x[n+1] = x[n] + Ts (f + b0 u[n])
        f = f0  # the step: the observer's model holds f constant from here on
        eso.step(y, u[n])
        err.append(eso.z2 - f)
    e = np.array(err[1:])
    residual = e[2:] - 2 * beta * e[1:-1] + beta**2 * e[:-2]
    assert np.max(np.abs(residual)) < 1e-9 * f0
    assert abs(e[0]) > 0.01 * f0  # it did have an error to remove
    wrong = e[2:] - 2 * (beta + 0.01) * e[1:-1] + (beta + 0.01) ** 2 * e[:-2]
    assert np.max(np.abs(wrong)) > 1e-6  # a pole 0.01 off is caught


def test_eso_init_refuses_a_bandwidth_or_b0_that_is_not_positive():
    for w_o, b0, ts, status in (
        (0.0, 1.0, 1e-3, 3),
        (-5.0, 1.0, 1e-3, 3),
        (math.nan, 1.0, 1e-3, 3),
        (30000.0, 1.0, 1e-3, 3),
        (100.0, 0.0, 1e-3, 3),
        (100.0, 1.0, 0.0, 2),
    ):
        assert CEso(w_o, b0, ts).status == status


@pytest.mark.parametrize("seed", range(3))
def test_c_servo_with_eso_equals_its_twin_bit_for_bit(seed):
    rng = np.random.default_rng(100 + seed)
    base = random_params(rng)
    params = dataclasses.replace(
        controller_params(preset("corrected"), method="eso"),
        kp_speed_As_per_rad=base.kp_speed_As_per_rad,
        iq_max_A=base.iq_max_A,
    )
    params = dataclasses.replace(
        params, eso=dataclasses.replace(params.eso, bandwidth_rad_s=float(rng.uniform(20, 900)))
    )
    assert params.eso.on == 1 and not params.resonators
    u = inputs(rng)
    c_out, py_out = drive(CServo(params), u), drive(Servo(params), u)
    assert np.array_equal(c_out, py_out)
    # the observer acted: without it the same inputs give other commands
    off = drive(Servo(dataclasses.replace(params, eso=dataclasses.replace(params.eso, on=0))), u)
    assert np.max(np.abs(off - py_out)) > 1e-3


def _case2(method, duration=1.5, on=0.25):
    return Scenario(
        duration_s=duration,
        speed_ref=Profile.constant(1.0),
        rotor_speed=Profile.constant(10000 * RPM),
        speed_compensation_on_s=on,
        current_compensation_on_s=on if method == "mprc" else math.inf,
        method=method,
    )


def test_simulated_eso_reduces_the_60_omega_ripple_and_more_with_a_wider_bandwidth():
    cfg = preset("corrected").replace({"eso.controller_bandwidth_rad_s": 0.0})  # beside the paper's PI
    pi = mprc.simulate(cfg, _case2("mprc", on=math.inf)).harmonics("omega_rad_s", [60.0])[0].amplitude
    amp = {}
    for w_o in (100.0, 400.0):
        r = mprc.simulate(cfg.replace({"eso.bandwidth_rad_s": w_o}), _case2("eso"))
        assert r.verdict == "settled"
        amp[w_o] = r.harmonics("omega_rad_s", [60.0])[0].amplitude
    assert amp[400.0] < amp[100.0] < pi
    assert 20 * math.log10(amp[400.0] / pi) < -10


def test_an_unknown_method_is_refused_naming_the_allowed():
    with pytest.raises(
        mprc.errors.InputError,
        match=r"method = .ilc. is invalid: expected one of " + re.escape(", ".join(CONTROLLERS)),
    ):
        Scenario(method="ilc")


# --- rc: angle-domain plug-in repetitive control (core/control/include/mprc/rc.h) ---------------------------


class CRc:
    """mprc_rc and its table through ctypes."""

    def __init__(self, n_bins, gain, q, lead, precision="double"):
        self.k = core(precision)
        self.buf = C.create_string_buffer(self.k.layout["mprc_rc"][None][1])
        self.table = (self.k.real * n_bins)()
        self.status = self.k.lib.mprc_rc_init(self.buf, n_bins, gain, q, lead)
        if self.status == 0:
            self.k.lib.mprc_rc_reset(self.buf, self.table)

    def step(self, phi, e, learn=True):
        return self.k.lib.mprc_rc_step(self.buf, self.table, phi, e, learn)


def _angles(rng, n):
    """Angles of one disturbance period in [0, 2 pi): a speed that varies, reverses and stops."""
    speed = 0.3 * np.sin(np.linspace(0, 5 * np.pi, n)) + rng.normal(0, 0.05, n)
    speed[n // 3 : n // 3 + 20] = 0.0
    return np.mod(np.cumsum(speed), 2 * np.pi)


def test_c_rc_equals_its_twin_bit_for_bit():
    rng = np.random.default_rng(7)
    for n_bins, gain, q, lead in ((64, 0.3, 0.999, 1.0), (4, 1.9, 0.5, -3.5), (512, 0.05, 1.0, 12.25)):
        c, py = CRc(n_bins, gain, q, lead), Rc(n_bins, gain, q, lead)
        assert c.status == 0
        phi, e = _angles(rng, 3000), rng.normal(0, 1, 3000)
        learn = rng.random(3000) > 0.1
        out_c = [c.step(a, b, bool(w)) for a, b, w in zip(phi, e, learn)]
        out_py = [py.step(float(a), float(b), bool(w)) for a, b, w in zip(phi, e, learn)]
        assert np.array_equal(out_c, out_py) and np.array_equal(list(c.table), py.table)
        assert np.ptp(out_c) > 0


def test_rc_learns_a_periodic_error_at_any_speed_to_k_r_over_one_minus_q():
    # open loop, e = sin(phi) held: per period T <- q T + k_r sin (to first order), so the table tends
    # to k_r sin / (1 - q) whatever the speed (the weights s make the update per period, not per sample)
    gain, q = 0.01, 0.9
    for step_rad in (0.01, 0.05):
        rc = Rc(32, gain, q, 0.0)
        phi = 0.0
        for _ in range(int(400 * 2 * np.pi / step_rad)):
            rc.step(phi, math.sin(phi), True)
            phi = (phi + step_rad) % (2 * np.pi)
        bins = np.arange(32) * 2 * np.pi / 32
        np.testing.assert_allclose(rc.table, gain / (1 - q) * np.sin(bins), atol=0.02 * gain / (1 - q))


def test_rc_init_refuses_bins_gain_q_and_lead_out_of_range():
    for args, status in (
        ((48, 0.3, 0.99, 1.0), 6),
        ((2, 0.3, 0.99, 1.0), 6),
        ((1024, 0.3, 0.99, 1.0), 6),
        ((64, -0.1, 0.99, 1.0), 3),
        ((64, 2.5, 0.99, 1.0), 3),
        ((64, 0.3, 0.0, 1.0), 3),
        ((64, 0.3, 1.01, 1.0), 3),
        ((64, 0.3, 0.99, 65.0), 6),
        ((64, 0.3, 0.99, math.nan), 6),
    ):
        assert CRc(*args).status == status, args


class CServoAngle(CServo):
    def set_rotor_speed(self, w):  # the drive's angle too: the twin and C get the same one
        super().set_rotor_speed(w)
        self.k.lib.mprc_servo_set_angle(self.buf, self.theta)


class ServoAngle(Servo):
    def set_rotor_speed(self, w):
        super().set_rotor_speed(w)
        self.set_angle(self.theta)


def _drive_with_angle(servo, u):
    servo.theta = 0.0
    out = []
    servo.preload(0.1, -0.2, 1.0)
    for k in range(len(u)):
        r = u[k]
        servo.theta = float(servo.theta + 1e-3 * r[2])
        servo.enable(k >= 20, k >= 40)
        servo.set_rotor_speed(r[0])
        iq_ref = servo.speed_step(r[1], r[2])
        out.append(iq_ref)
        out.extend(servo.current_step(iq_ref, r[3] * 0.1, r[4]))
    return np.array(out)


@pytest.mark.parametrize("which", ["mechanical", "external", "both"])
def test_c_servo_with_rc_equals_its_twin_bit_for_bit(which):
    cfg = preset("corrected").replace({"rc.angle": which, "rc.gain": 0.8, "rc.lead_samples": 2.5})
    params = controller_params(cfg, method="rc")
    assert len(params.rc) == (2 if which == "both" else 1) and not params.resonators
    u = inputs(np.random.default_rng(5), 600)
    c_out, py_out = _drive_with_angle(CServoAngle(params), u), _drive_with_angle(ServoAngle(params), u)
    assert np.array_equal(c_out, py_out)
    off = _drive_with_angle(ServoAngle(dataclasses.replace(params, rc=())), u)
    assert np.max(np.abs(off - py_out)) > 1e-3  # the tables acted


def test_simulated_rc_takes_30_db_off_the_60_omega_ripple_of_case_2_and_holds_through_a_speed_change():
    cfg = preset("corrected")
    pi = (
        mprc.simulate(cfg, _case2("mprc", duration=4.0, on=math.inf))
        .harmonics("omega_rad_s", [60.0])[0]
        .amplitude
    )
    r = mprc.simulate(cfg, _case2("rc", duration=4.0))  # both tables (the default) learn in about 1.5 s
    assert r.verdict == "settled"
    assert 20 * math.log10(r.harmonics("omega_rad_s", [60.0])[0].amplitude / pi) < -30
    # a table in angle: learnt at 1 rad/s, still right after a step to 1.5 rad/s (the ripple per
    # 60 theta stays far below PI's)
    sc = Scenario(
        duration_s=4.0,
        speed_ref=Profile.steps([(0.0, 1.0), (3.0, 1.5)]),
        speed_compensation_on_s=0.25,
        method="rc",
        steady_from_s=3.3,
    )
    orders = {o["order"]: o["amplitude_rad_s"] for o in mprc.simulate(cfg, sc).orders()}
    pi_sc = dataclasses.replace(sc, speed_compensation_on_s=math.inf)
    pi_orders = {o["order"]: o["amplitude_rad_s"] for o in mprc.simulate(cfg, pi_sc).orders()}
    assert (
        orders["6p theta"] < 0.05 * pi_orders["6p theta"]
    )  # 6p = Nco = 60 here; -30 dB measured 0.3 s after


def test_rc_table_update_meets_the_goal_of_40_instructions_per_speed_sample(capsys):
    # the goal: "at most 40 instructions per speed-loop sample for the table update" (callgrind,
    # benchmarks/alternatives_cost.py: 37.0 in double and in float, gcc 12 -O2 x86-64; 46.1 before the
    # update took the bins moved from the servo's angle increment)
    import sys
    from pathlib import Path

    from systools import need

    need("valgrind", "valgrind")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        import alternatives_cost
    finally:
        sys.path.pop(0)
    assert alternatives_cost.main(["--parts", "rc_update", "--n1", "10000", "--n2", "50000"]) == 0
    out = capsys.readouterr().out
    per = dict(re.findall(r"^rc_update\s+(double|float)\s+\S+ ([\d.]+) instructions", out, re.M))
    assert set(per) == {"double", "float"} and all(float(v) <= 40.0 for v in per.values()), out


def test_a_float_servo_gets_the_gimbal_angle_reduced_in_double_at_thousands_of_rad(calibration, monkeypatch):
    # sim.c reduces the measured angle mod 2 pi in double before handing it to the servo: at 3000 rad a
    # float cast alone loses up to 1.2e-4 rad, which made this float run differ from double by 9.8e-4
    # rad/s (measured before the change; 2.3 dB lost at 60 omega in a 2 s run); reduced first, 1.3e-6
    import mprc.sim.kernel as kernel

    start = kernel.start_state

    def far(cfg, sc):
        n, ss, x0 = start(cfg, sc)
        return n, ss, type(x0)(x0.i_d_A, x0.i_q_A, x0.omega_rad_s, 3000.0, x0.rotor_angle_rad)

    monkeypatch.setattr(kernel, "start_state", far)
    cfg = calibration.config(preset("corrected"))
    runs = {p: mprc.simulate(cfg, _case2("ff", duration=1.0), precision=p) for p in ("double", "float")}
    assert (
        np.max(np.abs(runs["float"]["omega_rad_s"] - runs["double"]["omega_rad_s"])) < 1e-5
    )  # 7.8x measured
    assert runs["float"]["theta_rad"][0] > 2999.0  # the far angle is what ran


def test_a_bin_count_not_a_power_of_two_is_bad_input():
    with pytest.raises(mprc.config.ConfigError, match=r"rc.bins = 48 is invalid: expected a power of two"):
        preset("corrected").replace({"rc.bins": 48})


# --- the analysis of both on the discrete loop (mprc.analysis.alternatives) -------------------------


def _largest_stable_gain(stable, lo, hi, steps):
    """Bisection of rc.gain on a verdict: ``stable(lo)`` holds, ``stable(hi)`` not; returns (lo, hi)."""
    assert stable(lo) and not stable(hi)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo, hi


def test_the_rc_condition_on_the_discrete_loop_predicts_the_simulator():
    from mprc.analysis.alternatives import rc_check

    cfg = preset("corrected")
    bad = cfg.replace({"rc.rotor_lead_samples": 0.0})  # no lead for the rotor table: the pair diverges
    assert rc_check(cfg, 1.0, 10000 * RPM).stable
    assert not rc_check(bad, 1.0, 10000 * RPM).stable and rc_check(bad, 1.0, 10000 * RPM).worst[1] > 1.2
    assert mprc.simulate(cfg, _case2("rc", duration=3.0)).verdict == "settled"
    assert mprc.simulate(bad, _case2("rc", duration=3.0)).verdict != "settled"
    # the per-harmonic small-gain test passed rc.gain = 0.8 (0.94), where the simulator finds a limit cycle
    assert not rc_check(cfg.replace({"rc.gain": 0.8}), 1.0, 10000 * RPM).stable


@pytest.mark.parametrize("rpm", [6000, 10000])
def test_the_rc_condition_is_conservative_and_close_to_the_simulators_largest_stable_gain(rpm):
    # Both tables (the default), case 2 at omega 1 rad/s: the largest rc.gain that the condition calls
    # stable, and the simulator's (bisection on the verdict of 12 s runs, the steady window the second
    # half). Measured: condition 0.6010 / 0.5678, simulator 0.6023-0.6031 / 0.6383-0.6391 at 6000 /
    # 10000 rpm, a ratio of 0.997 / 0.889. The test: never stable by the condition where the
    # simulator diverges, and at least 0.85 of the simulator's limit (a margin of 0.04 below 0.889):
    # the simulator settles at the condition's limit and not at 1 / 0.85 of it (the bisection between
    # them that the measurement ran cannot move its bracket outside those two)
    from mprc.analysis.alternatives import rc_check

    cfg = preset("corrected")

    def sim_settles(gain):
        sc = Scenario(
            duration_s=12.0,
            speed_ref=Profile.constant(1.0),
            rotor_speed=Profile.constant(rpm * RPM),
            speed_compensation_on_s=0.25,
            current_compensation_on_s=math.inf,
            method="rc",
        )
        return mprc.simulate(cfg.replace({"rc.gain": gain}), sc).verdict == "settled"

    check_lo, _ = _largest_stable_gain(
        lambda g: rc_check(cfg.replace({"rc.gain": g}), 1.0, rpm * RPM).stable, 0.3, 0.8, 12
    )
    assert sim_settles(check_lo) and not sim_settles(check_lo / 0.85)


def test_eso_loop_keeps_the_pi_margin_as_its_bandwidth_goes_to_zero_and_loses_it_as_it_widens():
    import control as ct

    from mprc.analysis.discrete import DiscreteLoop
    from mprc.analysis.alternatives import eso_loop

    cfg = preset("corrected").replace({"eso.controller_bandwidth_rad_s": 0.0})  # beside the paper's PI
    pi_pm = ct.margin(DiscreteLoop(cfg, 1.0).speed_open_loop_ss())[1]
    loops = [eso_loop(cfg, 1.0, w) for w in (120.0, 250.0, 400.0)]
    assert all(e.stable for e in loops)
    assert abs(loops[0].phase_margin_deg - pi_pm) < 1.0
    assert loops[0].phase_margin_deg > loops[1].phase_margin_deg > loops[2].phase_margin_deg


def loop_gain_by_simulating_a_sine(cfg, f_hz, rotor_rad_s=0.0, duration_s=1.0, skip=0.5):
    """The ESO loop's gain L at f_hz from the simulator: a 0.01 rad/s sine on the speed reference
    (``duration_s``, the rotor at ``rotor_rad_s`` for an external term), its closed loop H = omega_m /
    omega_ref fitted at the speed instants after the first ``skip`` of the run, and L = -K_y P with
    P = H / (K_r + H K_y) (the controller's K_r, K_y are its own arithmetic; the plant is what the
    simulator is)."""
    from mprc.analysis.alternatives import eso_loop_parts

    sc = Scenario(
        duration_s=duration_s,
        speed_ref=Profile.sinusoid(0.01, f_hz, 1.0),
        rotor_speed=Profile.constant(rotor_rad_s),
        speed_compensation_on_s=0.0,
        current_compensation_on_s=math.inf,
        method="eso",
    )
    r = mprc.simulate(cfg, sc)
    idx = np.arange(int(len(r.t_s) * skip), len(r.t_s), round(cfg.T_speed_s / cfg.T_current_s))
    tt = r.t_s[idx]
    x = np.column_stack([np.sin(2 * np.pi * f_hz * tt), np.cos(2 * np.pi * f_hz * tt), np.ones_like(tt)])
    cy, cr = (np.linalg.lstsq(x, r[ch][idx], rcond=None)[0] for ch in ("omega_meas_rad_s", "omega_ref_rad_s"))
    h = (cy[0] + 1j * cy[1]) / (cr[0] + 1j * cr[1])
    _, k_r, k_y = eso_loop_parts(cfg, 1.0, np.array([2 * np.pi * f_hz]), rotor_speed_rad_s=rotor_rad_s)
    return complex(-k_y[0] * h / (k_r[0] + h * k_y[0]))


def test_the_default_eso_loop_has_30_degrees_of_phase_margin_on_the_discrete_loop_and_in_the_simulator():
    # ADRC's bandwidth parameterization: w_c = 500 rad/s (the P gain w_c / b0 in place of the PI),
    # w_o = 5 w_c. Measured: the discrete loop's margin 33.11 deg at 1143 rad/s; the simulator's loop
    # gain (sines at 180 and 185 Hz, interpolated to |L| = 1) 33.07 deg at 1145 rad/s. Tolerances:
    # the goal (30 deg) for both, 0.3 deg between them (0.04 measured) and 1 % on |L|.
    from mprc.analysis.alternatives import eso_loop, eso_loop_parts

    cfg = preset("corrected")
    e = eso_loop(cfg, 1.0)
    assert e.stable and e.controller_bandwidth_rad_s == 500.0 and e.bandwidth_rad_s == 2500.0
    assert e.phase_margin_deg >= 30.0
    clean = cfg.replace({"cogging": [], "flux": [], "load": [], "rotor.JrAr_kgm2": 0.0})
    f = np.array([180.0, 185.0])
    l_sim = np.array([loop_gain_by_simulating_a_sine(clean, x) for x in f])
    p, _, k_y = eso_loop_parts(clean, 1.0, 2 * np.pi * f)
    np.testing.assert_allclose(np.abs(l_sim), np.abs(-k_y * p), rtol=0.01)
    assert abs(l_sim[0]) > 1.0 > abs(l_sim[1])  # the crossover between them
    frac = (1.0 - abs(l_sim[0])) / (abs(l_sim[1]) - abs(l_sim[0]))
    phase = np.degrees(np.unwrap(np.angle(l_sim)))
    pm_sim = 180.0 + phase[0] + frac * (phase[1] - phase[0])
    assert pm_sim >= 30.0 and abs(pm_sim - e.phase_margin_deg) < 0.3


def run_against_export(folder, main_c: str) -> list[str]:
    """Compile ``main_c`` (a C main including the export's mprc_design.h in ``folder``) with the
    controller's sources under strict warnings, run it, and return its printed words."""
    import subprocess
    from pathlib import Path

    from mprc.deploy.c_sources import control_sources

    core = Path(__file__).resolve().parents[1] / "core"
    (folder / "check.c").write_text(main_c)
    exe = folder / "check"
    subprocess.run(
        [
            compiler("cc"),
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-I",
            str(core / "control" / "include"),
            "-I",
            str(folder),
            str(folder / "check.c"),
            *map(str, control_sources(core)),
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
    )
    return subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()


@pytest.mark.parametrize("method", ["eso", "rc"])
def test_export_c_writes_the_alternative_and_the_c_init_accepts_it(tmp_path, method):
    from mprc.cli import main as cli

    assert cli(["export-c", "--preset", "corrected", "--controller", method, "--out", str(tmp_path)]) == 0
    header = (tmp_path / "mprc_design.h").read_text()
    assert (
        "Repetitive controllers at omega 1 rad/s" if method == "rc" else "ESO loop at omega 1 rad/s"
    ) in header
    out = run_against_export(
        tmp_path,
        '#include <stdio.h>\n#include "mprc_design.h"\nstatic mprc_servo s;\n'
        "int main(void) { int st = mprc_servo_init(&s, &mprc_design_params);\n"
        '  printf("%d %d %d %d %g\\n", st, mprc_design_params.eso.on, mprc_design_params.n_rc,\n'
        "         mprc_design_params.n_resonators, (double)mprc_design_params.eso.bandwidth_rad_s); return st; }\n",
    )
    p = controller_params(preset("corrected"), method=method)
    assert out[:4] == ["0", str(p.eso.on), str(len(p.rc)), "0"] and float(out[4]) == p.eso.bandwidth_rad_s


@pytest.mark.parametrize("method", ["ff", "ff+pi", "ff+mprc"])
def test_export_c_writes_the_feedforward_table_as_const_data_that_the_c_init_accepts(
    calibration, tmp_path, method
):
    from mprc.cli import main as cli
    from mprc.config import save_config

    cfg = calibration.config(preset("corrected"))
    save_config(cfg, tmp_path / "ff.toml")
    assert (
        cli(
            [
                "export-c",
                "--config",
                str(tmp_path / "ff.toml"),
                "--controller",
                method,
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    header = (tmp_path / "mprc_design.h").read_text()
    assert "mprc_servo_set_angle(&servo, theta_m_rad)" in header and "static const" in header
    out = run_against_export(
        tmp_path,
        '#include <stdio.h>\n#include "mprc_design.h"\nstatic mprc_servo s;\n'
        "int main(void) { int i, st = mprc_servo_init(&s, &mprc_design_params);\n"
        '  printf("%d %d %d %d", st, mprc_design_params.ff.n_bins, mprc_design_params.ff.order,\n'
        "         mprc_design_params.n_resonators);\n"
        '  for (i = 0; i < mprc_design_params.ff.n_bins; ++i) printf(" %.17g", (double)mprc_design_params.ff.table_A[i]);\n'
        "  return st; }\n",
    )
    p = controller_params(cfg, method="ff+mprc" if method == "ff+mprc" else "ff")
    assert out[:4] == ["0", str(len(p.ff.table_A)), str(p.ff.order), str(len(p.resonators))]
    assert [float(v) for v in out[4:]] == list(p.ff.table_A)  # every entry to the bit
    assert (len(p.resonators) > 0) == (method == "ff+mprc")


def test_design_reports_the_rc_condition_and_the_eso_loop_over_the_envelope(tmp_path, capsys):
    import json

    from mprc.cli import main as cli

    assert cli(["design", "--controller", "rc", "--out", str(tmp_path / "rc")]) == 0
    s = json.loads((tmp_path / "rc" / "summary.json").read_text())
    assert s["stable"] and len(s["points"]) == 25 and max(p["worst_factor"] for p in s["points"]) < 1
    assert cli(["design", "--controller", "eso", "--out", str(tmp_path / "eso")]) == 0
    s = json.loads((tmp_path / "eso" / "summary.json").read_text())
    assert all(p["spectral_radius"] < 1 for p in s["points"])
    capsys.readouterr()
    assert cli(["design", "--controller", "rc", "--set", "rc.gain=1.5", "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1
        and "rc.q = 0.999 with rc.gain = 1.5 makes the" in err[0]
        and "expected below 1" in err[0]
    )


# --- ff: the calibrated anticogging feedforward (mprc_ff_def, mprc.analysis.feedforward_calibration) -----------------------


@pytest.fixture(scope="module")
def calibration():
    from mprc.analysis.feedforward_calibration import calibrate

    return calibrate(preset("corrected"))  # 2 turns each way at 0.5 rad/s, 256 entries, 4 pairs


def test_the_calibration_finds_the_plants_cogging_within_5_percent(calibration):
    cfg = preset("corrected")
    assert calibration.order == cfg.n_cogging == 60 and len(calibration.table_A) == 256
    assert calibration.periods >= 119  # two turns of 60 periods each way
    plant = cfg["cogging"][0]["T_Nm"]
    assert abs(calibration.torque_Nm[0] / plant - 1) < 0.05
    # the table is the fitted series at the bins: its first harmonic is the fit's
    table = np.array(calibration.table_A)
    phi = 2 * np.pi * np.arange(256) / 256
    assert np.hypot(2 * np.mean(table * np.sin(phi)), 2 * np.mean(table * np.cos(phi))) == pytest.approx(
        calibration.harmonics[0][1], rel=1e-9
    )


@pytest.mark.parametrize("method", ["ff", "ff+mprc"])
def test_c_servo_with_ff_equals_its_twin_bit_for_bit(calibration, method):
    params = controller_params(calibration.config(preset("corrected")), method=method)
    assert len(params.ff.table_A) == 256 and bool(params.resonators) == (method == "ff+mprc")
    u = inputs(np.random.default_rng(9), 400)
    c_out, py_out = _drive_with_angle(CServoAngle(params), u), _drive_with_angle(ServoAngle(params), u)
    assert np.array_equal(c_out, py_out)
    off = _drive_with_angle(
        ServoAngle(dataclasses.replace(params, ff=dataclasses.replace(params.ff, table_A=()))), u
    )
    assert np.max(np.abs(off - py_out)) > 1e-2


def test_ff_takes_20_db_off_60_omega_and_nothing_off_the_unbalance(calibration):
    cfg = calibration.config(preset("corrected"))
    freqs = [60.0, 10000 * RPM]
    pi = mprc.simulate(cfg, _case2("mprc", duration=2.0, on=math.inf)).harmonics("omega_rad_s", freqs)
    ff = mprc.simulate(cfg, _case2("ff", duration=2.0)).harmonics("omega_rad_s", freqs)
    assert 20 * math.log10(ff[0].amplitude / pi[0].amplitude) < -20
    assert abs(20 * math.log10(ff[1].amplitude / pi[1].amplitude)) < 1  # not a function of the gimbal angle


def test_the_direct_table_fit_finds_the_cogging_and_takes_20_db_off_60_omega(calibration):
    # K = 0: the N entries themselves, least squares of the servo's linear read (mprc calibrate --pairs 0).
    # Measured: 1.132 N m against the plant's 1.13 (+0.2 %, as the harmonic fit), -28.2 dB at 60 omega
    from mprc.analysis.feedforward_calibration import calibrate

    cfg = preset("corrected")
    direct = calibrate(cfg, bins=64, pairs=0)
    assert len(direct.table_A) == 64 and abs(np.mean(direct.table_A)) < 1e-12  # the mean is the PI's
    assert abs(direct.torque_Nm[0] / cfg["cogging"][0]["T_Nm"] - 1) < 0.05
    # the same table as the harmonic fit's to 2 % of its peak (the harmonic fit read at 64 bins)
    harmonic = np.array(calibration.table_A)[::4]
    assert np.max(np.abs(np.array(direct.table_A) - harmonic)) < 0.02 * np.max(np.abs(harmonic))
    freqs = [60.0]
    pi = mprc.simulate(cfg, _case2("mprc", duration=2.0, on=math.inf)).harmonics("omega_rad_s", freqs)
    ff = mprc.simulate(direct.config(cfg), _case2("ff", duration=2.0)).harmonics("omega_rad_s", freqs)
    assert 20 * math.log10(ff[0].amplitude / pi[0].amplitude) < -20


#: three cogging rows, with phases, on the paper's motor (its 6th and 12th flux harmonics at 60 and 120 theta)
THREE_ROWS = [
    {"n": 1, "T_Nm": 1.13},
    {"n": 2, "T_Nm": 0.3, "phase_rad": 1.0},
    {"n": 3, "T_Nm": 0.2, "phase_rad": -2.0},
]


@pytest.fixture(scope="module")
def three_row_move():
    from mprc.analysis.feedforward_calibration import simulated_move

    cfg = preset("paper").replace({"cogging": THREE_ROWS})
    return cfg, simulated_move(cfg)


@pytest.mark.parametrize("pairs, bins", [(4, 256), (0, 64)])
def test_the_cogging_rows_are_identified_apart_from_the_flux_torque(three_row_move, pairs, bins):
    """The flux harmonics' torque i_q F(theta) (F = 1.5 p (k psi_q + psi_d) cos(k p theta), 60 and 120
    theta here) scales with the current: fitted with the cogging as K_T i_q, rows 1-3 came out +3.6 %,
    -3.0 % and +16.6 %; fitted as i_q (K_T + F), +0.2 %, +0.8 % and +2.1 % (with the flux off: +0.2 %,
    +0.8 %, +1.8 %). The table stays the current the move needed."""
    from mprc.analysis.feedforward_calibration import fit_table, flux_torque_per_A

    cfg, (theta, iq, sign) = three_row_move
    flux = flux_torque_per_A(cfg)
    p = cfg["motor.pole_pairs"]
    assert flux == tuple(
        (row["order"] * p, 1.5 * p * (row["order"] * row["psi_q_Wb"] + row["psi_d_Wb"]))
        for row in cfg["flux"]
    ) and [m for m, _ in flux] == [60, 120]
    cal = fit_table(theta, iq, sign, 60, bins, pairs, cfg["motor.K_T_Nm_per_A"], flux)
    for row, torque in zip(THREE_ROWS, cal.torque_Nm):
        assert abs(torque / row["T_Nm"] - 1) < 0.05, (row, cal.torque_Nm)
    assert cal.torque_Nm[3] < 1e-3  # no fourth row
    assert (
        cal.load_dependent == flux and 0.015 < cal.load_current_A < 0.025
    )  # the friction's 0.0205 N m / K_T
    joint = fit_table(theta, iq, sign, 60, bins, pairs, cfg["motor.K_T_Nm_per_A"])
    assert cal.table_A == joint.table_A and cal.harmonics == joint.harmonics


def test_calibrate_prints_the_cogging_and_the_load_dependent_part_apart(tmp_path, capsys):
    from mprc.cli import main

    rows = ",".join(f"cogging[{i}].T_Nm={r['T_Nm']}" for i, r in enumerate(THREE_ROWS, 1))
    args = ["calibrate", "--preset", "paper", "--set", "cogging[2].n=2", "--set", "cogging[3].n=3"]
    args += [a for r in rows.split(",") for a in ("--set", r)]
    assert main(args + ["--save", str(tmp_path / "ff.toml")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert re.fullmatch(
        r"harmonic 3 x 60 theta: \S+ A in the table, cogging 0\.20\d+ N m \(the plant's cogging "
        r"row n = 3: 0\.2 N m\)",
        lines[2],
    ), lines
    assert lines[4].startswith(
        "load-dependent, not in the cogging above: i_q times the flux harmonics' 0.07665 N m "
        "per A at 60 theta"
    ), lines
    assert main(args + ["--set", "disturbance.flux=false", "--save", str(tmp_path / "off.toml")]) == 0
    assert "load-dependent: none (disturbance.flux off or no [[flux]] rows)" in capsys.readouterr().out


@pytest.mark.parametrize(
    "options, message",
    [
        (["--bins", "100"], "--bins = 100 is invalid: expected a power of two in [4, 256]"),
        (
            ["--bins", "8", "--pairs", "4"],
            "--pairs = 4 is invalid: expected 0 (the 8 entries fitted directly) or an "
            "integer in [1, 3] (below N / 2)",
        ),
        (
            ["--order", "-5"],
            "--order = -5 is invalid: expected an integer in [0, 10000] (0: the cogging order Nco)",
        ),
        (["--order", "100000"], "--order = 100000 is invalid: expected an integer in [0, 10000]"),
    ],
)
def test_calibrate_refuses_bad_sizes_before_the_move(tmp_path, capsys, monkeypatch, options, message):
    from mprc.analysis import feedforward_calibration
    from mprc.cli import main

    def no_move(*args, **kwargs):
        raise AssertionError("the calibration move ran")

    monkeypatch.setattr(feedforward_calibration, "simulated_move", no_move)
    assert main(["calibrate", *options, "--save", str(tmp_path / "ff.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "ff.toml").exists()


@pytest.mark.parametrize(
    "columns, message",
    [
        (
            {"theta_rad": np.array(["a", "b"]), "i_q_ref_A": np.zeros(2), "omega_ref_rad_s": np.ones(2)},
            "column 'theta_rad' holds <U1 values: expected numbers",
        ),
        (
            {"theta_rad": np.zeros(4), "i_q_ref_A": np.zeros(2), "omega_ref_rad_s": np.ones(4)},
            "columns have different lengths (theta_rad 4, i_q_ref_A 2, omega_ref_rad_s 4): expected one number per row",
        ),
        (
            {"theta_rad": np.zeros((2, 2)), "i_q_ref_A": np.zeros(2), "omega_ref_rad_s": np.ones(2)},
            "column 'theta_rad' has the shape (2, 2): expected one number per row",
        ),
    ],
)
def test_calibrate_refuses_a_log_whose_columns_are_not_numbers_of_one_length(
    tmp_path, capsys, columns, message
):
    from mprc.cli import main

    np.savez(tmp_path / "move.npz", **columns)
    assert main(["calibrate", "--log", str(tmp_path / "move.npz"), "--save", str(tmp_path / "ff.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "ff.toml").exists()


def test_the_direct_fit_reports_only_orders_below_half_the_bins():
    """With N bins the table's Fourier series holds the orders below N / 2 only (above: their aliases;
    review finding: N = 4 reported order 3 as large as order 1): a first harmonic alone, N = 4, 8, 16."""
    from mprc.analysis.feedforward_calibration import fit_table

    theta = np.linspace(0.0, 2 * np.pi / 60 * 3, 6000)  # three periods of 60 theta each way
    phi = 60 * theta
    iq, sign = (
        np.concatenate([0.5 * np.sin(phi)] * 2),
        np.concatenate([np.ones(phi.size), -np.ones(phi.size)]),
    )
    for bins, orders in ((4, [1]), (8, [1, 2, 3]), (16, [1, 2, 3, 4])):
        cal = fit_table(np.concatenate([theta, theta]), iq, sign, 60, bins, 0, 1.0)
        assert [k for k, _, _ in cal.harmonics] == orders, (bins, cal.harmonics)
        rest = [a for k, a, _ in cal.harmonics if k > 1]
        assert cal.harmonics[0][1] > 0.45 and all(a < 1e-3 for a in rest), (bins, cal.harmonics)


def test_ff_plus_pi_names_ff_in_the_scenario_the_cli_and_the_comparison():
    from mprc.studies.comparison.compare import check_methods
    from mprc.cli import build_parser

    assert Scenario(method="ff+pi").method == "ff"
    parser = build_parser()
    assert parser.parse_args(["simulate", "--controller", "ff+pi"]).controller == "ff"
    assert parser.parse_args(["export-c", "--controller", "ff+pi", "--out", "x"]).controller == "ff"
    assert check_methods(["ff+pi", "rc"]) == ["pi", "ff", "rc"]
    with pytest.raises(mprc.errors.InputError, match=r"method = 'ff\+foo' is invalid: expected one of"):
        Scenario(method="ff+foo")


def test_calibration_bad_input(tmp_path):
    from mprc.analysis.feedforward_calibration import calibrate, fit_table
    from mprc.config import ConfigError

    theta = np.linspace(0, 0.05, 50)  # less than one period of 60 theta (0.105 rad)
    with pytest.raises(
        mprc.errors.InputError, match=r"covers 0.477 periods of 60 theta: expected at least one"
    ):
        fit_table(np.r_[theta, theta], np.zeros(100), np.r_[np.ones(50), -np.ones(50)], 60, 256, 4, 1.1)
    with pytest.raises(
        mprc.errors.InputError, match=r"--bins = 100 is invalid: expected a power of two in \[4, 256\]"
    ):
        fit_table(theta, theta, theta, 60, 100, 4, 1.1)
    with pytest.raises(
        mprc.errors.InputError,
        match=r"--pairs = -1 is invalid: expected 0 \(the 64 entries fitted "
        r"directly\) or an integer in \[1, 31\]",
    ):
        fit_table(theta, theta, theta, 60, 64, -1, 1.1)
    log = tmp_path / "log.csv"
    log.write_text("t_s,i_q_ref_A,omega_ref_rad_s\n0,0,1\n1,0,1\n")
    with pytest.raises(
        mprc.errors.InputError,
        match=r"has no channel 'theta_rad'; available channels: i_q_ref_A, omega_ref_rad_s",
    ):
        calibrate(preset("corrected"), log=log)
    with pytest.raises(
        ConfigError, match=r"ff.table_A has 48 entries: expected a power of two in \[4, 256\]"
    ):
        preset("corrected").replace({"ff.table_A": [0.0] * 48})
    with pytest.raises(
        ConfigError, match=r"ff.table_A = \[\] is invalid: expected the table of a calibration"
    ):
        controller_params(preset("corrected"), method="ff")


def test_phase_margin_is_the_angle_to_minus_one_whatever_the_sign_of_the_phase():
    """A crossover of |L| = 1 at arg L = +170 deg is 10 deg from -1 (the margin), as one at -170 deg;
    180 + arg L would call the first 350 deg."""
    import numpy as np

    from mprc.analysis.alternatives import _margins

    w = np.array([1.0, 2.0, 3.0])
    for phase_deg, margin in ((170.0, 10.0), (-170.0, 10.0), (-120.0, 60.0), (45.0, 135.0)):
        loop = np.array([2.0, 0.5, 0.25]) * np.exp(1j * np.radians(phase_deg))
        pm, wcp, _ = _margins(loop, w)
        assert pm == pytest.approx(margin) and wcp == 1.0, (phase_deg, pm)
