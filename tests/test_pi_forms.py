"""The PI discretization as a parameter: the analysis follows the form the simulator runs.

Each form (core/control/include/mprc/pi.h) is checked in the loop model against the C simulator: the
gyro ripple it predicts, and a gain just below / above its largest stable eps_Omega settling /
not settling in simulation; and against docs/model.md's independent figures (speed-loop phase
margins 29.8 / 21.8 / about 9 degrees; largest stable eps_Omega at 1047 rad/s about 0.89 /
0.51 / 0.13).
"""

import math

import control as ct
import numpy as np
import pytest

import mprc
from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.lifted import pi_step
from mprc.analysis.pi_forms import complete_loop_eps_omega_limit, pi_form_table
from mprc.cli import main
from mprc.config import ConfigError, preset
from mprc.config.capacities import PI_FORMS
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario

PAPER = preset("paper")
W_ROTOR = 10000 * RPM
LINEAR_GYRO = PAPER.replace(
    {
        "disturbance.flux": False,
        "disturbance.friction": False,
        "disturbance.cogging": False,
        "inverter.limit": False,
    }
)


def in_form(cfg, form):
    return cfg.replace({"current.form": form, "speed.form": form})


@pytest.mark.parametrize("form, pm_deg", [("backward", 29.8), ("tustin", 21.8), ("forward", 9.3)])
def test_speed_loop_phase_margin_per_form(form, pm_deg):
    # docs/model.md: backward 29.8, Tustin 21.8, forward "about 9" degrees
    _, pm, _, _ = ct.margin(DiscreteLoop(in_form(PAPER, form), 1.0).speed_open_loop_ss())
    assert pm == pytest.approx(pm_deg, abs=0.3)


@pytest.mark.parametrize("form", PI_FORMS)
def test_open_loop_pi_closes_to_the_lifted_models_eigenvalues(form):
    """Gv(z) of speed_open_loop_ss and the PI inside PeriodicLoop are the same PI."""
    loop = DiscreteLoop(in_form(PAPER, form), 1.0)
    closed = ct.feedback(loop.speed_open_loop_ss(), 1)
    assert np.abs(np.linalg.eigvals(closed.A)).max() == pytest.approx(loop.spectral_radius(), rel=1e-9)


def test_forward_pi_is_backward_with_kp_minus_ki_ts_in_the_loop_model():
    cfg = in_form(PAPER, "forward")
    moved = PAPER.replace(
        {
            "speed.K_p_As_per_rad": PAPER["speed.K_p_As_per_rad"]
            - PAPER["speed.K_i_A_per_rad"] * PAPER.T_speed_s,
            "current.K_p_V_per_A": PAPER["current.K_p_V_per_A"]
            - PAPER["current.K_i_V_per_As"] * PAPER.T_current_s,
        }
    )
    np.testing.assert_allclose(
        np.sort_complex(DiscreteLoop(cfg, 1.0).eigenvalues()),
        np.sort_complex(DiscreteLoop(moved, 1.0).eigenvalues()),
        rtol=0,
        atol=1e-9,
    )
    with pytest.raises(ValueError, match="PI form 'euler' is invalid"):
        pi_step("euler", "x", "e", "e_prev", 1.0, 1.0)


@pytest.mark.parametrize("form", ["forward", "tustin"])
def test_gyro_ripple_matches_simulator_per_form(form):
    cfg = in_form(LINEAR_GYRO, form)
    run = mprc.simulate(cfg, Scenario(duration_s=2.0, rotor_speed=Profile.constant(W_ROTOR)))
    h = run.harmonics("omega_rad_s", [W_ROTOR])[0]
    simulated = h.amplitude * np.exp(1j * h.phase_rad)
    predicted = (
        -cfg["rotor.JrAr_kgm2"] * W_ROTOR**2 * DiscreteLoop(cfg, 1.0, W_ROTOR).torque_to_speed(W_ROTOR)
    )
    assert abs(predicted) == pytest.approx(abs(simulated), rel=0.01)
    assert abs(math.degrees(np.angle(predicted / simulated))) < 1.0
    # and the form matters: the backward loop's ripple is another (Tustin: 4 % in size, 19 deg in phase)
    backward = (
        -cfg["rotor.JrAr_kgm2"]
        * W_ROTOR**2
        * DiscreteLoop(LINEAR_GYRO, 1.0, W_ROTOR).torque_to_speed(W_ROTOR)
    )
    assert abs(backward - predicted) > 0.2 * abs(predicted)


