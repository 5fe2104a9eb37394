"""Figures of the paper's section 4 (Figures 9-12) and of the realistic-sensor run, as PNG files."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from mprc.cases import CaseRun  # noqa: E402

__all__ = ["fig9_case1", "fig_speed_cases", "fig12_case4", "fig_realistic"]

DPI = 100


def _switch(ax, t_on: float) -> None:
    ax.axvline(t_on, color="k", lw=0.8, ls=":")
    ax.annotate("MPRC on", (t_on, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -12),
                textcoords="offset points", fontsize=8)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def fig9_case1(run: CaseRun, path: Path, t_on: float = 0.25, span_s: float = 0.6) -> Path:
    """Figure 9: i_d, i_q and i_q_ref, speed; current MPRC switched on at t_on."""
    r = run.mprc
    m = r.t_s <= span_s
    t = r.t_s[m]
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(t, 1e3 * r["i_d_A"][m], lw=0.8)
    axes[0].set_ylabel("i_d [mA]")
    axes[1].plot(t, r["i_q_ref_A"][m], lw=0.8, label="i_q_ref")
    axes[1].plot(t, r["i_q_A"][m], lw=0.8, label="i_q")
    axes[1].plot(t, 10 * (r["i_q_ref_A"][m] - r["i_q_A"][m]), lw=0.8, label="10 x (i_q_ref - i_q)")
    axes[1].set_ylabel("current [A]")
    axes[1].legend(fontsize=8, loc="upper right")
    axes[2].plot(t, r["omega_rad_s"][m], lw=0.8)
    axes[2].set_ylabel("speed [rad/s]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        _switch(ax, t_on)
    fig.suptitle("Case 1: 1 rad/s, rotor at rest; current PI, then current MPRC+PI")
    return _save(fig, path)


def fig_speed_cases(runs: list[CaseRun], path: Path, title: str, t_on: float = 0.25, span_s: float = 1.0) -> Path:
    """Figures 10 and 11: the true speed at each rotor speed, MPRC+PI switched on at t_on."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 3 * len(runs)), sharex=True, squeeze=False)
    for ax, run in zip(axes[:, 0], runs):
        r = run.mprc
        m = r.t_s <= span_s
        ax.plot(r.t_s[m], r["omega_rad_s"][m], lw=0.7, label="omega (true)")
        ax.plot(r.t_s[m], r["omega_meas_rad_s"][m], lw=0.6, alpha=0.6, label="omega (measured, 1 kHz)")
        ax.set_ylabel("speed [rad/s]")
        ax.set_title(f"rotor {run.extra['rotor_rpm']:g} rpm", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
        _switch(ax, t_on)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title)
    return _save(fig, path)


def fig12_case4(run: CaseRun, path: Path, t_on: float = 0.5) -> Path:
    """Figure 12: the 3 Hz reference and the speed, and the tracking error, MPRC+PI from t_on."""
    r = run.mprc
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a.plot(r.t_s, r["omega_ref_rad_s"], "k--", lw=0.8, label="omega_ref")
    a.plot(r.t_s, r["omega_rad_s"], lw=0.7, label="omega (true)")
    a.set_ylabel("speed [rad/s]")
    a.legend(fontsize=8, loc="upper right")
    b.plot(run.pi.t_s, run.pi["omega_rad_s"] - run.pi["omega_ref_rad_s"], lw=0.6, alpha=0.6, label="PI only")
    b.plot(r.t_s, r["omega_rad_s"] - r["omega_ref_rad_s"], lw=0.7, label="MPRC+PI from 0.5 s")
    b.set_ylabel("error [rad/s]")
    b.set_xlabel("t [s]")
    b.legend(fontsize=8, loc="upper right")
    for ax in (a, b):
        ax.grid(alpha=0.3)
        _switch(ax, t_on)
    fig.suptitle("Case 4: omega_ref = sin(2 pi 3 t) rad/s, rotor 10000 rpm")
    return _save(fig, path)


def fig_realistic(ideal: CaseRun, realistic: CaseRun, path: Path, t_on: float = 0.25, span_s: float = 1.0) -> Path:
    """The case 2 run at 10000 rpm with ideal and with realistic sensors."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True, sharey=True)
    for ax, run, label in zip(axes, (ideal, realistic), ("ideal sensors", "realistic sensors")):
        r = run.mprc
        m = r.t_s <= span_s
        ax.plot(r.t_s[m], r["omega_rad_s"][m], lw=0.7, label="omega (true)")
        ax.plot(r.t_s[m], r["omega_meas_rad_s"][m], lw=0.5, alpha=0.6, label="omega (measured)")
        ax.set_title(label, fontsize=9)
        ax.set_ylabel("speed [rad/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
        _switch(ax, t_on)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Case 2 at 10000 rpm: what the experiment's sensors see")
    return _save(fig, path)
