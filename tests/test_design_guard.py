"""The guards at a design's edges: its envelope and verdict recorded, saturation predicted, export-c refusing.

- `mprc.analysis.saturation`: the voltage MPRC+PI needs at 10000 rpm (1 rad/s, corrected preset,
  28 V bus) is the simulator's peak |u_dq| within 1% (the speed-rate images of iq_ref's staircase
  are a third of it: the phasor means alone give 10 V against the simulated 14.9 V), below
  V_dc/sqrt(3); at 20000 rpm it is far above it, and the simulator does saturate there;
- ``mprc design --omega-max --rotor-rpm-max``: each stage reported, the envelope and the verdict in the JSON and in the saved
  schedule file's ``[design]`` table, read back by `load_design_record`, ignored by
  `load_schedules` and `load_config`;
- ``mprc export-c``: exit 2 and one line naming the worst point for a design unstable in its
  envelope, nothing written; with ``--allow-unstable`` a header that says UNSTABLE; the
  verdict, envelope and worst spectral radius in the header of a stable one.
"""

import argparse
import json
import math
import sys

import numpy as np
import pytest

import mprc
from mprc.analysis.saturation import needed_peaks
from mprc.cli import main as cli
from mprc.config import load_config, preset
from mprc.controllers.from_config import v_max_V
from mprc.units import RPM
from mprc.sim.scenario import Profile, Scenario
from mprc.config.schedules import (
    DesignRecord,
    load_design_record,
    load_schedules,
    paper_schedule,
    save_schedules,
)
from mprc.config.bank import names

RESONATORS = names(preset("paper"))

#: predicted against simulated peak |u_dq| at 1 rad/s, 10000 rpm: measured 14.90 V against 14.87 V
VOLTAGE_TOL = 0.01


@pytest.fixture(scope="module")
def corrected():
    return preset("corrected")


def _peak_voltage_V(cfg, rotor_rpm: float) -> np.ndarray:
    run = mprc.simulate(
        cfg,
        Scenario(
            duration_s=1.5,
            rotor_speed=Profile.constant(rotor_rpm * RPM),
            speed_compensation_on_s=0.25,
            current_compensation_on_s=0.25,
        ),
    )
    steady = run["t_s"] >= 1.0
    return float(np.hypot(run["u_d_V"][steady], run["u_q_V"][steady]).max())


def test_voltage_need_at_10000_rpm_is_the_simulated_peak_and_fits(corrected):
    voltage, current = needed_peaks(corrected, 1.0, 10000 * RPM)
    simulated = _peak_voltage_V(corrected, 10000)
    assert voltage == pytest.approx(simulated, rel=VOLTAGE_TOL)
    assert voltage < v_max_V(corrected) and current < corrected["speed.i_q_max_A"]


def test_20000_rpm_on_the_28_V_bus_saturates_in_the_prediction_and_in_the_simulator(corrected):
    voltage, _ = needed_peaks(corrected, 1.0, 20000 * RPM)
    assert voltage > 2 * v_max_V(corrected)
    assert _peak_voltage_V(corrected, 20000) == pytest.approx(
        v_max_V(corrected), rel=1e-9
    )  # held at the limit
    # a 100 V bus holds it
    assert needed_peaks(corrected.replace({"inverter.V_dc_V": 100.0}), 1.0, 20000 * RPM)[
        0
    ] < 100.0 / math.sqrt(3)


