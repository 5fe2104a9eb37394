"""The envelope scan of a method's bank with the phase it runs: for a method of ``phase`` zero
(`mprc.controllers.methods.Method.phase`) theta = 0 at every speed, which `mprc design` and `mprc compare`
report."""

from __future__ import annotations

import numpy as np

from mprc.config import Config
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S
from mprc.controllers.methods import method as registered
from mprc.controllers.schedule_choice import method_schedules

__all__ = ["method_scan", "scan_line"]


def method_scan(
    cfg: Config, method: str, omega_range_rad_s=GIMBAL_RANGE_RAD_S, rotor_range_rad_s=ROTOR_RANGE_RAD_S
) -> dict:
    """The frozen-frequency stability scan (`mprc.analysis.envelope.stability_scan` on
    `mprc.analysis.envelope.default_grid` over the envelope) of ``method``'s loop with the schedules its bank
    runs (`mprc.controllers.schedule_choice.method_schedules`; the rows' own for a scheduled method), as a
    dict: ``controller``, ``envelope``, ``verdict`` (`mprc.analysis.envelope_verdict`), ``stable``,
    ``points``, ``points_unstable``, ``unstable_rotor_speeds_rad_s`` (the lowest and highest rotor speed
    [rad/s] with a point of spectral radius >= 1, None when none) and ``scan`` (its ``as_dict``)."""
    from mprc.analysis.envelope import default_grid, stability_scan
    from mprc.analysis.envelope_verdict import envelope_verdict
    from mprc.analysis.schedule_resolution import choose_schedules

    m = registered(method)
    grid = default_grid(omega_range_rad_s=omega_range_rad_s, rotor_range_rad_s=rotor_range_rad_s)
    scan = stability_scan(cfg, choose_schedules(cfg, method_schedules(cfg, m)), *grid)
    rho = np.asarray(scan.spectral_radius)
    unstable = rho >= 1.0
    rotors = np.asarray(scan.rotor_speeds_rad_s)[np.nonzero(unstable.any(axis=0))[0]]
    return {
        "controller": m.name,
        "envelope": {
            "omega_range_rad_s": list(omega_range_rad_s),
            "rotor_range_rad_s": list(rotor_range_rad_s),
        },
        "verdict": envelope_verdict(cfg, scan).verdict,
        "stable": scan.stable,
        "points": int(rho.size),
        "points_unstable": int(unstable.sum()),
        "unstable_rotor_speeds_rad_s": [float(rotors.min()), float(rotors.max())] if rotors.size else None,
        "scan": scan.as_dict(),
    }


def scan_line(summary: dict) -> str:
    """One line on a `method_scan`: the worst point and where the loop is unstable."""
    w, bad = summary["scan"]["worst"], summary["unstable_rotor_speeds_rad_s"]
    (w_lo, w_hi), (r_lo, r_hi) = (
        summary["envelope"]["omega_range_rad_s"],
        summary["envelope"]["rotor_range_rad_s"],
    )
    where = (
        f"UNSTABLE at {summary['points_unstable']} of {summary['points']} points (Omega {bad[0]:.0f} to "
        f"{bad[1]:.0f} rad/s)"
        if bad
        else summary["verdict"]
    )
    return (
        f"{summary['controller']} over the envelope's {summary['points']} points (omega {w_lo:g}-{w_hi:g}, "
        f"Omega {r_lo:g}-{r_hi:.0f} rad/s): worst spectral radius {w['spectral_radius']:.5f} at omega "
        f"{w['omega_rad_s']:.2f}, Omega {w['Omega_rad_s']:.0f} rad/s; {where}"
    )
