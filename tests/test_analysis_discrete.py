"""Tests of the discrete-time loop model against the C simulator, docs/model.md and the continuous model."""

import math

import control as ct
import numpy as np
import pytest

import mprc
from mprc.analysis.continuous import current_loop, speed_loop
from mprc.analysis.discrete import DiscreteLoop, FrozenResonator, frozen_resonators
from mprc.config import preset
from mprc.sim.scenario import Profile, Scenario
from mprc.config.schedules import Schedule, paper_schedule
from mprc.config.bank import names

PAPER = preset("paper")
LINEAR = {"disturbance.flux": False, "disturbance.friction": False}
COGGING = PAPER.replace(LINEAR | {"disturbance.gyro": False, "cogging[1].T_Nm": 1.0})  # 1 N m at 60 omega
GYRO = PAPER.replace(LINEAR | {"disturbance.cogging": False})
CHAINS = {
    "sample": {},
    "position_difference": {"sensors.speed_chain": "position_difference"},
    "tracking_observer": {
        "sensors.speed_chain": "tracking_observer",
        "sensors.observer_bandwidth_rad_s": 10000.0,
    },
}
W_ROTOR = 10000 * mprc.units.RPM  # 1047 rad/s


def simulate(cfg, duration_s=2.0, schedules=None, **scenario):
    return mprc.simulate(cfg, Scenario(duration_s=duration_s, **scenario), schedules=schedules)


def harmonic(result, w_rad_s):
    h = result.harmonics("omega_rad_s", [w_rad_s])[0]
    return h.amplitude * np.exp(1j * h.phase_rad)


def arg_deg(z):
    return float(np.degrees(np.angle(z)))


# --- the model against the simulator (the real C kernel) ---------------------------------------


@pytest.mark.parametrize("chain", CHAINS)
def test_cogging_ripple_matches_simulator(chain):
    cfg = COGGING.replace(CHAINS[chain])
    simulated = harmonic(simulate(cfg), 60.0)  # omega = 1 rad/s, rotor at rest
    predicted = DiscreteLoop(cfg, 1.0).torque_to_speed(60.0)  # cogging sin(60 theta), theta = t
    assert abs(predicted) == pytest.approx(abs(simulated), rel=0.01)
    assert arg_deg(predicted / simulated) == pytest.approx(0, abs=1)


@pytest.mark.parametrize("chain", CHAINS)
def test_gyro_ripple_matches_simulator(chain):
    # Position difference, 4.7 deg of phase margin: Kp times its iq_ref steps touches the 16.2 V
    # limit, which the linear model leaves out (the simulated ripple then comes out 3-7% low).
    cfg = GYRO.replace(CHAINS[chain] | ({"inverter.limit": False} if chain == "position_difference" else {}))
    simulated = harmonic(simulate(cfg, rotor_speed=Profile.constant(W_ROTOR)), W_ROTOR)
    # T_d = -JrAr Omega^2 sin(Omega t)
    predicted = (
        -cfg["rotor.JrAr_kgm2"] * W_ROTOR**2 * DiscreteLoop(cfg, 1.0, W_ROTOR).torque_to_speed(W_ROTOR)
    )
    assert abs(predicted) == pytest.approx(abs(simulated), rel=0.01)
    assert arg_deg(predicted / simulated) == pytest.approx(0, abs=1)


def test_discrete_model_explains_the_gyro_ripple_the_continuous_model_misses():
    torque_Nm = GYRO["rotor.JrAr_kgm2"] * W_ROTOR**2
    simulated = abs(harmonic(simulate(GYRO, rotor_speed=Profile.constant(W_ROTOR)), W_ROTOR))
    continuous = torque_Nm * abs(ct.evalfr(speed_loop(GYRO).Gcv0, 1j * W_ROTOR))
    discrete = torque_Nm * abs(DiscreteLoop(GYRO, 1.0).torque_to_speed(W_ROTOR))
    assert simulated == pytest.approx(1.31e-2, rel=0.02)
    assert continuous == pytest.approx(9.0e-3, rel=0.02)
    assert discrete == pytest.approx(simulated, rel=0.01)


