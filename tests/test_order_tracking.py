"""Tests of mprc.analysis.order_tracking and mprc.analysis.log_comparison: ripple by order of an angle
while the speed varies, where a fit at fixed frequencies smears it; the angle from a wrapped column or a
speed column; the reversal and span checks; the order spectrum; the suppression between two logs."""

import math

import numpy as np
import pytest

from mprc import simulate
from mprc.analysis.log_comparison import suppression_dB, suppressions
from mprc.analysis.spectrum_peaks import significant_peaks
from mprc.analysis.order_tracking import (
    angle_from_speed,
    check_monotonic,
    check_span,
    configured_orders,
    order_spectrum,
    track_orders,
    unwrapped_angle,
)
from mprc.config import preset
from mprc.errors import InputError
from mprc.harmonics import fit_harmonics
from mprc.sim.scenario import Profile, Scenario

#: (order, amplitude, phase [rad]) of the synthetic ripple
RIPPLE = ((60.0, 0.3, 0.7), (120.0, 0.05, -0.3))


def varying_speed_log(seconds=4.0, rate_hz=5000.0, mean_rad_s=10.0):
    """A log whose speed swings +-20 % around its mean (0.5 Hz), with ripple at orders 60 and 120 of the
    angle and 1 % noise: (t [s], speed [rad/s], angle [rad], x)."""
    t = np.arange(0.0, seconds, 1.0 / rate_hz)
    speed = mean_rad_s * (1 + 0.2 * np.sin(2 * np.pi * 0.5 * t))
    angle = angle_from_speed(t, speed)
    x = sum(a * np.sin(k * angle + p) for k, a, p in RIPPLE)
    return t, speed, angle, x + 0.003 * np.random.default_rng(1).standard_normal(t.size)


def test_tracking_recovers_the_ripple_that_a_fixed_frequency_fit_smears():
    """+-20 % speed: by order, amplitudes within 0.1 % and phases within 0.2 deg (measured 0.0009 % and
    0.006 deg); the fixed-frequency fit at the mean speed's frequencies finds 12 % and 9 % of them."""
    t, _, angle, x = varying_speed_log()
    tracked = track_orders(t, x, angle, [k for k, _, _ in RIPPLE])
    for c, (k, a, p) in zip(tracked, RIPPLE):
        assert c.order == k
        assert c.amplitude == pytest.approx(a, rel=1e-3)
        assert math.degrees(c.phase_rad - p) == pytest.approx(0, abs=0.2)
        assert c.mean_frequency_rad_s == pytest.approx(10 * k, rel=1e-6)
    fixed = fit_harmonics(t, x, [10 * k for k, _, _ in RIPPLE])
    for h, (_, a, _) in zip(fixed, RIPPLE):
        assert h.amplitude / a < 0.8  # off by more than 20 % (measured: 0.12 and 0.09)


def test_tracking_a_simulated_run_whose_speed_reference_varies():
    """mprc.simulate, PI, omega_ref = 1 + 0.2 sin(2 pi t) rad/s: the disturbance torque T_d_Nm is the
    preset's cogging, 1.13 Nm at order Nco = 60 of theta. Tracked by order: within 1 % (measured 1e-12);
    a fit at 60 rad/s finds 0.32 Nm."""
    cfg = preset("corrected")
    r = simulate(
        cfg, Scenario(duration_s=2, speed_ref=Profile.sinusoid(0.2, 1.0, 1.0), method="pi"), progress=False
    )
    assert np.ptp(r["omega_ref_rad_s"]) == pytest.approx(0.4, rel=1e-3)
    window = (1.0, 2.0)
    (cogging,) = track_orders(r.t_s, r["T_d_Nm"], r["theta_rad"], [cfg.n_cogging], window)
    assert cogging.amplitude == pytest.approx(cfg["cogging"][0]["T_Nm"], rel=0.01)
    (fixed,) = fit_harmonics(r.t_s, r["T_d_Nm"], [cfg.n_cogging * 1.0], window)
    assert fixed.amplitude / cfg["cogging"][0]["T_Nm"] < 0.8


