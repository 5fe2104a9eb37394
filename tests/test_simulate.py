"""Closed-loop runs of the C kernel: analytical limits, determinism, precision, results and export."""

import json

import numpy as np
import pytest

import mprc
from mprc.analysis.continuous import speed_loop
from mprc.config import preset
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario

ONLY_COGGING = {
    "disturbance.flux": False,
    "disturbance.gyro": False,
    "disturbance.friction": False,
    "cogging[1].T_Nm": 1.0,
}


def test_pi_speed_ripple_from_1_Nm_at_60_omega_matches_gcv0():
    """PI only, 1 rad/s, rotor at rest, 1 N m at 60 omega: |omega(60)| = |Gcv0(j60)| x 1 N m."""
    cfg = preset("paper").replace(ONLY_COGGING)
    result = mprc.simulate(cfg, Scenario(duration_s=1.0))
    simulated = result.harmonics("omega_rad_s", [60.0])[0].amplitude
    predicted = abs(speed_loop(cfg).Gcv0(60j)) * 1.0
    assert predicted == pytest.approx(6.2e-3, rel=0.02)
    # the continuous model against the discrete simulation: 1.4 % apart (8 % more cogging fails)
    assert simulated == pytest.approx(predicted, rel=0.03)


@pytest.mark.parametrize(
    "changes, w",
    [
        ({"cogging": [{"n": 2, "T_Nm": 0.5, "phase_rad": 0.3}]}, 120.0),  # 2 Nco omega
        ({"cogging": [{"n": 1, "T_Nm": 0.5}], "disturbance.cogging_order": 72}, 72.0),  # Nco overridden
        ({"cogging": [], "load": [{"order": 90, "T_Nm": 0.5, "phase_rad": -1.0}]}, 90.0),  # a load harmonic
    ],
)
def test_listed_torque_rows_ripple_at_their_frequency_as_predicted(changes, w):
    """PI only, 1 rad/s: one torque row of 0.5 N m gives |omega(w)| = |Gcv0(jw)| x 0.5 N m at its
    frequency, nothing at 60 omega, and the harmonic prediction (disturbance_sources) agrees."""
    from mprc.analysis.prediction import disturbance_sources, predict_harmonics

    cfg = preset("paper").replace(
        {"disturbance.flux": False, "disturbance.gyro": False, "disturbance.friction": False} | changes
    )
    result = mprc.simulate(cfg, Scenario(duration_s=1.0))
    at_w, at_60 = (h.amplitude for h in result.harmonics("omega_rad_s", [w, 60.0]))
    assert at_w == pytest.approx(abs(speed_loop(cfg).Gcv0(1j * w)) * 0.5, rel=0.10)
    assert at_60 < 0.01 * at_w
    assert [s.frequency_rad_s for s in disturbance_sources(cfg, 1.0, 0.0)] == [w]
    assert predict_harmonics(cfg, 1.0, 0.0).amplitude("omega_rad_s", w) == pytest.approx(at_w, rel=0.03)


def test_a_torque_at_twice_the_rotor_angle_ripples_at_2_omega_as_predicted():
    """A [[rotor_torque]] row of order 2 (beside no unbalance): ripple at 2 Omega, |Gcv0| x amplitude."""
    from mprc.analysis.prediction import predict_harmonics

    W = 3000 * RPM
    cfg = preset("paper").replace(
        {
            "disturbance.flux": False,
            "disturbance.cogging": False,
            "disturbance.friction": False,
            "rotor.JrAr_kgm2": 0.0,
            "rotor_torque": [{"order": 2, "JrAr_kgm2": 2e-8, "T_Nm": 0.01}],
        }
    )
    result = mprc.simulate(cfg, Scenario(duration_s=1.0, rotor_speed=Profile.constant(W)))
    amplitude = 2e-8 * W**2 + 0.01
    simulated = result.harmonics("omega_rad_s", [2 * W])[0].amplitude
    assert simulated == pytest.approx(abs(speed_loop(cfg).Gcv0(2j * W)) * amplitude, rel=0.10)
    assert predict_harmonics(cfg, 1.0, W).amplitude("omega_rad_s", 2 * W) == pytest.approx(
        simulated, rel=0.03
    )


