"""Tests of the continuous-time loop models, the resonator stability analysis and the schedules."""

import math

import control as ct
import numpy as np
import pytest
from scipy.optimize import brentq

from mprc.analysis.continuous import (
    auto_schedule_continuous,
    current_loop,
    emergence_angle,
    largest_stable_gain,
    root_locus,
    speed_loop,
    stability_margin,
)
from mprc.config import preset
from mprc.config.schedules import Schedule, paper_schedule

PAPER = preset("paper")


def arg_deg(G, w_rad_s):
    return float(np.degrees(np.angle(ct.evalfr(G, 1j * w_rad_s))))


# --- the speed loop against docs/model.md's reference figures ---------------------------------------


@pytest.mark.parametrize(
    "w_rad_s, domain_deg, computed_deg",
    [(60, 85, 84.952), (382, 50, 50.235), (628, 2, 2.231), (910, -43, -45.441), (1047, -55, -57.959)],
)
def test_gcv0_prime_phase_matches_domain(w_rad_s, domain_deg, computed_deg):
    """docs/model.md's rounded phases within 3 degrees (its 910 and 1047 rad/s sit 2.4 and 3.0 off),
    and this model's own to 0.01 degree: a current PI Kp 30 % low moves 628 rad/s by 1.1 degrees."""
    phase = arg_deg(speed_loop(PAPER).Gcv0_prime, w_rad_s)
    assert phase == pytest.approx(domain_deg, abs=3.05)
    assert phase == pytest.approx(computed_deg, abs=0.01)


@pytest.mark.parametrize("w_rad_s, expected_deg", [(60, 85), (382, 50), (628, 2), (910, -43), (1047, -55)])
def test_domain_phases_are_those_of_a_first_order_current_loop(w_rad_s, expected_deg):
    # The full PI current loop gives -45.4 and -58.0 deg at 910 and 1047 rad/s; docs/model.md's
    # phases are those of Gi = 1/(s/w_b + 1) with the full loop's bandwidth w_b.
    G = speed_loop(PAPER, current_model="first_order").Gcv0_prime
    assert arg_deg(G, w_rad_s) == pytest.approx(expected_deg, abs=0.5)


def test_speed_loop_crossover_and_phase_margin():
    _, pm_full, _, wc_full = ct.margin(speed_loop(PAPER).open_loop)
    _, pm_first, _, wc_first = ct.margin(speed_loop(PAPER, current_model="first_order").open_loop)
    assert wc_full == pytest.approx(790, rel=0.02)
    assert wc_first == pytest.approx(790, rel=0.02)
    # docs/model.md's 44 deg is the first-order current model's; the full PI loop gives 41.3 deg.
    assert pm_first == pytest.approx(44, abs=0.5)
    assert 40.5 < pm_full < 42.0


@pytest.mark.parametrize("B_Nms_per_rad", [1e-3, 0.0])
@pytest.mark.parametrize("w_rad_s, expected", [(60, 6.2e-3), (628, 7.9e-2), (1047, 5.5e-2), (0.6, 6.1e-5)])
def test_gcv0_magnitude_matches_domain(B_Nms_per_rad, w_rad_s, expected):
    cfg = PAPER.replace({"gimbal.B_Nms_per_rad": B_Nms_per_rad})
    assert abs(ct.evalfr(speed_loop(cfg).Gcv0, 1j * w_rad_s)) == pytest.approx(expected, rel=0.05)


def test_gcv0_prime_is_kt_gi_times_minus_gcv0():
    loop = speed_loop(PAPER)
    s = 1j * np.array([1.0, 60.0, 628.0, 5000.0])
    lhs = ct.evalfr(loop.Gcv0_prime, s)
    rhs = -PAPER["motor.K_T_Nm_per_A"] * ct.evalfr(loop.Gi, s) * ct.evalfr(loop.Gcv0, s)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9)


def test_unknown_current_model_is_rejected():
    with pytest.raises(ValueError, match="current_model"):
        speed_loop(PAPER, current_model="second_order")


# --- the current loop against an independent formula ---------------------------------------