def test_a_wrapped_angle_column_and_a_speed_column_give_the_same_orders():
    """The angle wrapped into [0, 2 pi) (an encoder's) is unwrapped; integrating the speed column gives the
    angle too: both track as the true angle, to 1e-9."""
    t, speed, angle, x = varying_speed_log(seconds=2.0)
    truth = track_orders(t, x, angle, [60, 120])
    for track in (unwrapped_angle(np.mod(angle + 1.0, 2 * np.pi)), angle_from_speed(t, speed)):
        check_monotonic(t, track, 1e-3, "theta")  # (the wrapped column falls by 2 pi every turn)
        for a, b in zip(track_orders(t, x, track, [60, 120]), truth):
            assert a.amplitude == pytest.approx(b.amplitude, rel=1e-9)
    # (the phase refers to the angle's zero: the wrapped column's starts 1 rad on)
    assert np.allclose(unwrapped_angle(angle), angle)


def test_a_reversing_angle_is_refused_naming_where_it_turns_back():
    t = np.linspace(0.0, 2.0, 2001)
    angle = 3.0 * np.sin(np.pi * t)  # up to 3 rad at t = 0.5 s, then back
    with pytest.raises(InputError, match=r"angle theta reverses at t = 0\.5 s \(sample 500\): it goes back"):
        check_monotonic(t, angle, 1e-3, "theta")
    noisy = 10 * t + 1e-4 * np.random.default_rng(0).standard_normal(t.size)  # an encoder's noise
    check_monotonic(t, noisy, 1e-3, "theta")  # within the tolerance
    check_monotonic(t, -noisy, 1e-3, "theta")  # turning the other way
    with pytest.raises(InputError, match="does not turn"):
        check_monotonic(t, np.zeros_like(t), 1e-3, "theta")


def test_a_log_shorter_than_one_period_of_the_lowest_order_is_refused():
    angle = np.linspace(0.0, 0.5, 100)  # 0.5 rad: one period of order 12.6
    check_span(angle, [13, 60], "theta")
    with pytest.raises(
        InputError, match=r"turns 0\.5 rad .* less than one period of order 12 \(0\.5236 rad\)"
    ):
        check_span(angle, [12, 60], "theta")


def test_the_configured_orders_of_each_angle():
    cfg = preset("corrected")  # 10 pole pairs, Nco 60, rotor rows order 1
    assert configured_orders(cfg, "mechanical") == [60, 120, 180, 240]
    assert configured_orders(cfg, "electrical") == [6, 12, 18, 24]
    assert configured_orders(cfg, "external") == [1]


def test_the_order_spectrum_has_the_ripple_at_its_orders_while_the_speed_varies():
    """Resampled in the angle over whole turns (6 of the 6.4), the spectrum's largest peaks are the ripple's
    orders 60 and 120, with their amplitudes within 1 % (measured 0.14 % and 0.46 %); backwards, the same spectrum. Over
    less than a turn, whole periods of the lowest order are taken."""
    t, _, angle, x = varying_speed_log(seconds=4.0)
    orders, amps = order_spectrum(angle, x)
    assert orders[1] == pytest.approx(1 / 6 / 4, rel=1e-3)  # 6 turns, padded 4 times
    peaks = significant_peaks(orders, amps, min_position=1.0)
    for p, (k, a, _) in zip(peaks, RIPPLE):
        assert p.position == pytest.approx(k, abs=0.01) and p.amplitude == pytest.approx(a, rel=0.01)
    assert np.allclose(order_spectrum(-angle, x)[1], amps)
    short = angle < 0.5  # a twelfth of a turn: 4 whole periods of order 60 (4.77 in it)
    orders_s, _ = order_spectrum(angle[short], x[short], lowest_order=60)
    assert orders_s[1] == pytest.approx(60 / 4 / 4, rel=0.01)  # 4 periods (to a sample), padded 4 times
    with pytest.raises(InputError, match="less than one period of order 60"):
        order_spectrum(angle[angle < 0.1], x[angle < 0.1], lowest_order=60)


def test_suppression_is_after_over_before_in_dB():
    assert suppression_dB(1.0, 0.1) == pytest.approx(-20.0)
    assert math.isnan(suppression_dB(0.0, 1.0))
    (s,) = suppressions([60], [0.2], [0.02])
    assert s.as_dict("order", "rad_s") == {
        "order": 60.0,
        "amplitude_before_rad_s": 0.2,
        "amplitude_after_rad_s": 0.02,
        "suppression_dB": pytest.approx(-20.0),
    }