#: largest stable eps_Omega at 1047 rad/s, docs/model.md (speed resonators only: 0.891, 0.510, 0.130);
#: measured here with every resonator on (the current ones lower it a little): 0.883, 0.504, 0.126
REFERENCE_LIMIT_1047 = {"backward": 0.89, "tustin": 0.51, "forward": 0.13}


@pytest.mark.parametrize("form", PI_FORMS)
def test_largest_stable_eps_omega_per_form_holds_in_the_simulator(form):
    cfg = in_form(PAPER, form)
    limit = complete_loop_eps_omega_limit(cfg, W_ROTOR)
    assert limit == pytest.approx(REFERENCE_LIMIT_1047[form], abs=0.01)
    # the eigenvalues of the complete loop at the limit, and the simulator on either side of it
    rho = [
        DiscreteLoop(
            cfg.replace({"mprc.eps_Omega": limit * k}), 1.0, W_ROTOR, mprc.config.bank.names(cfg)
        ).spectral_radius()
        for k in (0.95, 1.05)
    ]
    assert rho[0] < 1.0 < rho[1]
    scenario = Scenario(
        duration_s=3.0,
        speed_ref=Profile.constant(1.0),
        rotor_speed=Profile.constant(W_ROTOR),
        speed_compensation_on_s=0.25,
        current_compensation_on_s=0.25,
    )
    below = mprc.simulate(cfg.replace({"mprc.eps_Omega": 0.9 * limit}), scenario)
    above = mprc.simulate(cfg.replace({"mprc.eps_Omega": 1.1 * limit}), scenario)
    assert below.verdict == "settled"
    assert above.verdict in ("limit_cycle", "diverging", "diverged")


def test_pi_form_table_gives_the_paper_gains_verdict_per_form():
    table = pi_form_table(scan_grid=(np.geomspace(0.1, 2.0, 3), np.linspace(0.0, 1100.0, 45)))  # 925 rad/s in
    assert table["eps_Omega"] == 0.6 and list(table["forms"]) == list(PI_FORMS)
    at = {form: {round(p["Omega_rad_s"]): p for p in r["points"]} for form, r in table["forms"].items()}
    # eps_Omega = 0.6 at 10000 rpm: stable under backward Euler only
    assert (
        at["backward"][1047]["stable"]
        and not at["tustin"][1047]["stable"]
        and not at["forward"][1047]["stable"]
    )
    assert at["backward"][628]["largest_stable_eps_Omega"] == pytest.approx(4.1, abs=0.1)  # reference: 4.19
    for form, points in at.items():
        for p in points.values():
            assert p["stable"] == (p["largest_stable_eps_Omega"] > 0.6), (form, p)
            # alone beside PI the rotor resonator tolerates more than in the complete loop
            assert p["largest_stable_eps_Omega_alone"] > p["largest_stable_eps_Omega"]
    # the envelope with schedule (36) is unstable just above 910 rad/s in every form
    assert not any(r["envelope_stable"] for r in table["forms"].values())


def test_an_unknown_form_is_one_line_and_exit_code_2(capsys, tmp_path):
    assert main(["simulate", "--set", "speed.form=euler", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "speed.form = 'euler' is invalid: expected one of backward, forward, tustin" in err
    assert len(err.strip().splitlines()) == 1
    with pytest.raises(ConfigError, match="current.form"):
        PAPER.replace({"current.form": "Tustin"})


def test_reproduce_report_table_shows_the_computed_numbers():
    from types import SimpleNamespace

    from mprc.studies.reproduction.report import _pi_forms_table

    table = pi_form_table(scan_grid=(np.geomspace(0.1, 2.0, 2), np.linspace(0.0, 1100.0, 5)))
    t = _pi_forms_table(SimpleNamespace(pi_forms=table))
    assert "stable at both rotor speeds under backward" in t.title and "0.6" in t.title
    assert [row[0] for row in t.rows] == list(PI_FORMS)
    for row, r in zip(t.rows, table["forms"].values()):
        for p in r["points"]:
            assert f"{p['largest_stable_eps_Omega']:.3g} ({p['largest_stable_eps_Omega_alone']:.3g})" in row
    assert "| backward |" in t.markdown()