def test_mprc_harmonics_match_simulator():
    # every resonator on (the paper's gains and schedules), cogging and gyro torque together
    cfg = PAPER.replace(LINEAR | {"cogging[1].T_Nm": 1.0})
    run = simulate(
        cfg, rotor_speed=Profile.constant(W_ROTOR), speed_compensation_on_s=0.0, current_compensation_on_s=0.0
    )
    loop = DiscreteLoop(cfg, 1.0, W_ROTOR, names(cfg))
    assert loop.is_stable()
    assert len(loop.resonators) == 6  # 6p and 12p omega on both axes, 60 omega and Omega
    g60, gW = loop.torque_to_speed([60.0, W_ROTOR])
    assert abs(g60) == pytest.approx(abs(harmonic(run, 60.0)), rel=0.02)
    assert abs(gW) * cfg["rotor.JrAr_kgm2"] * W_ROTOR**2 == pytest.approx(
        abs(harmonic(run, W_ROTOR)), rel=0.02
    )
    # the floor of the folded images: about 40 dB below PI at 60 rad/s
    assert abs(g60) < 0.02 * abs(DiscreteLoop(cfg, 1.0).torque_to_speed(60.0))


_ROTOR_AT_MINUS_90 = {name: paper_schedule(name) for name in names(GYRO)} | {
    "speed_ext_1": Schedule((0.0,), (-math.pi / 2,))
}
STABILITY_CASES = {
    # docs/model.md says unstable; this loop (and the simulator) is stable with PM 4.7 deg
    "position difference, paper gains": (COGGING.replace(CHAINS["position_difference"]), False, True),
    "position difference, Kvi = 3000": (
        COGGING.replace(CHAINS["position_difference"] | {"speed.K_i_A_per_rad": 3000.0}),
        False,
        True,
    ),
    "iq_ref one speed period late": (COGGING.replace({"sampling.speed_delay_ticks": 20}), False, False),
    "position difference, iq_ref 2 ticks late": (
        COGGING.replace(CHAINS["position_difference"] | {"sampling.speed_delay_ticks": 2}),
        False,
        False,
    ),
    "tracking observer at 3000 rad/s": (
        COGGING.replace(
            {"sensors.speed_chain": "tracking_observer", "sensors.observer_bandwidth_rad_s": 3000.0}
        ),
        False,
        False,
    ),
    "rotor resonator with theta = -pi/2 at 1047 rad/s": (
        GYRO.replace({"resonator[3].gain": 0.0}),
        True,
        False,
    ),
}


@pytest.mark.parametrize("case", STABILITY_CASES)
def test_eigenvalues_predict_whether_the_simulator_oscillates(case):
    cfg, rotor_resonator, stable = STABILITY_CASES[case]
    if rotor_resonator:
        loop = DiscreteLoop(cfg, 1.0, W_ROTOR, ["speed_ext_1"], schedules=_ROTOR_AT_MINUS_90)
        run = simulate(
            cfg, 1.0, _ROTOR_AT_MINUS_90, rotor_speed=Profile.constant(W_ROTOR), speed_compensation_on_s=0.0
        )
    else:
        loop, run = DiscreteLoop(cfg, 1.0), simulate(cfg, 1.0)
    late = run["omega_rad_s"][run.t_s > 0.75]
    assert loop.is_stable() == stable
    assert (np.ptp(late) < 0.1) == stable  # PI ripple: 0.012-0.04 p-p; the limit cycles reach 0.3


# --- docs/model.md's discrete-time reference figures ----------------------------------------------


def phase_margin_deg(cfg):
    _, pm, _, _ = ct.margin(DiscreteLoop(cfg, 1.0).speed_open_loop_ss())
    return pm


def test_speed_loop_phase_margins():
    # docs/model.md: about 28 deg (sample), about 3 deg (position difference), unstable one sample later
    assert phase_margin_deg(COGGING) == pytest.approx(29.8, abs=0.3)
    assert phase_margin_deg(COGGING.replace(CHAINS["position_difference"])) == pytest.approx(4.7, abs=0.3)
    late = COGGING.replace({"sampling.speed_delay_ticks": 20})
    assert phase_margin_deg(late) < -20
    assert not DiscreteLoop(late, 1.0).is_stable()


