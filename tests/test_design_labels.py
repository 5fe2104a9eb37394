"""The stability map's coincidence lines and `mprc params`' descriptions follow the configured motor and
bank, not the paper's: a p = 4, 9-slot motor (Nco = lcm(8, 9) = 72) with its own disturbance rows and a
speed bank at 6 p omega = 24 omega, 72 omega and Omega."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from mprc.analysis.design_figures import _coincidence_lines, stability_map_figure
from mprc.analysis.envelope import StabilityScan
from mprc.analysis.envelope_verdict import envelope_verdict
from mprc.cli import main as cli
from mprc.config import load_config, preset

MOTOR = """
[motor]
pole_pairs = 4
slots = 9

[[cogging]]
n = 1
T_Nm = 0.4

[[cogging]]
n = 2
T_Nm = 0.1

[[flux]]
order = 6
psi_d_Wb = 1e-3
psi_q_Wb = 1e-3

[[load]]
order = 2
T_Nm = 0.05
""" + "".join(
    f'\n[[resonator]]\nloop = "{loop}"\nangle = "{angle}"\norder = {order}\n'
    for loop, angle, order in (
        ("speed", "electrical", 6),
        ("speed", "mechanical", 72),
        ("speed", "external", 1),
        ("current", "electrical", 6),
    )
)


def _config(tmp_path):
    path = tmp_path / "p4.toml"
    path.write_text(MOTOR)
    return path


def test_the_stability_map_draws_the_configured_coincidences(tmp_path):
    cfg = load_config(_config(tmp_path))
    assert cfg.n_cogging == 72
    assert [text for _, text in _coincidence_lines(cfg)] == [
        "$\\Omega$ = 24$\\omega$",
        "$\\Omega$ = 72$\\omega$",
    ]
    assert [text for _, text in _coincidence_lines(preset("paper"))] == ["$\\Omega$ = 60$\\omega$"]
    worst = {
        "omega_rad_s": 1.0,
        "Omega_rad_s": 500.0,
        "spectral_radius": 0.99,
        "time_constant_s": 0.1,
        "frequency_rad_s": 500.0,
        "mode": "PI",
        "margin": 0.01,
    }
    scan = StabilityScan(
        np.geomspace(0.1, 2, 3), np.linspace(0, 1100, 4), np.full((3, 4), 0.99), True, worst, worst
    )
    result = SimpleNamespace(
        cfg=cfg,
        scans={"paper": scan},
        limits=SimpleNamespace(saturates=np.zeros((1, 1), bool)),
        verdicts=lambda: {"paper": envelope_verdict(cfg, scan)},
    )
    ax = stability_map_figure(result).axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend == ["$\\Omega$ = 24$\\omega$", "$\\Omega$ = 72$\\omega$"]
    assert "away from $\\Omega$ = 24$\\omega$, $\\Omega$ = 72$\\omega$" in ax.get_title()
    assert "6p" not in ax.get_title() and "STABLE" in ax.get_title()


def test_params_describes_the_users_disturbance_rows(tmp_path, capsys):
    assert cli(["params", "--config", str(_config(tmp_path))]) == 0
    lines = [
        line
        for line in capsys.readouterr().out.splitlines()
        if line.split()[0] in ("cogging", "flux", "load", "rotor_torque", "rotor.JrAr_kgm2")
    ]
    assert len(lines) == 5
    for line in lines:
        for paper in ("calibrat", "paper", "Table", "60 omega", "assumed 1%"):
            assert paper not in line, (paper, line)
    assert "at n Nco omega" in lines[0] and "at k p omega" in lines[1]
