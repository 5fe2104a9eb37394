"""The discrete phase-shift resonator against eq. (12): exact poles, the phase theta, float32 at small w0 Ts."""

import ctypes as C
import math

import numpy as np
import pytest

from mprc.sim.binding import core

PHIS = [1e-4, 3e-4, 2.4e-3, 0.05, 0.3, 1.05, 2.0]  # w0 Ts [rad]: 6p omega at 0.1 rad/s, 20 kHz ... 2


def impulse_response(precision, phi, theta, n, ts=1.0):
    k = core(precision)
    r = k.Resonator()
    k.lib.mprc_resonator_tune(C.byref(r), k.lib.mprc_rotation_of(phi), theta, 1.0, ts, 1.0)
    out = np.empty(n)
    z = np.empty(n, dtype=complex)
    for i in range(n):
        out[i] = k.lib.mprc_resonator_step(C.byref(r), 1.0 if i == 0 else 0.0, False)
        z[i] = complex(r.x, r.y)
    return out, z


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("phi", PHIS)
def test_pole_is_on_the_unit_circle_at_w0(precision, phi):
    """Free response after an impulse: |z| constant (a pole on the unit circle, unbounded gain
    at w0) and the angle advancing by w0 Ts per sample (peak location error < 0.01 %)."""
    n = int(min(2e5, max(2000, 40 / phi)))  # at least 40 rad of phase to measure the frequency
    _, z = impulse_response(precision, phi, 0.3, n)
    turns = np.unwrap(np.angle(z))
    w_est = np.polyfit(np.arange(n), turns, 1)[0]
    assert abs(w_est - phi) / phi < 1e-4
    radius_drift = abs(abs(z[-1]) / abs(z[0]) - 1)
    assert radius_drift < (1e-9 if precision == "double" else 2e-3)


@pytest.mark.parametrize("theta", [-math.pi / 2, -0.7, 0.0, 1.2, math.pi / 2])
def test_impulse_response_is_eq_12_sampled(theta):
    """Impulse invariance: h[n] = Ts cos(w0 Ts n + theta), the impulse response of
    (s cos th - w0 sin th)/(s^2 + w0^2) at t = n Ts; the resonant mode has phase theta."""
    ts, w0 = 1e-3, 1047.0
    h, _ = impulse_response("double", w0 * ts, theta, 500, ts)
    n = np.arange(500)
    np.testing.assert_allclose(h, ts * np.cos(w0 * ts * n + theta), atol=1e-15)


def test_frequency_response_matches_the_impulse_invariant_transfer_function():
    """The steady response to a sinusoid off resonance equals
    Ts [cos th - cos(th - w0 Ts) z^-1] / (1 - 2 cos(w0 Ts) z^-1 + z^-2) at z = e^{j w Ts}."""
    ts, w0, theta, w = 1e-3, 628.0, -0.4, 300.0
    k = core("double")
    r = k.Resonator()
    k.lib.mprc_resonator_tune(C.byref(r), k.lib.mprc_rotation_of(w0 * ts), theta, 1.0, ts, 1.0)
    # the resonant mode never decays, so excite with a sine whose start cancels it: compare the
    # response to sin minus the response of the pure mode, by fitting both components
    n = 4000
    x = np.sin(w * ts * np.arange(n))
    y = np.array([k.lib.mprc_resonator_step(C.byref(r), xi, False) for xi in x])
    t = np.arange(n)
    basis = np.column_stack(
        [np.cos(w * ts * t), np.sin(w * ts * t), np.cos(w0 * ts * t), np.sin(w0 * ts * t)]
    )
    a, b, _, _ = np.linalg.lstsq(basis, y, rcond=None)[0]
    zi = np.exp(-1j * w * ts)
    H = ts * (math.cos(theta) - math.cos(theta - w0 * ts) * zi) / (1 - 2 * math.cos(w0 * ts) * zi + zi**2)
    # x = Im e^{j w t}: the response is Im(H e^{j w t}) = Re(H) sin + Im(H) cos
    assert b == pytest.approx(H.real, rel=1e-9) and a == pytest.approx(H.imag, rel=1e-9)


def test_discrete_transfer_function_tends_to_eq_12_as_ts_shrinks():
    """The C resonator's z-transform, summed from its impulse response at z = exp(s Ts) off the
    unit circle (s = sigma + j w, where the sum converges), tends to eq. (12) at s as Ts shrinks."""
    theta, w0, s = -0.4, 628.0, complex(400.0, 300.0)
    Hc = (s * math.cos(theta) - w0 * math.sin(theta)) / (s**2 + w0**2)
    errors = []
    for ts in (1e-4, 1e-5):
        n = int(12 / (s.real * ts))  # the terms decay as exp(-sigma t): to 6e-6 of the first
        out, _ = impulse_response("double", w0 * ts, theta, n, ts=ts)
        H = np.sum(out * np.exp(-s * ts * np.arange(n)))  # (Ts is in the resonator's gain)
        errors.append(abs(H - Hc) / abs(Hc))
    # first order in Ts (the sample at t = 0 counts whole): measured 3.6e-2 and 3.6e-3
    assert errors[1] == pytest.approx(0.1 * errors[0], rel=0.02) and errors[1] < 4e-3


def test_bumpless_phase_and_frequency_changes():
    """Retuning w0, theta and the gain changes the rotation of the stored state and the weight of
    new input, never the state itself: the first output after it is the old state turned by the
    new rotation plus the new gain on the new input."""
    k = core("double")
    r = k.Resonator()
    k.lib.mprc_resonator_tune(C.byref(r), k.lib.mprc_rotation_of(0.06), -math.pi / 2, 100.0, 1e-3, 1.0)
    for i in range(500):
        k.lib.mprc_resonator_step(C.byref(r), math.sin(0.06 * i), False)
    x, y = r.x, r.y
    phi, theta, eps, ts, e = 0.075, 0.3, 5000.0, 1e-3, 0.2
    k.lib.mprc_resonator_tune(C.byref(r), k.lib.mprc_rotation_of(phi), theta, eps, ts, 1.0)
    assert (r.x, r.y) == (x, y)  # tuning leaves the state alone
    after = k.lib.mprc_resonator_step(C.byref(r), e, False)
    expected = x * math.cos(phi) - y * math.sin(phi) + ts * eps * math.cos(theta) * e
    assert after == pytest.approx(expected, rel=1e-12)
    held = k.Resonator()
    k.lib.mprc_resonator_tune(C.byref(held), k.lib.mprc_rotation_of(0.06), -math.pi / 2, 100.0, 1e-3, 1.0)
    held.x, held.y = x, y  # the old tuning would give another output: the retune took effect
    assert abs(k.lib.mprc_resonator_step(C.byref(held), e, False) - after) > 1e-3 * abs(after)


def test_anti_windup_hold_stops_the_state_growing():
    k = core("double")
    r = k.Resonator()
    k.lib.mprc_resonator_tune(C.byref(r), k.lib.mprc_rotation_of(0.06), 0.0, 1.0, 1e-3, 1.0)
    for i in range(100):
        k.lib.mprc_resonator_step(C.byref(r), math.cos(0.06 * i), False)
    radius = math.hypot(r.x, r.y)
    for i in range(100, 600):
        k.lib.mprc_resonator_step(C.byref(r), math.cos(0.06 * i), True)
    assert math.hypot(r.x, r.y) <= radius * (1 + 1e-12)