def test_speed_prime_phase_at_the_rotor_speed():
    # docs/model.md: about -77 deg (sample) and -173 deg (position difference) against -55 continuous
    assert arg_deg(DiscreteLoop(COGGING, 1.0).speed_prime(1047.0)) == pytest.approx(-73.6, abs=0.3)
    posdiff = COGGING.replace(CHAINS["position_difference"])
    assert arg_deg(DiscreteLoop(posdiff, 1.0).speed_prime(1047.0)) == pytest.approx(-166.6, abs=0.3)


def hybrid_reference(cfg, chain):
    """A model like docs/model.md's reference: the continuous current loop under a 1 kHz hold."""
    Tv, s = cfg.T_speed_s, ct.tf("s")
    z = ct.tf([1, 0], [1], Tv)
    mech = cfg["motor.K_T_Nm_per_A"] * current_loop(cfg).Gi / (cfg["gimbal.J_kgm2"] * s)
    if chain == "sample":
        P = ct.c2d(ct.ss(mech), Tv)
    else:
        P = ct.c2d(ct.ss(mech / s), Tv) * ((z - 1) / (z * Tv))
    Gv = cfg["speed.K_p_As_per_rad"] + cfg["speed.K_i_A_per_rad"] * Tv * z / (z - 1)
    return ct.margin(Gv * P)[1], arg_deg(ct.evalfr(ct.feedback(P, Gv), np.exp(1j * 1047.0 * Tv)))


@pytest.mark.parametrize(
    "chain, pm_deg, arg_1047_deg", [("sample", 28, -77), ("position_difference", 3, -173)]
)
def test_domain_figures_are_those_of_a_continuous_current_loop_under_a_hold(chain, pm_deg, arg_1047_deg):
    # The difference to the exact 20 kHz loop (1.3-1.8 deg of margin, 3-6 deg of phase) is in
    # the current loop's response to the 1 kHz staircase, not in back-EMF or PWM delay.
    pm, arg = hybrid_reference(COGGING, chain)
    assert pm == pytest.approx(pm_deg, abs=0.6)
    assert arg == pytest.approx(arg_1047_deg, abs=0.6)


# --- agreement with the continuous model at low frequency -------------------------------------


def test_speed_prime_converges_to_continuous():
    loop, G = DiscreteLoop(COGGING, 1.0), speed_loop(COGGING).Gcv0_prime
    for w, tol_deg in ((1.0, 0.05), (10.0, 0.5)):
        d, c = loop.speed_prime(w), ct.evalfr(G, 1j * w)
        assert arg_deg(d / c) == pytest.approx(0, abs=tol_deg)  # the hold's Tv/2: 0.29 deg at 10
        assert abs(d) == pytest.approx(abs(c), rel=1e-3)


def test_torque_to_speed_converges_to_continuous():
    d, c = DiscreteLoop(COGGING, 1.0).torque_to_speed(10.0), ct.evalfr(speed_loop(COGGING).Gcv0, 10j)
    assert arg_deg(d / c) == pytest.approx(0, abs=1)
    # the true speed between the samples runs 1.1% below the sampled one (staircase iq_ref)
    assert abs(d) == pytest.approx(abs(c), rel=0.02)


def test_current_prime_error_converges_to_eq_19_and_i_q_does_not():
    loop, c = DiscreteLoop(COGGING, 1.0), ct.evalfr(current_loop(COGGING).Gcq0_prime, 60j)
    error, i_q = loop.current_prime(60.0), loop.current_prime(60.0, output="i_q")
    assert arg_deg(error / c) == pytest.approx(0, abs=1)
    assert abs(error) == pytest.approx(abs(c), rel=1e-3)
    assert abs(i_q) < 0.01 * abs(c)  # the speed loop moves iq_ref along with i_q


# --- the G' are those of the resonators' loops ------------------------------------------------