def test_steady_state_speed_and_torque_balance():
    """No ripple: the speed settles on the reference and T_e balances the friction."""
    cfg = preset("paper").replace(
        {
            "disturbance.cogging": False,
            "disturbance.flux": False,
            "disturbance.gyro": False,
            "gimbal.T_load_Nm": 0.3,
        }
    )
    r = mprc.simulate(cfg, Scenario(duration_s=0.5, speed_ref=Profile.constant(1.5)))
    last = slice(-2000, None)
    assert np.max(np.abs(r["omega_rad_s"][last] - 1.5)) < 1e-6
    friction = 1e-3 * 1.5 + 0.02 * np.tanh(1.5 / 1e-3) + 0.3
    assert np.mean(r["T_e_Nm"][last]) == pytest.approx(friction, rel=1e-5)


def test_speed_step_response_is_bounded_by_the_current_limit():
    cfg = preset("paper")
    r = mprc.simulate(cfg, Scenario(duration_s=0.4, speed_ref=Profile.steps([(0, 0.5), (0.1, 2.0)])))
    assert np.max(np.abs(r["i_q_ref_A"])) <= cfg["speed.i_q_max_A"] + 1e-12
    assert np.all(np.hypot(r["u_d_V"], r["u_q_V"]) <= 28 / np.sqrt(3) + 1e-9)
    assert abs(np.mean(r["omega_rad_s"][-2000:]) - 2.0) < 0.01  # reaches the new speed without windup


def test_runs_are_deterministic_to_the_bit():
    scenario = Scenario(
        duration_s=0.3,
        rotor_speed=Profile.constant(10000 * RPM),
        speed_compensation_on_s=0.1,
        current_compensation_on_s=0.1,
    )
    cfg = preset("realistic")
    a, b = mprc.simulate(cfg, scenario), mprc.simulate(cfg, scenario)
    for name in a.signals:
        assert np.array_equal(a[name], b[name]), name


def test_float_controllers_follow_the_double_ones_in_closed_loop():
    scenario = Scenario(duration_s=0.5, rotor_speed=Profile.constant(10000 * RPM))
    d = mprc.simulate("paper", scenario, precision="double")
    f = mprc.simulate("paper", scenario, precision="float")
    assert np.max(np.abs(f["omega_rad_s"] - d["omega_rad_s"])) < 1e-5
    assert not np.array_equal(f["omega_rad_s"], d["omega_rad_s"])  # it is another build


def test_chunked_run_equals_record_every_subsampling():
    """1.1 s = 22000 ticks crosses the kernel's 20000-tick chunks; every record_every-th tick matches."""
    scenario = dict(
        duration_s=1.1,
        rotor_speed=Profile.ramps([(0, 6000 * RPM), (1.1, 7000 * RPM)]),
        speed_ref=Profile.sinusoid(0.5, 3.0, 1.0),
        speed_compensation_on_s=0.3,
    )
    full = mprc.simulate("corrected", Scenario(**scenario))
    every = mprc.simulate("corrected", Scenario(**scenario, record_every=7))
    assert full.t_s.size == 22000
    for name in ("omega_rad_s", "i_q_A", "omega_ref_rad_s", "rotor_speed_rad_s"):
        assert np.array_equal(every[name], full[name][::7]), name


def test_speed_measurement_chain_and_delay_decide_stability():
    """docs/model.md: the paper's speed gains hold at 1 kHz with the speed sampled and used at once;
    one more speed period of computation delay makes the loop unstable (here: a limit cycle
    held by the current limit). A fast tracking observer changes little."""
    scenario = Scenario(duration_s=1.0)
    base = preset("paper").replace({"disturbance.gyro": False})

    def ripple(result):
        return np.ptp(result["omega_rad_s"][result.t_s > 0.5])

    sample = mprc.simulate(base, scenario)
    obs = mprc.simulate(base.replace({"sensors.speed_chain": "tracking_observer"}), scenario)
    late = mprc.simulate(base.replace({"sampling.speed_delay_ticks": 20}), scenario)
    a60 = sample.harmonics("omega_rad_s", [60.0])[0].amplitude
    assert obs.harmonics("omega_rad_s", [60.0])[0].amplitude == pytest.approx(a60, rel=0.05)
    assert ripple(obs) < 1.1 * ripple(sample)
    assert ripple(late) > 20 * ripple(sample)