def test_design_records_envelope_verdict_and_saturation(tmp_path, capsys, monkeypatch):
    import mprc.analysis.design as analysis
    from mprc.analysis.design import STAGES

    seen, design = [], analysis.design

    def recorded(*args, progress=None, **kw):  # the stages design reports, as the command's bar sees them
        return design(*args, progress=lambda stage: (seen.append(stage), progress and progress(stage)), **kw)

    monkeypatch.setattr(analysis, "design", recorded)
    saved = tmp_path / "auto.toml"
    assert (
        cli(
            [
                "design",
                "--preset",
                "corrected",
                "--omega-max",
                "1",
                "--rotor-rpm-max",
                "20000",
                "--no-figures",
                "--json",
                "--out",
                str(tmp_path / "out"),
                "--save-schedules",
                str(saved),
            ]
        )
        == 0
    )
    assert seen == list(STAGES)
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # nothing but the JSON on stdout
    assert "designing" not in captured.err  # no progress bar when stderr is not a terminal
    env = summary["envelope"]
    assert env["omega_range_rad_s"] == [0.1, 1.0]
    assert env["rotor_range_rad_s"] == pytest.approx([0.0, 20000 * RPM])
    # the tables and the scan cover the envelope (the default one: tests/test_design.py's command)
    assert summary["resonators"]["speed_ext_1"]["frequency_rad_s"][-1] == pytest.approx(20000 * RPM)
    assert summary["resonators"]["speed_mech_60"]["frequency_rad_s"][-1] == pytest.approx(60 * 1.0)
    assert summary["scan"]["omega_rad_s"][-1] == pytest.approx(1.0)
    assert (
        env["stable"] == summary["stable"]
        and env["worst_spectral_radius"] == summary["worst"]["spectral_radius"]
    )
    sat = summary["saturation"]
    assert summary["saturates"] is True and env["saturates"] is True
    at = np.array(sat["saturates_at"])
    Omega = np.array(sat["Omega_rad_s"])
    assert Omega[-1] == pytest.approx(20000 * RPM) and at[:, -1].all()  # 20000 rpm saturates at every omega
    assert not at[:, Omega < 9000 * RPM].any()  # up to 9000 rpm nowhere
    assert sat["points_saturating"] == np.count_nonzero(at) and sat["saturates"] == env["saturates"] == bool(
        at.any()
    )
    assert np.array(summary["scan"]["Omega_rad_s"])[-1] == pytest.approx(20000 * RPM)
    # the schedule file carries the same record, and every reader of the file accepts it
    record = load_design_record(saved)
    assert record == DesignRecord(
        (0.1, 1.0), tuple(env["rotor_range_rad_s"]), env["stable"], env["worst_spectral_radius"], True
    )
    assert set(load_schedules(saved, preset("corrected"))) == set(RESONATORS)
    config = tmp_path / "with_design.toml"
    config.write_text(saved.read_text() + "\n[mprc]\neps_Omega = 0.2\n")
    assert load_config(config)["mprc.eps_Omega"] == 0.2
    assert load_design_record(config) == record


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--omega-max", "0.05"], "--omega-max 0.05 is invalid"),
        (["--omega-max", "60"], "--omega-max 60 is invalid"),
        (["--rotor-rpm-max", "40000"], "--rotor-rpm-max 40000 is invalid"),
        (["--rotor-rpm-max", "nan"], "--rotor-rpm-max nan is invalid"),
    ],
)
def test_design_bad_envelope_is_one_line_and_exit_code_2(tmp_path, capsys, argv, message):
    assert cli(["design", "--preset", "corrected", "--out", str(tmp_path / "out"), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("controller", ["pr", "rc"])
@pytest.mark.parametrize(
    "option, value",
    [
        ("--save-schedules", "pr.toml"),
        ("--segments", "3"),
        ("--model", "continuous"),
        ("--model", "discrete"),
    ],
)
def test_design_refuses_the_schedule_options_for_a_method_without_designed_schedules(
    tmp_path, capsys, controller, option, value
):
    """pr (theta = 0) and rc (no bank) have no phase schedules to design: --save-schedules, --segments
    and --model would be ignored, so they are refused before any work, nothing written."""
    if option == "--save-schedules":
        value = str(tmp_path / value)
    argv = ["design", "--preset", "corrected", "--controller", controller, option, value]
    assert cli([*argv, "--no-figures", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert f"{option} = " in err and f"with --controller {controller}:" in err
    assert "expected only with --controller mprc" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("omega_range", ["[2.0, 0.1]", "[0.0, 2.0]"])
def test_design_record_absent_or_malformed(tmp_path, capsys, omega_range):
    plain = tmp_path / "plain.toml"
    save_schedules({"speed_mech_60": paper_schedule("speed_mech_60")}, plain)
    assert load_design_record(plain) is None
    bad = tmp_path / "bad.toml"
    bad.write_text(
        plain.read_text() + f"\n[design]\nomega_range_rad_s = {omega_range}\nrotor_range_rad_s = [0.0, 1.0]\n"
        "stable = true\nworst_spectral_radius = 0.9\nsaturates = false\n"
    )
    assert (
        cli(["export-c", "--preset", "corrected", "--schedule", str(bad), "--out", str(tmp_path / "out")])
        == 2
    )
    err = capsys.readouterr().err
    assert f"omega_range_rad_s = {omega_range} is invalid" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_export_c_refuses_an_unstable_design_and_names_its_worst_point(tmp_path, capsys):
    out = tmp_path / "out"
    # the paper's eps_Omega = 0.6 with schedule (36): unstable for Omega from 910 to about 955 rad/s
    assert cli(["export-c", "--preset", "paper", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "unstable in its envelope" in err
    assert "spectral radius 1.0" in err and "omega 2 rad/s" in err and "Omega 925 rad/s" in err
    assert "--allow-unstable" in err and not out.exists()
    assert cli(["export-c", "--preset", "paper", "--allow-unstable", "--out", str(out)]) == 0
    header = (out / "mprc_design.h").read_text()
    assert " * !!! UNSTABLE DESIGN, exported with --allow-unstable" in header
    assert "Omega 925 rad/s" in _comment_text(header)
    assert "#define MPRC_DESIGN_ENVELOPE_STABLE 0" in header


def test_export_c_writes_verdict_envelope_and_worst_margin_of_a_stable_design(tmp_path):
    assert cli(["export-c", "--preset", "corrected", "--out", str(tmp_path)]) == 0
    header = (tmp_path / "mprc_design.h").read_text()
    assert "Envelope verdict: STABLE" in header and "UNSTABLE DESIGN" not in header
    assert "#define MPRC_DESIGN_ENVELOPE_STABLE 1" in header
    assert "the envelope |omega| 0.1-2 rad/s x Omega 0-1100 rad/s" in _comment_text(header)
    assert all(len(line) <= 100 for line in header.split(" */\n#ifndef")[0].splitlines())
    rho = float(header.split("#define MPRC_DESIGN_WORST_SPECTRAL_RADIUS ")[1].split()[0])
    assert 0.99 < rho < 1.0
    assert "#define MPRC_DESIGN_ENVELOPE_ROTOR_MAX_RAD_S 1100.0" in header


def test_export_c_checks_the_envelope_the_schedule_file_records(tmp_path, corrected):
    """The file's [design] envelope is the one scanned (a wider one than the default here) and its
    saturation verdict is written."""
    path = tmp_path / "wide.toml"
    record = DesignRecord((0.1, 1.0), (0.0, 15000 * RPM), True, 0.9999, True)
    save_schedules({name: paper_schedule(name) for name in RESONATORS}, path, record)
    out = tmp_path / "out"
    assert cli(["export-c", "--preset", "corrected", "--schedule", str(path), "--out", str(out)]) == 0
    header = (out / "mprc_design.h").read_text()
    assert f"#define MPRC_DESIGN_ENVELOPE_ROTOR_MAX_RAD_S {15000 * RPM!r}" in header
    assert "#define MPRC_DESIGN_ENVELOPE_OMEGA_MAX_RAD_S 1.0" in header
    assert "Saturation: PREDICTED by mprc design" in _comment_text(header)


def _comment_text(header: str) -> str:
    """The header's first comment as one line of text."""
    return " ".join(line.lstrip(" *!") for line in header.split(" */\n#ifndef")[0].splitlines())


def test_progress_bar_only_on_a_terminal_and_never_with_json(monkeypatch, capsys):
    from mprc.analysis.design import STAGES
    from mprc.cli import design as command

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    bar = command._progress_bar(argparse.Namespace(json=False))
    assert bar is not None and bar.total == len(STAGES)
    bar.update()
    bar.close()
    captured = capsys.readouterr()
    assert "designing" in captured.err and captured.out == ""
    assert command._progress_bar(argparse.Namespace(json=True)) is None
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    assert command._progress_bar(argparse.Namespace(json=False)) is None