def test_current_loop_matches_numpy_formula():
    w = np.array([6.0, 60.0, 390.0, 780.0, 3000.0, 12000.0])
    s = 1j * w
    Giq = PAPER["current.K_p_V_per_A"] + PAPER["current.K_i_V_per_As"] / s
    Gp = 1 / (s / PAPER["sampling.f_current_Hz"] + 1)
    Pe = 1 / (s * PAPER["motor.L_q_H"] + PAPER["motor.R_s_ohm"])
    loop = current_loop(PAPER)
    np.testing.assert_allclose(ct.evalfr(loop.Gcq0_prime, s), Gp * Pe / (1 + Pe * Giq * Gp), rtol=1e-9)
    np.testing.assert_allclose(ct.evalfr(loop.Gcq0, s), -Pe / (1 + Pe * Giq * Gp), rtol=1e-9)
    np.testing.assert_allclose(
        np.angle(ct.evalfr(loop.Gcq0_prime, s)), np.angle(Gp * Pe / (1 + Pe * Giq * Gp)), atol=1e-9
    )


# --- the paper's schedules -----------------------------------------------------------------


def test_paper_rotor_schedule_keeps_the_emergence_condition():
    w = np.linspace(1.0, 1100.0, 11000)
    _, margin = stability_margin(speed_loop(PAPER).Gcv0_prime, w, paper_schedule("speed_ext_1").theta(w))
    assert np.all(margin > 0)


@pytest.mark.parametrize(
    "name, loop", [("current_elec_6", "current"), ("current_elec_12", "current"), ("speed_mech_60", "speed")]
)
def test_paper_gimbal_schedules_keep_the_emergence_condition(name, loop):
    G = current_loop(PAPER).Gcq0_prime if loop == "current" else speed_loop(PAPER).Gcv0_prime
    schedule = paper_schedule(name)
    w = np.linspace(1.0, 3 * schedule.frequency_rad_s[-1], 5000)
    _, margin = stability_margin(G, w, schedule.theta(w))
    assert np.all(margin > 0)


def test_rotor_schedule_switches_near_the_45_degree_crossings():
    G = speed_loop(PAPER).Gcv0_prime
    up = brentq(lambda w: arg_deg(G, w) - 45, 100, 700)  # 415.5 rad/s: arg G' is +50 deg at 382
    down = brentq(lambda w: arg_deg(G, w) + 45, 700, 1100)  # 906.1 rad/s
    _, first, second = paper_schedule("speed_ext_1").frequency_rad_s
    # the continuous model crosses +-45 degrees 33.5 rad/s above and 3.9 below the paper's
    # breakpoints 382 and 910 (the discrete loop at 375 and 878, docs/model.md)
    assert (up, down) == pytest.approx((415.5, 906.1), abs=0.1)
    assert (first, second) == (382.0, 910.0)


def test_paper_schedule_breakpoints_are_resonant_frequencies():
    assert paper_schedule("current_elec_6").frequency_rad_s == (0.0, 390.0)
    assert paper_schedule("current_elec_12").frequency_rad_s == (0.0, 780.0)
    assert paper_schedule("speed_mech_60").frequency_rad_s == pytest.approx((0.0, 378.0))
    assert paper_schedule("speed_ext_1").frequency_rad_s == (0.0, 382.0, 910.0)
    assert paper_schedule("current_elec_6", pole_pairs=4).frequency_rad_s == (0.0, 156.0)
    assert paper_schedule("speed_ext_2").frequency_rad_s == (0.0, 382.0, 910.0)  # eq. (36): in w0 already
    assert paper_schedule("speed_mech_30").frequency_rad_s == pytest.approx(
        (0.0, 189.0)
    )  # eq. (35) at 30 omega
    with pytest.raises(ValueError, match="unknown"):
        paper_schedule("speed_120")


def test_schedule_piecewise_constant_and_interpolated():
    steps = Schedule((10.0, 20.0, 30.0), (1.0, 2.0, 3.0))
    np.testing.assert_array_equal(
        steps.theta([0.0, 10.0, 19.9, 20.0, 29.0, 30.0, 99.0]), [1.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0]
    )
    assert steps.theta(25.0) == 2.0 and isinstance(steps.theta(25.0), float)
    ramp = Schedule((10.0, 20.0), (0.0, 1.0), interpolate=True)
    np.testing.assert_allclose(ramp.theta([0.0, 15.0, 25.0]), [0.0, 0.5, 1.0])


