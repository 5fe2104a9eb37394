"""The low-speed handover of the 6p omega speed resonator (core/control/src/servo.c, ``tune``).

Slow reversal: omega_ref ramps -2 -> 2 rad/s over 20 s from t0, rotor 10000 rpm, both MPRC on at
0.25 s. Tested: the run's largest error under MPRC+PI stays below PI alone's (also with the
realistic sensors); the C controller equals its twin through the reversal and the resonator's
output is continuous across its 0.08-0.1 rad/s band; below the band the held phasor keeps
cancelling the cogging; case 4 keeps its tracking. A handover that fades the output with the input
(from 1 to 0 within 6 ms) and clears the state at zero fade drops the cancelling current and fails
them (largest error t0 = 1 s: 0.0327 rad/s, t0 = 3.3 s: 0.0431 rad/s, against 0.0280 under PI
alone at 2 rad/s and 0.0164 near the reversal).
"""

import math

import numpy as np
import pytest

import mprc
from mprc.studies.reproduction.cases import run_case4
from mprc.config import preset
from mprc.controllers.from_config import controller_params
from mprc.controllers.steady_state import steady_state
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.reference.servo import Servo

CFG = preset("corrected")
ON_S = 0.25
#: |omega_ref| below which the run counts as "near the reversal" [rad/s]
LOW_RAD_S = 0.25


def reversal(t0_s, on_s, cfg=CFG):
    """The slow reversal, recorded at the speed-loop rate (every 20th current tick, the tick of
    each speed step, so that the speed task can be replayed sample for sample)."""
    return mprc.simulate(
        cfg,
        Scenario(
            duration_s=t0_s + 21.0,
            speed_ref=Profile.ramps([(t0_s, -2.0), (t0_s + 20.0, 2.0)]),
            rotor_speed=Profile.constant(10000 * RPM),
            speed_compensation_on_s=on_s,
            current_compensation_on_s=on_s,
            record_every=cfg.speed_divider,
            steady_from_s=1.0,
        ),
    )


@pytest.fixture(scope="module", params=[1.0, 3.3], ids=["t0=1s", "t0=3.3s"])
def runs(request):
    """PI alone and MPRC+PI. The two starts put the reversal at different cogging phases; both
    made the old fade collapse."""
    return reversal(request.param, math.inf), reversal(request.param, ON_S)


@pytest.fixture(scope="module")
def replayed(runs):
    """`replay` of the MPRC+PI run (the twin in Python: once for the two tests that read it)."""
    return replay(runs[1])


def errors(r):
    return r["omega_rad_s"] - r["omega_ref_rad_s"]


def test_slow_reversal_largest_error_under_mprc_is_below_pi_alone(runs):
    """The issue's goal, after the start transient (t > 1 s). Measured: MPRC+PI 0.0046 rad/s (the
    residual ripple at 2 rad/s) against PI 0.0272, a margin of 6x; near the reversal
    (|omega_ref| < 0.25 rad/s) 0.00066 against 0.0151, a margin of 23x."""
    pi, mp = runs
    m = pi.t_s > 1.0
    assert mp.completed and not mp.faults
    assert np.max(np.abs(errors(mp)[m])) <= np.max(np.abs(errors(pi)[m]))
    low_pi = np.abs(pi["omega_ref_rad_s"]) < LOW_RAD_S
    low_mp = np.abs(mp["omega_ref_rad_s"]) < LOW_RAD_S
    assert np.max(np.abs(errors(mp)[low_mp])) < 0.2 * np.max(np.abs(errors(pi)[low_pi]))


def test_slow_reversal_with_the_realistic_sensors():
    """The same with the ``realistic`` preset (16-bit ADC, 20-bit resolver, tracking observer,
    48 V bus). Measured (t0 = 1 s): MPRC+PI 0.0354 rad/s against PI 0.0555; the old fade made
    it 0.0573, worse than PI."""
    cfg = preset("realistic")
    pi, mp = reversal(1.0, math.inf, cfg), reversal(1.0, ON_S, cfg)
    m = pi.t_s > 1.0
    assert np.max(np.abs(errors(mp)[m])) < 0.8 * np.max(np.abs(errors(pi)[m]))


