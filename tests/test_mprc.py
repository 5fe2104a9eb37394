"""MPRC beside PI in both loops: the paper's cases 1 and 2, float32, and a 60 s sweep with reversals."""

import math

import numpy as np
import pytest

import mprc
from mprc.config import preset
from mprc.harmonics import fit_angle_harmonics, fit_harmonics
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario


def db(after, before):
    return 20 * math.log10(after / before)


#: case 2's suppression of the true speed's 60 rad/s and rotor-frequency harmonics [dB], as run
#: (1.0-1.5 s fits; double and float alike): the regression bounds, CASE_2_MARGIN_DB above them,
#: beside the paper's 30 dB
CASE_2_ACHIEVED_DB = {6000: (-40.7, -39.8), 10000: (-41.2, -34.8)}
CASE_2_MARGIN_DB = 2.0


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("rpm", [6000, 10000])
def test_case_2_speed_harmonics_fall_30_dB_on_the_true_speed(rpm, precision):
    """Case 2: 1 rad/s, rotor at 6000 and 10000 rpm, ideal sensors, MPRC on at 0.25 s: the paper's
    30 dB, and within CASE_2_MARGIN_DB of what the controller achieves."""
    cfg = preset("corrected")
    w_rotor = rpm * RPM
    on = dict(speed_compensation_on_s=0.25, current_compensation_on_s=0.25)
    base = dict(duration_s=1.5, rotor_speed=Profile.constant(w_rotor), steady_from_s=1.0)
    pi = mprc.simulate(cfg, Scenario(**base), precision=precision)
    mp = mprc.simulate(cfg, Scenario(**base, **on), precision=precision)
    freqs = [60.0, 120.0, w_rotor]
    before = [h.amplitude for h in pi.harmonics("omega_rad_s", freqs)]
    after = [h.amplitude for h in mp.harmonics("omega_rad_s", freqs)]
    assert before[0] == pytest.approx(7.1e-3, rel=0.05)  # the calibrated PI ripple at 60 rad/s
    achieved = (db(after[0], before[0]), db(after[2], before[2]))
    assert max(achieved) < -30, achieved
    assert all(a < bound + CASE_2_MARGIN_DB for a, bound in zip(achieved, CASE_2_ACHIEVED_DB[rpm])), achieved


def test_case_2_with_the_papers_eps_omega_is_marginal_at_10000_rpm():
    """The paper's eps_Omega = 0.6 still converges here, but twice that diverges at 10000 rpm
    (a linear instability held by the limits), while 6000 rpm tolerates it: the corrected
    preset keeps a gain margin."""

    def ripple(eps, rpm):
        cfg = preset("paper").replace({"mprc.eps_Omega": eps, "resonator[3].gain": 0.0})
        r = mprc.simulate(
            cfg,
            Scenario(duration_s=2.0, rotor_speed=Profile.constant(rpm * RPM), speed_compensation_on_s=0.25),
        )
        return np.ptp(r["omega_rad_s"][r.t_s > 1.5])

    assert ripple(0.6, 10000) < 0.02
    assert ripple(1.2, 10000) > 0.1
    assert ripple(1.2, 6000) < 0.02


@pytest.mark.parametrize("precision", ["double", "float"])
def test_case_1_current_harmonics_fall_30_dB(precision):
    """Case 1: speed PI, rotor at rest; current PI against current MPRC+PI. The 6p omega and
    12p omega components of i_d and of the q-axis tracking error i_q_ref - i_q fall by 30 dB.
    (i_q itself keeps the 60 omega current the speed loop asks for against the cogging.)"""
    cfg = preset("corrected")
    base = dict(duration_s=2.5, steady_from_s=1.5)
    pi = mprc.simulate(cfg, Scenario(**base), precision=precision)
    mp = mprc.simulate(cfg, Scenario(**base, current_compensation_on_s=0.25), precision=precision)
    freqs = [60.0, 120.0, 180.0, 240.0]  # fit the cogging's further multiples too, so they do not leak

    def amplitudes(r):
        m = r.t_s >= 1.5
        e = r["i_q_ref_A"] - r["i_q_A"]
        return (
            [h.amplitude for h in r.harmonics("i_d_A", freqs)][:2],
            [h.amplitude for h in fit_harmonics(r.t_s[m], e[m], freqs)][:2],
        )

    (d0, q0), (d1, q1) = amplitudes(pi), amplitudes(mp)
    for before, after in zip(d0 + q0, d1 + q1):
        assert db(after, before) < -30, (d0, q0, d1, q1)


def test_sweep_with_reversals_and_a_rotor_step_stays_bounded_and_suppressed():
    """60 s: omega ramps -2 -> 2 -> -2 rad/s (two reversals) while Omega steps 6000 -> 10000 rpm
    at 30 s. Outside the transients (2 s after a reversal or the step) both targeted ripples
    stay 30 dB below PI's; everywhere the speed error stays small."""
    cfg = preset("corrected")

    def run(on):
        return mprc.simulate(
            cfg,
            Scenario(
                duration_s=60.0,
                speed_ref=Profile.ramps([(0, -2.0), (30, 2.0), (60, -2.0)]),
                rotor_speed=Profile.steps([(0, 6000 * RPM), (30, 10000 * RPM)]),
                speed_compensation_on_s=on,
                current_compensation_on_s=on,
                record_every=4,
            ),
        )

    pi, mp = run(math.inf), run(0.0)
    assert mp.completed and not mp.faults
    assert np.max(np.abs(mp["omega_rad_s"] - mp["omega_ref_rad_s"])) < 0.03
    transients = [0.0, 15.0, 30.0, 45.0]  # start, the reversals, the rotor step
    for start in np.arange(1.0, 59.0, 1.0):
        if any(t0 - 1.5 < start < t0 + 2.0 for t0 in transients):
            continue  # the window holds a transient or starts less than 2 s after one
        window = (start, start + 1.0)

        def fit(r, window=window):
            return [
                h.amplitude
                for h in fit_angle_harmonics(
                    r.t_s, r["omega_rad_s"], [60 * r["theta_rad"], r["rotor_angle_rad"]], window
                )
            ]

        (a60, arot), (b60, brot) = fit(pi), fit(mp)
        assert db(b60, a60) < -30 and db(brot, arot) < -30, (window, a60, b60, arot, brot)
