"""The verdict of a run: settled, limit cycle, diverging, diverged; from the run, whatever is recorded."""

import dataclasses
import json

import numpy as np
import pytest

import mprc
from mprc.cli import main
from mprc.analysis.scenario_checks import scenario_warnings
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.config.schedules import DesignRecord, save_schedules
from mprc.sim.verdict import GROWTH, Windows, assess

ON = dict(speed_compensation_on_s=0.25, current_compensation_on_s=0.25)
CASE2 = Scenario(duration_s=1.0, rotor_speed=Profile.constant(10000 * RPM), **ON)
#: the paper's eps_Omega = 0.6 with schedule (36) just above its switch to +pi/2 at 910 rad/s
PAPER_UNSTABLE = Scenario(
    duration_s=2.0,
    speed_ref=Profile.constant(2.0),
    rotor_speed=Profile.constant(8900 * RPM),
    speed_compensation_on_s=0.0,
    current_compensation_on_s=0.0,
)
NO_LIMITS = {"inverter.limit": False, "speed.i_q_max_A": 1e4}


def _windows(error_pp, voltage=0.0, current=0.0, span=0.0, width_s=0.05):
    n = len(error_pp)
    t0 = np.arange(n) * width_s
    pp = np.asarray(error_pp, dtype=float)
    full = np.full(n, 1.0)
    return Windows(t0, t0 + width_s, -pp / 2, pp / 2, voltage * full, current * full, span * full)


def test_assess_on_windows_with_known_answers():
    """The decision itself, on windows whose answer is known (and the first rule each misses)."""
    flat = _windows([0.01] * 40)
    assert assess(flat, 1.0, True, 2.0).verdict == "settled"
    grow = _windows(0.01 * np.exp(np.linspace(0, 3, 40)))  # e^3 = 20 times over the run
    assert assess(grow, 1.0, True, 2.0).verdict == "diverging"
    assert assess(_windows(0.01 * np.exp(np.linspace(0, 0.5, 40))), 1.0, True, 2.0).verdict == "settled"
    # growing by 3 while the inputs vary is a ripple that follows the speeds, not a divergence
    assert (
        assess(_windows(0.01 * np.exp(np.linspace(0, 1.1, 40)), span=0.1), 1.0, True, 2.0).verdict
        == "settled"
    )
    held = _windows([0.3] * 40, current=0.05)
    stops = _windows([0.3] * 40, current=0.05)
    stops.current_limited[-1] = 0.0  # the last window unlimited: the run of limited windows still starts at 0
    assert "p-p from t = 0 s" in assess(stops, 1.0, True, 2.0).message
    v = assess(held, 1.0, True, 2.0)
    assert (
        v.verdict == "limit_cycle"
        and "current limit" in v.message
        and v.saturated_fraction["current"] == pytest.approx(0.05)
    )
    # the voltage limit touched briefly (the 1 kHz steps of i_q_ref) is not a limit cycle; held is
    assert assess(_windows([0.04] * 40, voltage=0.02), 1.0, True, 2.0).verdict == "settled"
    assert assess(_windows([0.04] * 40, voltage=0.3), 1.0, True, 2.0).verdict == "limit_cycle"
    # larger than under PI alone, before the resonators switched on at 0.25 s
    worse = _windows([0.01] * 5 + [GROWTH * 0.011] * 35)
    assert assess(worse, 1.0, True, 2.0, compensation_on_s=0.25).verdict == "limit_cycle"
    assert assess(worse, 1.0, True, 2.0).verdict == "settled"
    assert assess(flat, 1.0, False, 1.3).verdict == "diverged"


def test_case2_settles_without_limits():
    r = mprc.simulate("corrected", CASE2)
    assert r.verdict == "settled"
    assert r.saturated_fraction == {"voltage": 0.0, "current": 0.0}
    assert r.summary([60.0])["verdict"] == "settled"


def test_paper_gains_limit_cycle_above_910_rad_s():
    r = mprc.simulate("paper", PAPER_UNSTABLE)
    a = r.assessment
    assert a.verdict == "limit_cycle" and a.error_pp_rad_s > 0.2  # measured 0.35 rad/s p-p
    assert "limit cycle" in a.message and "p-p from t =" in a.message
    assert a.saturated_fraction["current"] > 0.01
    assert mprc.simulate("corrected", PAPER_UNSTABLE).verdict == "settled"  # eps_Omega 0.2 there


def test_unstable_pi_loop_is_a_limit_cycle():
    """One whole speed period of delay makes the paper's PI loop unstable (docs/model.md)."""
    cfg = mprc.preset("corrected")
    assert (
        mprc.simulate(cfg.replace({"sampling.speed_delay_ticks": 20}), Scenario(duration_s=1.0)).verdict
        == "limit_cycle"
    )
    assert mprc.simulate(cfg, Scenario(duration_s=1.0)).verdict == "settled"


