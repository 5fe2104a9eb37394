"""The resonator bank as data: names, defaults, another motor, and a second built-in servo."""

import re

import numpy as np
import pytest

import mprc
from mprc import RPM, Profile, Scenario
from mprc.analysis.resonators import gain_field, gain_per_field
from mprc.config.bank import bank, default_gain, names
from mprc.config import ConfigError, preset
from mprc.deploy.export_c import design_header
from mprc.analysis.schedule_resolution import choose_schedules

W10000 = 10000 * RPM


def test_the_paper_bank_and_its_derived_names_and_gains():
    cfg = preset("paper")
    assert names(cfg) == ("current_elec_6", "current_elec_12", "speed_mech_60", "speed_ext_1")
    d = {r.name: r for r in bank(cfg)}
    assert d["speed_ext_1"].gain == cfg["mprc.eps_v"] * cfg["mprc.eps_Omega"]  # eq. (24)
    assert d["current_elec_6"].gain == cfg["mprc.eps_i"] and d["speed_mech_60"].gain == cfg["mprc.eps_v"]
    assert [r.low_speed for r in bank(cfg)] == ["fade", "fade", "hold", "none"]
    assert d["current_elec_12"].frequency_rad_s(10, -2.0, 0.0) == 240.0


def test_a_row_without_a_gain_takes_one_rule_in_the_bank_the_design_and_the_export():
    """default_gain names the fields and gives the value; bank(), gain_field and gain_per_field follow it."""
    cfg = preset("corrected").replace(
        {
            "mprc.eps_i": 1200.0,
            "mprc.eps_v": 300.0,
            "mprc.eps_Omega": 0.3,
            "resonator": [
                {"loop": "current", "angle": "external", "order": 2},
                {"loop": "speed", "angle": "external", "order": 1},
                {"loop": "speed", "angle": "mechanical", "order": 60},
                {"loop": "speed", "angle": "mechanical", "order": 30, "gain": 7.0},
            ],
        }
    )
    expected = {  # name: (fields, gain, gain_field, gain per unit of that field)
        "current_ext_2": (("mprc.eps_i",), 1200.0, "mprc.eps_i", 1.0),
        "speed_ext_1": (("mprc.eps_v", "mprc.eps_Omega"), 300.0 * 0.3, "mprc.eps_Omega", 300.0),
        "speed_mech_60": (("mprc.eps_v",), 300.0, "mprc.eps_v", 1.0),
        "speed_mech_30": (None, 7.0, "resonator[4].gain", 1.0),
    }
    for d in bank(cfg):
        fields, gain, field, per_field = expected[d.name]
        if fields is not None:
            assert default_gain(cfg, d.loop, d.angle) == (fields, gain)
        assert (d.gain, gain_field(cfg, d.name), gain_per_field(cfg, d.name)) == (gain, field, per_field)
    comments = re.sub(r"\s*\n\s*\* ", " ", design_header(cfg))  # the header's comments unwrapped
    assert (
        "speed_ext_1: speed loop, order 1 of the external angle; gain eps_v eps_Omega (eq. 24), mprc.eps_v = 300"
        in comments
        and "current_ext_2: current loop, order 2 of the external angle; gain mprc.eps_i = 1200" in comments
    )
    assert "gain resonator[4].gain = 7;" in comments


def test_another_motor_gets_its_cogging_order_cancelled():
    """The issue's report: a 10-pole 12-slot motor (p = 5, Nco = 60) left the 60 rad/s cogging ripple at
    0.9 dB under the fixed 6p omega speed resonator; the bank's speed_mech_60 follows the cogging order."""
    cfg = preset("corrected").replace({"motor.pole_pairs": 5, "motor.slots": 12})
    assert cfg.n_cogging == 60
    runs = {
        on: mprc.simulate(
            cfg,
            Scenario(
                duration_s=2.0,
                rotor_speed=Profile.constant(W10000),
                speed_compensation_on_s=on,
                current_compensation_on_s=on,
            ),
        )
        for on in (np.inf, 0.25)
    }
    amp = {on: r.harmonics("omega_rad_s", [60.0])[0].amplitude for on, r in runs.items()}
    assert 20 * np.log10(amp[0.25] / amp[np.inf]) < -30


