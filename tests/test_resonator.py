"""The discrete phase-shift resonator against eq. (12): exact poles, the phase theta, float32 at small w0 Ts."""

import ctypes as C
import math

import numpy as np
import pytest

from mprc._core import core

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
    basis = np.column_stack([np.cos(w * ts * t), np.sin(w * ts * t), np.cos(w0 * ts * t), np.sin(w0 * ts * t)])
    a, b, _, _ = np.linalg.lstsq(basis, y, rcond=None)[0]
    zi = np.exp(-1j * w * ts)
    H = ts * (math.cos(theta) - math.cos(theta - w0 * ts) * zi) / (1 - 2 * math.cos(w0 * ts) * zi + zi ** 2)
    # x = Im e^{j w t}: the response is Im(H e^{j w t}) = Re(H) sin + Im(H) cos
    assert b == pytest.approx(H.real, rel=1e-9) and a == pytest.approx(H.imag, rel=1e-9)


def test_discrete_transfer_function_tends_to_eq_12_as_ts_shrinks():
    theta, w0, w = -0.4, 628.0, 300.0
    Hc = (1j * w * math.cos(theta) - w0 * math.sin(theta)) / (w0 ** 2 - w ** 2)
    for ts, tol in ((1e-4, 0.1), (1e-6, 1e-3)):
        zi = np.exp(-1j * w * ts)
        H = ts * (math.cos(theta) - math.cos(theta - w0 * ts) * zi) / (1 - 2 * math.cos(w0 * ts) * zi + zi ** 2)
        assert abs(H - Hc) / abs(Hc) < tol


def test_bumpless_phase_and_frequency_changes():
    """Retuning w0, theta or the gain leaves the output of the stored state unchanged."""
    k = core("double")
    r = k.Resonator()
    k.lib.mprc_resonator_tune(C.byref(r), k.lib.mprc_rotation_of(0.06), -math.pi / 2, 100.0, 1e-3, 1.0)
    for i in range(500):
        k.lib.mprc_resonator_step(C.byref(r), math.sin(0.06 * i), False)
    before = k.lib.mprc_resonator_step(C.byref(r), 0.0, False)
    expected = r.x + (r.rot.cm1 * r.x - r.rot.sn * r.y)  # next output of a free rotation
    k.lib.mprc_resonator_tune(C.byref(r), k.lib.mprc_rotation_of(0.06), 0.0, 5000.0, 1e-3, 1.0)
    after = k.lib.mprc_resonator_step(C.byref(r), 0.0, False)
    assert after == pytest.approx(expected, rel=1e-12)  # the new gain and phase act on new input only
    assert before != after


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
