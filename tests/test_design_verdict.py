"""`mprc design`'s envelope verdict (stable, marginal, unstable) and its exit code
(`mprc.analysis.envelope_verdict`)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from mprc.analysis.design import DesignResult
from mprc.analysis.envelope import StabilityScan
from mprc.analysis.envelope_verdict import envelope_verdict
from mprc.cli import main as cli
from mprc.config import preset


def _design_json(capsys, tmp_path, *argv) -> tuple[int, dict, str]:
    code = cli(["design", *argv, "--no-figures", "--json", "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    return code, json.loads(captured.out), captured.err


def test_an_unstable_envelope_exits_1_unless_allowed(tmp_path, capsys):
    """The paper preset's rows run the paper's schedules, unstable at Omega 910-955 rad/s: exit 1."""
    code, summary, err = _design_json(capsys, tmp_path, "--preset", "paper")
    assert code == 1 and "--allow-unstable" in err and "paper (worst rho 1.01153)" in err
    assert summary["verdict"] == "unstable"
    assert summary["verdicts"]["paper"]["verdict"] == "unstable" and summary["verdicts"]["paper"]["judged"]
    assert summary["verdicts"]["auto"]["verdict"] == "stable"
    assert (tmp_path / "out" / "summary.json").exists()  # written before the verdict fails the command
    assert (
        cli(["design", "--preset", "paper", "--no-figures", "--allow-unstable", "--out", str(tmp_path / "b")])
        == 0
    )
    assert "envelope, paper schedules: UNSTABLE" in capsys.readouterr().out


def test_the_corrected_preset_is_stable_and_a_grid_point_near_the_coincidence_marginal(tmp_path, capsys):
    """corrected: the slowest mode's tau is 19.1 s (below the 60 s limit); with --omega-max 2.45 a grid
    point (omega 0.414, Omega 25 rad/s) sits 0.6% from Omega = 60 omega, tau 5170 s: marginal, exit 0."""
    code, summary, _ = _design_json(capsys, tmp_path, "--preset", "corrected")
    assert code == 0 and summary["verdict"] == "stable"
    assert summary["verdicts"]["auto"]["time_constant_s"] == pytest.approx(19.08, abs=0.01)
    assert summary["verdicts"]["auto"]["time_constant_limit_s"] == 60.0
    code, summary, _ = _design_json(capsys, tmp_path, "--preset", "corrected", "--omega-max", "2.45")
    assert code == 0 and summary["verdict"] == "marginal" and summary["stable"] is True
    v = summary["verdicts"]["auto"]
    assert v["time_constant_s"] == pytest.approx(5170, rel=0.01)
    assert v["frequency_rad_s"] == pytest.approx(24.98, abs=0.01)
    assert [m["resonator"] for m in v["meeting"]] == ["speed_ext_1", "speed_mech_60"]
    assert (
        "MARGINAL" in v["message"]
        and "speed_ext_1 (25 rad/s) and speed_mech_60 (24.86 rad/s) meet" in v["message"]
    )
    assert (
        cli(
            [
                "design",
                "--preset",
                "corrected",
                "--omega-max",
                "2.45",
                "--no-figures",
                "--out",
                str(tmp_path / "t"),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "envelope, auto schedules: MARGINAL" in out and "warning: auto schedules MARGINAL" in out
    code, summary, _ = _design_json(
        capsys,
        tmp_path,
        "--preset",
        "corrected",
        "--omega-max",
        "2.45",
        "--set",
        "mprc.marginal_time_constant_s=1e4",
    )
    assert summary["verdict"] == "stable"


def _scan(rho: float, mode: str = "speed_ext_1") -> StabilityScan:
    T = 1e-3
    worst = {
        "omega_rad_s": 1.0,
        "Omega_rad_s": 61.0,
        "spectral_radius": rho,
        "time_constant_s": -T / np.log(rho),
        "frequency_rad_s": 60.6,
        "mode": mode,
    }
    return StabilityScan(np.ones(1), np.ones(1), np.full((1, 1), rho), bool(rho < 1), worst, {})


def test_envelope_verdict_against_the_limit():
    """tau = -T/ln(rho): 60 s is rho = 1 - 1.667e-5 at 1 kHz; the rows within 10% of the mode's frequency
    in its loop meet there (speed_mech_60 at 60 and speed_ext_1 at 61 rad/s; current_elec_6 at 60 does not)."""
    cfg = preset("corrected")
    assert envelope_verdict(cfg, _scan(np.exp(-1e-3 / 59.0))).verdict == "stable"
    marginal = envelope_verdict(cfg, _scan(np.exp(-1e-3 / 61.0)))
    assert marginal.verdict == "marginal" and marginal.time_constant_s == pytest.approx(61.0)
    assert marginal.meeting == (("speed_ext_1", 61.0), ("speed_mech_60", 60.0))
    assert envelope_verdict(cfg, _scan(1.01)).verdict == "unstable"


def test_the_paper_schedules_count_only_when_a_row_runs_them():
    """gimbal-12s10p's rows all run auto: its paper-schedule scan is reported, not judged."""
    scans = {"paper": _scan(1.01), "auto": _scan(0.99)}
    for name, judged in (("gimbal-12s10p", ["auto"]), ("corrected", ["paper", "auto"])):
        result = SimpleNamespace(cfg=preset(name), scans=scans)
        assert DesignResult.judged(result) == judged


def test_export_c_exports_a_marginal_design_and_says_so(tmp_path, capsys):
    """corrected's slowest mode (tau 19.1 s at omega 2, Omega 125 rad/s) against a 10 s limit: exported
    (exit 0) with a warning on stderr and MARGINAL in the header; with the default limit the header says STABLE."""
    out = tmp_path / "c"
    assert (
        cli(
            [
                "export-c",
                "--preset",
                "corrected",
                "--set",
                "mprc.marginal_time_constant_s=10",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "mprc export-c: warning: the design is marginal in its envelope" in err
    assert "speed_ext_1 (125 rad/s) and speed_mech_60 (120 rad/s) meet there" in err
    header = " ".join(line.lstrip(" *") for line in (out / "mprc_design.h").read_text().splitlines())
    assert "Envelope verdict: MARGINAL." in header and "has a time constant of 19.1 s, above" in header
    assert cli(["export-c", "--preset", "corrected", "--out", str(tmp_path / "d")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert "Envelope verdict: STABLE." in (tmp_path / "d" / "mprc_design.h").read_text()


def test_simulate_warns_where_the_scenario_sits_near_a_coincidence():
    """omega 1 rad/s and Omega 61 rad/s, 1.7% from Omega = 60 omega: tau 235 s, marginal; 63 rad/s: stable."""
    from mprc.analysis.scenario_checks import scenario_warnings
    from mprc.sim.scenario import Profile, Scenario

    cfg = preset("corrected")
    near = Scenario(
        duration_s=1.0,
        rotor_speed=Profile.constant(61.0),
        speed_compensation_on_s=0.0,
        current_compensation_on_s=0.0,
    )
    (line,) = scenario_warnings(cfg, near, None, True)
    assert line.startswith("the loop is marginal at the scenario's speeds") and "235 s" in line
    assert "speed_ext_1 (61 rad/s) and speed_mech_60 (60 rad/s) meet there" in line
    apart = Scenario(
        duration_s=1.0,
        rotor_speed=Profile.constant(63.0),
        speed_compensation_on_s=0.0,
        current_compensation_on_s=0.0,
    )
    assert scenario_warnings(cfg, apart, None, True) == []