def test_without_limits_an_unstable_gain_is_caught():
    cfg = mprc.preset("corrected").replace(NO_LIMITS)
    sc = Scenario(duration_s=2.0, rotor_speed=Profile.constant(10000 * RPM), **ON)
    # eps_Omega 0.9 is just above the largest stable 0.89 at 1047 rad/s: hundreds of rad/s p-p
    assert (
        mprc.simulate(cfg.replace({"mprc.eps_Omega": 0.9}), sc).verdict == "diverging"
    )  # still growing at 2 s
    assert mprc.simulate(cfg, sc).verdict == "settled"
    r = mprc.simulate(cfg.replace({"mprc.eps_Omega": 1000.0}), sc)
    assert r.verdict == "diverged" and not r.completed and "stopped being finite" in r.assessment.message


def test_verdict_does_not_depend_on_what_is_recorded():
    a = mprc.simulate("paper", PAPER_UNSTABLE)
    b = mprc.simulate("paper", Scenario(**{**PAPER_UNSTABLE.__dict__, "record_every": 37}))
    assert a.assessment == b.assessment


def test_cli_exit_code_follows_the_verdict(tmp_path, capsys, no_figure):
    argv = [
        "simulate",
        "--preset",
        "paper",
        "--controller",
        "mprc",
        "--speed",
        "2",
        "--rotor-rpm",
        "8900",
        "--duration",
        "2",
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == 1
    err = capsys.readouterr().err
    line = [x for x in err.splitlines() if "did not settle" in x]
    assert len(line) == 1 and "limit cycle" in line[0]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["verdict"] == "limit_cycle" and summary["saturated_fraction"]["current"] > 0.01
    assert any("unstable at the scenario's speeds" in w for w in summary["warnings"])
    assert main(argv + ["--allow-unsettled"]) == 0
    assert main(["simulate", "--duration", "0.5", "--out", str(tmp_path)]) == 0  # the default preset settles


def test_warnings_where_the_scenario_leaves_the_design():
    cfg = mprc.preset("corrected")
    inside = Scenario(duration_s=1.0, rotor_speed=Profile.constant(10000 * RPM), **ON)
    assert scenario_warnings(cfg, inside, None, True) == []
    fast = Scenario(duration_s=1.0, rotor_speed=Profile.constant(20000 * RPM), **ON)
    outside, saturates = scenario_warnings(cfg, fast, None, True)
    assert "2094.4 rad/s (20000 rpm), outside the 0-1100 rad/s" in outside
    assert "V against V_dc/sqrt(3) = 16.2 V: it will saturate" in saturates
    record = DesignRecord((0.1, 2.0), (0.0, 2200.0), True, 0.999, True)  # a design made for 21000 rpm
    (saturates,) = scenario_warnings(cfg, fast, None, True, record)
    assert "it will saturate" in saturates
    assert (
        "unstable in its own envelope"
        in scenario_warnings(
            cfg, inside, None, True, DesignRecord((0.1, 2.0), (0.0, 1100.0), False, 1.01, False)
        )[0]
    )
    alias = Scenario(duration_s=1.0, speed_ref=Profile.sinusoid(1.0, 3000.0))
    (w,) = scenario_warnings(cfg, alias, None, False)
    assert "3000 Hz sine is above the speed loop's Nyquist frequency 500 Hz" in w
    assert (
        scenario_warnings(cfg, Scenario(duration_s=1.0, speed_ref=Profile.sinusoid(1.0, 3.0)), None, False)
        == []
    )


def test_simulate_reads_the_envelope_of_a_saved_design(tmp_path, capsys, no_figure):
    """A schedule file from `mprc design --save-schedules` carries its envelope to `mprc simulate`."""
    path = tmp_path / "s.toml"
    save_schedules({}, path, DesignRecord((0.1, 2.0), (0.0, 500.0), True, 0.99, False))
    assert (
        main(
            [
                "simulate",
                "--controller",
                "mprc",
                "--schedule",
                str(path),
                "--rotor-rpm",
                "6000",
                "--duration",
                "0.6",
                "--on",
                "0.1",
                "--out",
                str(tmp_path / "run"),
            ]
        )
        == 0
    )
    assert "outside the 0-500 rad/s the schedules were designed for" in capsys.readouterr().err


def test_a_result_shows_itself_in_one_line_and_as_a_table():
    """A bare `result` at the end of a notebook cell: what ran and the verdict, not the arrays."""
    r = mprc.simulate("corrected", CASE2)
    text = repr(r)
    assert text.startswith("<Result 1 s (20000 ticks, 20000 recorded), MPRC+PI from 0.25 s, double: settled")
    assert len(text) < 200 and "array" not in text
    assert "<table>" in r._repr_html_() and "settled" in r._repr_html_()
    assert mprc.RPM == pytest.approx(2 * 3.141592653589793 / 60) and mprc.Result is type(r)


def test_the_windows_are_the_statistics_of_the_recorded_ticks_whatever_the_windows_per_call(monkeypatch):
    """Each window's statistics (computed in C, several windows per kernel call) are those of its
    ticks in the records: the times, the error range, the inputs' span, and the limited shares
    (a speed sample at i_q_max; a tick whose voltage, applied one PWM period later, is on the
    circle V_dc/sqrt(3)); a run in calls of one window gives the same bits. The run saturates both
    limits, varies its reference and ends inside a window."""
    import math

    import mprc.sim.kernel as kernel
    from mprc.sim.binding import CHANNELS

    cfg = mprc.preset("corrected").replace({"speed.i_q_max_A": 0.3})
    sc = Scenario(
        duration_s=1.23, speed_ref=Profile.sinusoid(1.0, 3.0), rotor_speed=Profile.constant(10000 * RPM), **ON
    )
    run = kernel.run_kernel(cfg, sc)
    rec = dict(zip([c[0] for c in CHANNELS], run.data))
    m, width = cfg.speed_divider, kernel.WINDOW_SPEED_PERIODS * cfg.speed_divider
    assert cfg["inverter.delay_periods"] == 1 and run.ticks_run == 24600 and len(run.windows) == 25
    w = run.windows
    v_max = cfg["inverter.V_dc_V"] / math.sqrt(3)
    on_circle = np.hypot(rec["u_d_V"], rec["u_q_V"]) >= v_max * (1 - 1e-12)  # applied at k: computed at k - 1
    for i in range(len(w)):
        a, b = i * width, min(run.ticks_run, (i + 1) * width)
        err, ref, rotor = (
            (rec["omega_rad_s"] - rec["omega_ref_rad_s"])[a:b],
            rec["omega_ref_rad_s"][a:b],
            rec["rotor_speed_rad_s"][a:b],
        )
        assert (w.t_start_s[i], w.t_end_s[i]) == (rec["t_s"][a], rec["t_s"][b - 1])
        assert (w.error_min_rad_s[i], w.error_max_rad_s[i]) == (err.min(), err.max())
        assert w.inputs_span[i] == np.ptp(ref) + np.ptp(rotor)
        samples = np.arange(a, b, m)
        assert w.current_limited[i] == np.count_nonzero(np.abs(rec["i_q_ref_A"][samples]) == 0.3) / len(
            samples
        )
        if b < run.ticks_run:
            assert w.voltage_limited[i] == np.count_nonzero(on_circle[a + 1 : b + 1]) / (b - a)
    assert 0 < w.current_limited.min() and w.current_limited.max() == 1.0 and w.voltage_limited.max() > 0
    assert w.inputs_span.max() > 0.5
    monkeypatch.setattr(kernel, "WINDOWS_PER_CALL", 1)
    one = kernel.run_kernel(cfg, sc)
    np.testing.assert_array_equal(one.data, run.data)
    for field in (f.name for f in dataclasses.fields(Windows)):
        np.testing.assert_array_equal(getattr(one.windows, field), getattr(w, field), err_msg=field)


@pytest.mark.parametrize("controller", ["mprc", "ff+mprc"])
def test_every_method_that_runs_the_bank_gets_its_warnings(controller, tmp_path, capsys, no_figure):
    """The paper's gains at 2 rad/s, 8900 rpm: the frozen-frequency analysis finds the loop unstable,
    with the table beside the bank as without it (a table of zeros: the same loop)."""
    assert (
        main(
            [
                "simulate",
                "--preset",
                "paper",
                "--controller",
                controller,
                "--set",
                "ff.table_A=[0,0,0,0]",
                "--speed",
                "2",
                "--rotor-rpm",
                "8900",
                "--duration",
                "0.2",
                "--allow-unsettled",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    (warning,) = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert "unstable at the scenario's speeds" in warning
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["warnings"] == [warning.removeprefix("mprc simulate: warning: ")]
    assert summary["verdict"] == "limit_cycle"


def test_a_schedule_file_without_a_row_is_warned_about_and_each_rows_source_recorded(
    tmp_path, capsys, no_figure
):
    path = tmp_path / "s.toml"
    save_schedules({"current_elec_6": mprc.config.schedules.paper_schedule("current_elec_6")}, path)
    run = ["simulate", "--controller", "mprc", "--duration", "0.3", "--out", str(tmp_path / "run")]
    assert main(run + ["--schedule", str(path)]) == 0
    warning = (
        f"the schedule file {path} has no [schedules.<name>] table for current_elec_12, speed_mech_60, "
        f"speed_ext_1: they run their rows' own (paper)"
    )
    assert f"warning: {warning}" in capsys.readouterr().err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["warnings"] == [warning]
    assert summary["schedule_sources"] == {
        "current_elec_6": "schedule file s.toml",
        "current_elec_12": "paper (its row's)",
        "speed_mech_60": "paper (its row's)",
        "speed_ext_1": "paper (its row's)",
    }
    assert main(run + ["--schedule", "paper"]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["warnings"] == [] and set(summary["schedule_sources"].values()) == {
        "the paper's schedules (34)-(36)"
    }