@pytest.mark.parametrize("frequency, theta", [((), ()), ((1.0, 2.0), (0.0,)), ((2.0, 1.0), (0.0, 0.0))])
def test_schedule_rejects_bad_tables(frequency, theta):
    with pytest.raises(ValueError):
        Schedule(frequency, theta)


def test_auto_schedule_cancels_the_phase():
    G = speed_loop(PAPER).Gcv0_prime
    schedule = auto_schedule_continuous(G, np.geomspace(1.0, 5000.0, 400))
    w = np.geomspace(1.0, 5000.0, 137)
    phase, margin = stability_margin(G, w, schedule.theta(w))
    np.testing.assert_allclose(phase, 0.0, atol=np.radians(0.5))
    assert np.all(margin > np.radians(89.5))


# --- the stability criterion, two ways -----------------------------------------------------


def test_margin_is_periodic_in_theta_and_wrapped():
    G = speed_loop(PAPER).Gcv0_prime
    w = np.array([60.0, 628.0, 1047.0])
    phase, margin = stability_margin(G, w, 0.3)
    phase_2pi, margin_2pi = stability_margin(G, w, 0.3 + 2 * math.pi)
    np.testing.assert_allclose(phase, phase_2pi, atol=1e-12)
    np.testing.assert_allclose(margin, margin_2pi, atol=1e-12)
    assert np.all((phase > -math.pi) & (phase <= math.pi))


def test_emergence_angle_agrees_with_the_margin():
    G = current_loop(PAPER).Gcq0_prime
    w, theta = np.meshgrid(np.geomspace(10.0, 20000.0, 40), np.linspace(-math.pi, math.pi, 37))
    angle = emergence_angle(G, w, theta)
    _, margin = stability_margin(G, w, theta)
    clear = np.abs(margin) > 1e-6
    inside = (angle > math.pi / 2) & (angle < 3 * math.pi / 2)
    np.testing.assert_array_equal(inside[clear], (margin > 0)[clear])


@pytest.mark.parametrize("loop", ["current", "speed"])
@pytest.mark.parametrize("w0_rad_s", [60.0, 382.0, 628.0, 1047.0, 3000.0])
@pytest.mark.parametrize("theta_rad", np.linspace(-math.pi, math.pi, 13)[:-1])
def test_root_locus_leaves_j_w0_as_the_emergence_angle_says(loop, w0_rad_s, theta_rad):
    G = current_loop(PAPER).Gcq0_prime if loop == "current" else speed_loop(PAPER).Gcv0_prime
    slope = -np.exp(1j * theta_rad) / 2 * ct.evalfr(G, 1j * w0_rad_s)
    eps = 1e-4 * w0_rad_s / abs(slope)  # moves the root by about 1e-4 w0
    roots = root_locus(G, w0_rad_s, theta_rad, [eps])[0]
    root = roots[np.argmin(abs(roots - 1j * w0_rad_s))]
    np.testing.assert_allclose((root - 1j * w0_rad_s) / eps, slope, rtol=1e-2)
    angle = emergence_angle(G, w0_rad_s, theta_rad)
    if abs(math.cos(angle)) > 0.05:
        assert (root.real < 0) == (math.pi / 2 < angle < 3 * math.pi / 2)


def max_real(G, w0_rad_s, theta_rad, eps):
    return root_locus(G, w0_rad_s, theta_rad, [eps])[0].real.max()


@pytest.mark.parametrize(
    "w0_rad_s, theta_rad", [(60.0, 0.0), (628.0, -math.pi / 2), (628.0, 0.0), (1047.0, math.pi / 2)]
)
def test_largest_stable_gain_is_the_stability_boundary(w0_rad_s, theta_rad):
    G = speed_loop(PAPER).Gcv0_prime
    eps = largest_stable_gain(G, w0_rad_s, theta_rad)
    assert 0 < eps < math.inf
    below, at, above = (max_real(G, w0_rad_s, theta_rad, k * eps) for k in (0.99, 1.0, 1.01))
    assert below < 0 < above
    assert abs(at) < 1e-2 * above


def test_largest_stable_gain_is_zero_when_the_emergence_condition_fails():
    G = speed_loop(PAPER).Gcv0_prime
    _, margin = stability_margin(G, 1047.0, -math.pi / 2)
    assert margin < 0
    assert largest_stable_gain(G, 1047.0, -math.pi / 2) == 0.0