def test_result_summary_and_export(tmp_path):
    r = mprc.simulate("paper", Scenario(duration_s=0.4, rotor_speed=Profile.constant(6000 * RPM)))
    s = r.summary([60.0, 6000 * RPM])
    assert s["window_s"][0] == pytest.approx(0.2)
    assert s["speed_range_rad_s"][0] <= s["mean_speed_rad_s"] <= s["speed_range_rad_s"][1]
    assert [h["frequency_rad_s"] for h in s["speed_harmonics"]] == [60.0, 6000 * RPM]
    assert set(s["iq_harmonics"][0]) == {"frequency_rad_s", "amplitude_A", "phase_rad"}
    csv = np.genfromtxt(r.to_csv(tmp_path / "r.csv"), delimiter=",", names=True)
    np.testing.assert_allclose(csv["omega_rad_s"], r["omega_rad_s"], rtol=1e-15)
    npz = np.load(r.to_npz(tmp_path / "r.npz"))
    assert np.array_equal(npz["i_q_A"], r["i_q_A"])
    assert json.loads(str(npz["metadata"]))["config"]["motor.pole_pairs"] == 10
    r.plot(tmp_path / "r.png")
    assert (tmp_path / "r.png").stat().st_size > 10000


def test_default_harmonics_and_order_tracks_follow_the_configured_orders():
    from mprc.harmonics import default_harmonics

    assert default_harmonics(preset("paper"), 1.0, 100.0) == [60.0, 100.0, 120.0, 180.0, 240.0]
    # 8 poles / 9 slots: Nco = 72, 6p = 24; a 2nd electrical flux harmonic (8 omega), a torque at 2 Omega
    cfg = preset("paper").replace(
        {
            "motor.pole_pairs": 4,
            "motor.slots": 9,
            "flux": [{"order": 2, "psi_d_Wb": 1e-3}],
            "rotor_torque": [{"order": 2, "T_Nm": 0.01}],
        }
    )
    assert cfg.disturbance_orders() == ([8, 72], [1, 2])
    assert default_harmonics(cfg, -1.0, 100.0) == [8.0, 24.0, 48.0, 72.0, 100.0, 144.0, 200.0, 216.0, 288.0]


@pytest.mark.parametrize("controller", ["ff", "ff+mprc"])
def test_a_refused_run_says_so_in_one_line_before_any_analysis(tmp_path, capsys, monkeypatch, controller):
    """An empty feedforward table is refused alone on stderr (no "left out" note of the 1 rad/s load
    order first), before the summary's frequencies and the pre-run checks (the stability scan of
    ff+mprc, seconds) are analysed: here they fail if they run."""
    from mprc.analysis import scenario_checks
    from mprc.cli import main, simulate

    def analysis(*args, **kwargs):
        raise AssertionError("the analysis ran before the refusal")

    monkeypatch.setattr(simulate, "summary_harmonics", analysis)
    monkeypatch.setattr(scenario_checks, "scenario_warnings", analysis)
    (tmp_path / "m.toml").write_text("[motor]\npole_pairs = 4\nslots = 9\n[[load]]\norder = 1\nT_Nm = 0.08\n")
    out = tmp_path / "out"
    assert (
        main(
            ["simulate", "--config", str(tmp_path / "m.toml"), "--controller", controller, "--out", str(out)]
        )
        == 2
    )
    captured = capsys.readouterr()
    assert captured.out == "" and not out.exists()
    assert captured.err == (
        "mprc simulate: error: ff.table_A = [] is invalid: expected the table of a calibration "
        "(mprc calibrate --save FILE, then --config FILE)\n"
    )