@pytest.mark.slow
def test_gimbal_12s10p_case_2_lowers_each_harmonic_by_30_dB():
    """Case 2 (1 rad/s, 10000 rpm) on the second built-in servo: the 60 and 1047 rad/s speed harmonics
    and the 30 rad/s (6th electrical) harmonic of i_d, each against PI (measured 39.2, 34.7 and 40.6 dB
    over t = 2-3 s), and the 30 rad/s speed harmonic that the order-30 speed resonator is for (the
    flux harmonics' current ripple makes 2.6e-4 rad/s of it under PI; 24.9 dB lower with the automatic
    schedules of one BLAS thread, 35.6 dB with a schedule that differed in the last bits of its
    corrections: the least robust of the four)."""
    cfg = preset("gimbal-12s10p")
    assert names(cfg) == (
        "current_elec_6",
        "current_elec_12",
        "speed_mech_30",
        "speed_mech_60",
        "speed_ext_1",
    )
    schedules = choose_schedules(cfg)  # every row "auto": the synthesis, once
    assert all(s.interpolate for s in schedules.values())
    amp = {}
    for on in (np.inf, 0.25):
        r = mprc.simulate(
            cfg,
            Scenario(
                duration_s=3.0,
                rotor_speed=Profile.constant(W10000),
                speed_compensation_on_s=on,
                current_compensation_on_s=on,
                steady_from_s=2.0,
            ),
            schedules,
        )
        assert r.verdict == "settled"
        amp[on] = np.array(
            [h.amplitude for h in r.harmonics("omega_rad_s", [60.0, W10000, 30.0])]
            + [r.harmonics("i_d_A", [30.0])[0].amplitude]
        )
    db = 20 * np.log10(amp[0.25] / amp[np.inf])
    assert np.all(db[[0, 1, 3]] < -30) and db[2] < -20, db
    # with a load torque (the issue expected the 6th electrical harmonic to reach the speed only then;
    # here it is smaller: 7.8e-5 rad/s under PI at 0.5 N m against 2.6e-4 at no load) the order-30
    # speed resonator still takes it down, 24.8 dB, with the same schedules
    loaded = cfg.replace({"gimbal.T_load_Nm": 0.5})
    at30 = [
        mprc.simulate(
            loaded,
            Scenario(
                duration_s=3.0,
                rotor_speed=Profile.constant(W10000),
                speed_compensation_on_s=on,
                current_compensation_on_s=on,
                steady_from_s=2.0,
            ),
            schedules,
        )
        .harmonics("omega_rad_s", [30.0])[0]
        .amplitude
        for on in (np.inf, 0.25)
    ]
    assert 20 * np.log10(at30[1] / at30[0]) < -20, at30


def test_a_bank_row_naming_a_missing_schedule_is_refused_before_anything_runs():
    cfg = preset("corrected").replace({"resonator[3].schedule": "mine"})
    with pytest.raises(ConfigError, match=r"resonator\[3\]\.schedule = 'mine' is invalid"):
        mprc.simulate(cfg)
    with pytest.raises(
        ConfigError, match="unknown configuration key 'mprc.speed_rotor': expected one of mprc.eps_i"
    ):
        preset("corrected").replace({"mprc.speed_rotor": False})


def test_design_warns_of_coincidences_and_of_the_nyquist_frequency():
    from mprc.analysis.design import bank_warnings

    paper = bank_warnings(preset("corrected"))
    assert len(paper) == 1 and paper[0].startswith("speed_mech_60 and speed_ext_1 meet at one frequency")
    rows = list(preset("corrected")["resonator"]) + [{"loop": "speed", "angle": "external", "order": 3}]
    lines = bank_warnings(preset("corrected").replace({"resonator": rows}))
    assert any(
        line.startswith("speed_ext_3 passes the speed loop's Nyquist frequency pi/T = 3142 rad/s")
        for line in lines
    )
    assert any(line.startswith("speed_mech_60 and speed_ext_3 meet") for line in lines)
    # two gimbal-angle resonators of different orders never meet: no warning for 30 and 60 omega
    assert not any(
        "speed_mech_30 and speed_mech_60" in line for line in bank_warnings(preset("gimbal-12s10p"))
    )