@pytest.mark.parametrize("site, eps", [("speed", 10.0), ("current_q", 10.0)])
@pytest.mark.parametrize("w0_rad_s", [60.0, 600.0])
@pytest.mark.parametrize("theta_rad", [-math.pi / 2, 0.0, math.pi / 2])
def test_small_gain_root_moves_as_minus_half_eps_exp_j_theta_g_prime(site, eps, w0_rad_s, theta_rad):
    base = DiscreteLoop(COGGING, 1.0)
    G = base.speed_prime(w0_rad_s) if site == "speed" else base.current_prime(w0_rad_s)
    loop = DiscreteLoop(COGGING, 1.0, resonators=[FrozenResonator(site, w0_rad_s, theta_rad, eps)])
    s = np.log(loop.eigenvalues()[np.abs(loop.eigenvalues()) > 0]) / loop.T_speed_s
    moved = s[np.argmin(np.abs(s - 1j * w0_rad_s))] - 1j * w0_rad_s
    predicted = -eps / 2 * np.exp(1j * theta_rad) * G  # eqs. (22), (32)
    assert abs(moved - predicted) < 0.02 * abs(predicted)


# --- API ---------------------------------------------------------------------------------------


def test_speed_prime_ss_is_a_python_control_model_at_the_speed_rate():
    loop = DiscreteLoop(COGGING, 1.0)
    sys = loop.speed_prime_ss()
    assert isinstance(sys, ct.StateSpace) and sys.dt == pytest.approx(1e-3)
    w = np.array([60.0, 628.0, 1047.0])
    np.testing.assert_allclose(loop.speed_prime(w), sys(np.exp(1j * w * 1e-3)), rtol=1e-12)
    np.testing.assert_allclose(np.sort(np.abs(sys.poles())), np.sort(np.abs(loop.eigenvalues())), atol=1e-12)
    assert loop.speed_prime(w.reshape(3, 1)).shape == (3, 1)


def test_frozen_resonators_are_tuned_like_the_servo():
    res = frozen_resonators(PAPER, 1.0, W_ROTOR)
    by_site = {(r.site, r.w0_rad_s): r for r in res}
    assert set(by_site) == {
        ("current_q", 60.0),
        ("current_d", 60.0),
        ("current_q", 120.0),
        ("current_d", 120.0),
        ("speed", 60.0),
        ("speed", W_ROTOR),
    }
    assert by_site["speed", 60.0].theta_rad == pytest.approx(-math.pi / 2)
    assert by_site["speed", 60.0].gain == 8000.0
    assert by_site["speed", W_ROTOR].theta_rad == pytest.approx(math.pi / 2)  # eq. (36) above 910
    assert by_site["speed", W_ROTOR].gain == pytest.approx(4800.0)
    half = frozen_resonators(
        PAPER, 0.09, 0.0, ["speed_mech_60", "current_elec_6"]
    )  # halfway through the fade
    # the speed handover weighs only the input (eps_v f); the current fade input and output (eps_i f^2)
    assert [r.gain for r in half] == pytest.approx([4000.0, 2500.0, 2500.0])
    q_only = PAPER.replace({"resonator[1].axes": "q", "resonator[2].axes": "q", "resonator[3].gain": 0.0})
    assert frozen_resonators(q_only, 1.0, 0.0, ["current_elec_6", "speed_mech_60"]) == [
        FrozenResonator("current_q", 60.0, -math.pi / 2, 10000.0)
    ]
    # at rest the gimbal resonators fade out; the rotor one runs at w0 = 0, as in the servo
    assert frozen_resonators(PAPER, 0.0, 0.0) == [FrozenResonator("speed", 0.0, -math.pi / 2, 4800.0)]


def test_invalid_arguments_are_rejected():
    with pytest.raises(ValueError, match="unknown"):
        frozen_resonators(PAPER, 1.0, 0.0, ["speed_120"])
    with pytest.raises(ValueError, match="site"):
        FrozenResonator("position", 60.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="output"):
        DiscreteLoop(PAPER, 1.0).current_prime(60.0, output="i_d")