def replay(r):
    """The speed task of the twin on the recorded measured speeds: its iq_ref and the 6p omega
    speed resonator's output at every speed sample."""
    tw = Servo(controller_params(CFG))
    ss = steady_state(CFG, float(r["omega_ref_rad_s"][0]))
    assert tw.preload(ss.i_q_A, ss.u_d_V, ss.u_q_V) == 0  # as mprc_sim_init
    iq, u60 = [], []
    for t, ref, meas, rotor in zip(
        r.t_s, r["omega_ref_rad_s"], r["omega_meas_rad_s"], r["rotor_speed_rad_s"]
    ):
        tw.enable(t >= ON_S, t >= ON_S)
        tw.set_rotor_speed(rotor)
        iq.append(tw.speed_step(ref, meas))
        tw._tune_rows(
            len(tw.entries) - tw.retune_next
        )  # the rows' retune the period's current steps make (none here)
        r60 = next(e for e in tw.entries if e.d.name == "speed_mech_60").r[0]
        u60.append(r60.fade * r60.x)
    return np.array(iq), np.array(u60)


def test_c_equals_twin_through_the_reversal_and_the_speed_resonator_output_is_continuous(runs, replayed):
    """The C servo inside the closed loop and the twin agree through the reversal (measured: to the
    last bit); the 6p omega output moves by at most 0.0102 A per speed sample while
    |omega| < 0.2 rad/s (bound 0.015 A: its rotation alone allows 1.05 A x 6p x 0.2 rad/s x 1 ms
    = 0.0126 A). The old fade jumped by 0.28 / 0.49 A in one sample (t0 = 1 / 3.3 s)."""
    _, mp = runs
    iq, u60 = replayed
    np.testing.assert_allclose(iq, mp["i_q_ref_A"], rtol=0, atol=1e-12)
    slow = np.abs(mp["omega_meas_rad_s"][1:]) < 0.2
    assert slow.sum() > 1000  # about 2 s of samples
    assert np.max(np.abs(np.diff(u60))[slow]) < 0.015


def angle_fit(u, angle):
    """Amplitude and phase of u = a cos(angle) + b sin(angle), and the rms of the rest."""
    a = np.column_stack([np.cos(angle), np.sin(angle)])
    c, *_ = np.linalg.lstsq(a, u, rcond=None)
    return math.hypot(*c), math.atan2(c[1], c[0]), float(np.std(u - a @ c))


def test_the_held_phasor_keeps_cancelling_the_cogging_as_a_function_of_the_angle(runs, replayed):
    """Below fade_low (0.08 rad/s) the resonator no longer adapts; its output stays the cancelling
    current of the 60-theta cogging, in phase with the angle through the reversal. Measured: held
    amplitude 0.997 / 0.981 A against 1.039 / 1.036 A between 0.1 and 0.3 rad/s (the 5 s decay
    over 0.8 s), phase within 0.002 / 0.014 rad."""
    _, mp = runs
    _, u60 = replayed
    w, th = np.abs(mp["omega_meas_rad_s"]), 6 * CFG["motor.pole_pairs"] * mp["theta_rad"]
    held, running = w < CFG["mprc.fade_low_rad_s"], (w > CFG["mprc.fade_high_rad_s"]) & (w < 0.3)
    a_held, ph_held, _ = angle_fit(u60[held], th[held])
    a_run, ph_run, _ = angle_fit(u60[running], th[running])
    assert 0.85 < a_held / a_run < 1.02
    assert abs(math.remainder(ph_held - ph_run, 2 * math.pi)) < 0.05


def test_case_4_keeps_its_tracking():
    """Case 4 (1 rad/s, 3 Hz sine: a reversal every 0.17 s). Measured max error (quick run):
    PI 0.0218, MPRC+PI 0.0022 rad/s; 0.0044 before the handover."""
    c = run_case4(CFG, quick=True)
    assert c.extra["MPRC+PI"]["max_error_rad_s"] < 0.0035
    assert c.extra["PI"]["max_error_rad_s"] > 5 * c.extra["MPRC+PI"]["max_error_rad_s"]