@pytest.mark.slow
def test_design_of_another_bank_reports_every_resonator_by_name():
    cfg = preset("gimbal-12s10p")
    result = mprc.design(cfg, scan_grid=(np.array([0.1, 1.0, 2.0]), np.linspace(0.0, 1100.0, 6)))
    summary = result.summary()
    # as a notebook shows it: a one-line repr, a table by resonator, an HTML table with the warnings
    assert repr(result).startswith(
        "<DesignResult discrete, 5 resonators (current_elec_6, "
    ) and "stable over" in repr(result)
    table = result.to_pandas()
    assert list(table.index) == list(names(cfg)) and table.loc["speed_mech_30", "order"] == 30
    assert table.loc["speed_ext_1", "gain_field"] == "mprc.eps_Omega" and table.attrs["stable"] is True
    html = result._repr_html_()
    assert "<table" in html and "speed_mech_30" in html and "meet at one frequency" in html
    assert list(summary["resonators"]) == list(names(cfg))
    for name, r in summary["resonators"].items():
        assert {
            "loop",
            "angle",
            "order",
            "frequency_rad_s",
            "plant_phase_deg",
            "theta_auto_deg",
            "margin_auto_deg",
        } <= set(r)
        assert min(r["margin_auto_deg"]) > 30, name
    assert summary["resonators"]["speed_mech_30"]["frequency_rad_s"][0] == pytest.approx(3.0)
    assert summary["stable"] is True


@pytest.mark.parametrize("loop", ["current", "speed"])
def test_a_held_phasor_decays_with_hold_decay_s_in_either_loop(loop):
    """Below its fade band a holding row keeps its phasor, decaying as exp(-t / mprc.hold_decay_s) at
    its own loop's rate (the twin; tests/test_twin.py holds C to it for random banks)."""
    from mprc.controllers.from_config import controller_params
    from mprc.reference.servo import Servo

    row = {"loop": loop, "angle": "mechanical", "order": 60, "low_speed": "hold", "gain": 100.0}
    cfg = preset("corrected").replace({"resonator": [row], "mprc.hold_decay_s": 5.0})
    servo = Servo(controller_params(cfg))
    servo.enable(True, True)

    def speed_period(omega_rad_s):  # the speed step and its period's current steps, which retune the row
        servo.speed_step(omega_rad_s, omega_rad_s)
        for _ in range(20):
            servo.current_step(0.0, 0.0, 0.0)

    speed_period(0.5)  # tuned at full weight
    speed_period(0.01)  # tuned below the band: held
    entry = servo.entries[0]
    entry.r[0].x, entry.r[0].y = 1.0, 0.0
    for _ in range(1000):  # 1 s below the band, zero error
        speed_period(0.01)
    assert np.hypot(entry.r[0].x, entry.r[0].y) == pytest.approx(np.exp(-1.0 / 5.0), rel=1e-6)


def test_the_checks_the_export_and_the_metadata_see_each_rows_own_schedule(tmp_path, capsys):
    """A row naming a table of its configuration file: the controller runs that table, and so must the
    envelope scan that guards the export (with theta = 3 rad the 60 omega speed resonator makes the
    loop unstable, spectral radius 1.096 at omega 2, Omega 925: the export is refused), the header
    and the run's metadata (they used to fall back to the paper's phase)."""
    from mprc.cli import main
    from mprc.config.schedules import Schedule

    rows = "".join(
        f'[[resonator]]\nloop = "{loop}"\nangle = "{angle}"\norder = {order}\n' + extra
        for loop, angle, order, extra in (
            ("current", "electrical", 6, ""),
            ("current", "electrical", 12, ""),
            ("speed", "mechanical", 60, 'schedule = "mine"\n'),
            ("speed", "external", 1, ""),
        )
    )
    path = tmp_path / "mine.toml"
    path.write_text(
        "[mprc]\neps_Omega = 0.2\n" + rows + "[schedules.mine]\nfrequency_rad_s = [0.0, 500.0]\n"
        "theta_rad = [3.0, 3.0]\n"
    )
    assert main(["export-c", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "unstable" in err.lower() and err.count("\n") == 1
    cfg = preset("corrected").replace({"resonator[3].schedule": "mine"})
    mine = Schedule((0.0,), (0.7,))
    assert ".theta_rad = {MPRC_DESIGN_R(0.7)}" in design_header(cfg, {"mine": mine})
    run = mprc.simulate(cfg, Scenario(duration_s=0.05), {"mine": mine})
    assert list(run.metadata["schedules"]["speed_mech_60"]["theta_rad"]) == [0.7]
    assert list(run.metadata["schedules"]["speed_ext_1"]["frequency_rad_s"]) == [0.0, 382.0, 910.0]
