"""pr, the classical proportional-resonant controller: the bank's resonators with theta = 0 at every speed, a
method of the registry that every command offers."""

import json
import math

import numpy as np

import mprc
from mprc.studies.comparison.compare import compare
from mprc.analysis.method_scan import method_scan
from mprc.cli import main
from mprc.config import preset
from mprc.config.bank import bank
from mprc.config.schedules import Schedule
from mprc.controllers.from_config import controller_params
from mprc.controllers.methods import REGISTRY, names
from mprc.controllers.schedule_choice import paper_schedules
from mprc.sim.scenario import Profile, Scenario
from mprc.units import RPM

CFG = preset("corrected")


def test_pr_runs_the_bank_with_theta_zero_at_every_speed_whatever_the_schedules_given():
    pr = REGISTRY["pr"]
    assert (pr.uses_bank, pr.loops, pr.checks, pr.phase) == (
        True,
        ("current", "speed"),
        ("envelope",),
        "zero",
    )
    assert all("pr" in names(cmd) for cmd in ("simulate", "compare", "design", "export-c"))
    for given in (None, paper_schedules(CFG)):
        p = controller_params(CFG, given, "pr")
        assert p.resonators == bank(CFG) and set(p.schedules) == {d.name for d in bank(CFG)}
        assert all(s == Schedule((0.0,), (0.0,)) for s in p.schedules.values())
    assert any(
        any(t != 0.0 for t in s.theta_rad) for s in controller_params(CFG, method="mprc").schedules.values()
    )


def test_pr_suppresses_at_the_banks_frequencies_where_its_loop_is_stable():
    scan = method_scan(CFG, "pr")
    assert scan["points_unstable"] == 0 and scan["verdict"] in ("stable", "marginal")
    rotor = 10000 * RPM
    base = dict(duration_s=1.5, rotor_speed=Profile.constant(rotor), steady_from_s=1.0)
    runs = {
        m: mprc.simulate(
            CFG, Scenario(**base, method=m, speed_compensation_on_s=0.25, current_compensation_on_s=0.25)
        )
        for m in ("pi", "pr", "mprc")
    }
    amps = {
        m: [h.amplitude for h in r.harmonics("omega_rad_s", [float(CFG.n_cogging), rotor])]
        for m, r in runs.items()
    }
    assert all(r.assessment.verdict == "settled" for r in runs.values())
    for m in ("pr", "mprc"):
        db = [20 * math.log10(a / b) for a, b in zip(amps[m], amps["pi"])]
        assert max(db) < -20.0, (m, db)  # 60 omega, rotor: pr -26.9, -34.1 dB; mprc -37.6, -34.9
    assert not np.array_equal(runs["pr"]["omega_rad_s"], runs["mprc"]["omega_rad_s"])  # its own phases


def test_pr_has_a_row_in_compare_and_a_note_on_its_loop():
    comp = compare(CFG, ("pr",), quick=True, cost=False, robustness_points=0)
    rows = {r["method"]: r for r in comp.rows}
    assert list(rows) == ["pi", "pr"]
    assert rows["pr"]["10000rpm_cogging_dB"] < -20 and rows["pr"]["state_bytes"] == REGISTRY[
        "mprc"
    ].state_bytes(CFG)
    assert any(
        n.startswith("pr: the bank with theta = 0 at every speed") and "frozen-frequency scan" in n
        for n in comp.notes
    )


def test_pr_is_exported_with_zero_phase_tables(tmp_path, capsys):
    assert main(["export-c", "--controller", "pr", "--out", str(tmp_path / "c")]) == 0
    header = (tmp_path / "c" / "mprc_design.h").read_text()
    assert header.count(".theta_rad = {MPRC_DESIGN_R(0.0)}") == len(bank(CFG))
    assert header.count("theta = 0 at every speed (pr: no phase shift)") == len(bank(CFG))
    assert "-1.5707963267948966" not in header  # none of the paper's -pi/2


def test_pr_design_scans_its_loop_with_theta_zero(tmp_path, capsys):
    assert main(["design", "--controller", "pr", "--out", str(tmp_path / "d")]) == 0
    s = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert (s["controller"], s["theta_rad"], s["points"], s["points_unstable"]) == ("pr", 0.0, 450, 0)
    assert "pr over the envelope's 450 points" in capsys.readouterr().out
    # where it is unstable, design says so: exit code 1 and the rotor speeds (the gyro gain ten times larger)
    assert (
        main(["design", "--controller", "pr", "--set", "mprc.eps_Omega=2", "--out", str(tmp_path / "u")]) == 1
    )
    out = capsys.readouterr()
    s = json.loads((tmp_path / "u" / "summary.json").read_text())
    assert (
        s["verdict"] == "unstable"
        and s["points_unstable"] > 0
        and s["unstable_rotor_speeds_rad_s"][1] == 1100.0
    )
    assert "UNSTABLE at" in out.out and "the pr loop is unstable in the envelope" in out.err
