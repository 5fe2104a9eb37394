"""Figures of a design report: Figure 8's Bode plots, the schedules against the plant phase, the
stability map over (omega, Omega) and the discrete root loci of the resonators."""

from __future__ import annotations

import math
from pathlib import Path

import control as ct
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.ticker import NullFormatter, ScalarFormatter

from mprc.analysis.continuous import current_loop, speed_loop
from mprc.analysis.envelope import speed_coincidences
from mprc.analysis.loop_cache import baseline, g_prime
from mprc.analysis.resonator_loop import ResonatorLoop, resonator_loop
from mprc.analysis.resonators import frequency_range, gain_field, gain_per_field, resonator_gain
from mprc.config.capacities import SPEED_CHAINS
from mprc.config.bank import bank
from mprc.plotting import save_png, subplots

__all__ = ["write_figures", "bode_figure", "schedules_figure", "stability_map_figure", "root_locus_figure"]

_RANGE_COLORS = ("tab:green", "tab:olive", "tab:purple", "tab:brown", "tab:pink", "tab:cyan", "tab:gray")


def _title(d, pole_pairs: int) -> str:
    at = f"{d.order if d.order > 1 else ''}$\\Omega$" if d.external else f"{d.multiple(pole_pairs)}$\\omega$"
    return f"{d.name}: {d.loop} loop at {at}"


def _panels(n: int, height: float):
    """A 2-column grid with a panel per resonator (spare panels hidden)."""
    rows = max(1, math.ceil(n / 2))
    fig, axes = subplots(rows, 2, figsize=(12, height * rows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes


_CHAIN_STYLE = {"sample": "-", "position_difference": "--", "tracking_observer": ":"}
_SCHEDULE_STYLE = {
    "paper": dict(color="tab:red", lw=2.0, label="paper (34)-(36)"),
    "auto": dict(color="tab:blue", lw=1.6, marker=".", ms=5, label="auto"),
    "piecewise": dict(color="tab:orange", lw=1.6, label="piecewise"),
}


def write_figures(result, out_dir: Path) -> dict[str, Path]:
    """All figures of ``result`` (a `DesignResult`) into ``out_dir``; name -> path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    out = {}
    for name, fn in (
        ("fig8_bode", bode_figure),
        ("schedules", schedules_figure),
        ("stability_map", stability_map_figure),
        ("root_locus", root_locus_figure),
    ):
        out[name] = save_png(fn(result), out_dir / f"{name}.png", 110)
    return out


def _phase_deg(z):
    return np.degrees(np.unwrap(np.angle(z)))


def bode_figure(result):
    """G'cq0 and G'cv0 (the paper's Figure 8): continuous eqs. (19), (29) and the discrete loops."""
    cfg = result.cfg
    fig, axes = subplots(2, 2, figsize=(12, 7.5), sharex="col")
    w_i = np.logspace(0, math.log10(0.9 * math.pi / cfg.T_current_s), 220)
    w_v = np.logspace(0, math.log10(0.98 * math.pi / cfg.T_speed_s), 220)
    Gq, Gv = current_loop(cfg).Gcq0_prime, speed_loop(cfg).Gcv0_prime
    cq = np.asarray(ct.evalfr(Gq, 1j * w_i))
    cv = np.asarray(ct.evalfr(Gv, 1j * w_v))
    dq = baseline(cfg, 1.0).current_prime(w_i)  # the PI loops of the design, memoized
    (m_i, p_i), (m_v, p_v) = axes[:, 0], axes[:, 1]
    m_i.semilogx(w_i, 20 * np.log10(np.abs(cq)), "k--", lw=1.4, label="continuous, eq. (19)")
    p_i.semilogx(w_i, np.degrees(np.angle(cq)), "k--", lw=1.4)
    m_i.semilogx(
        w_i,
        20 * np.log10(np.abs(dq)),
        "tab:blue",
        lw=1.6,
        label=f"discrete, {cfg['sensors.speed_chain']} (to $i_q - i_{{q,ref}}$)",
    )
    p_i.semilogx(w_i, _phase_deg(dq), "tab:blue", lw=1.6)
    m_v.semilogx(w_v, 20 * np.log10(np.abs(cv)), "k--", lw=1.4, label="continuous, eq. (29)")
    p_v.semilogx(w_v, np.degrees(np.angle(cv)), "k--", lw=1.4)
    for chain in SPEED_CHAINS:
        dv = baseline(cfg.replace({"sensors.speed_chain": chain}), 1.0).speed_prime(w_v)
        m_v.semilogx(
            w_v,
            20 * np.log10(np.abs(dv)),
            color="tab:blue",
            ls=_CHAIN_STYLE[chain],
            lw=1.6,
            label=f"discrete, {chain}",
        )
        p_v.semilogx(w_v, _phase_deg(dv), color="tab:blue", ls=_CHAIN_STYLE[chain], lw=1.6)
    for ax in (p_i, p_v):
        for y in (-90, 90):
            ax.axhline(y, color="0.6", lw=0.8)
        ax.set_ylabel("phase [deg]")
        ax.set_xlabel("frequency [rad/s]")
    for k, d in enumerate(bank(cfg)):
        name, ax_pair, color = (
            d.name,
            ((m_i, p_i) if d.loop == "current" else (m_v, p_v)),
            _RANGE_COLORS[k % 7],
        )
        lo, hi = frequency_range(cfg, name)
        for ax in ax_pair:
            ax.axvspan(
                max(lo, 1.0), hi, color=color, alpha=0.12, label=f"{name} range" if ax in (m_i, m_v) else None
            )
    m_i.set_ylabel("|G'cq0| [dB, A/V]")
    m_v.set_ylabel("|G'cv0| [dB, rad/s per A]")
    m_i.set_title("current loop: G'cq0, $u_q$ injection to the q current")
    m_v.set_title(
        f"speed loop: G'cv0, $i_{{q,ref}}$ injection to the measured speed ({cfg.T_speed_s * 1e3:g} ms)"
    )
    for ax in (m_i, m_v):
        ax.legend(fontsize=8, loc="lower left" if ax is m_v else "lower center")
    for ax in axes.ravel():
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Figure 8: the baseline loops seen by the resonators (PI only, $\\omega$ = 1 rad/s)")
    fig.tight_layout()
    return fig


def schedules_figure(result):
    """Each resonator's schedules against -arg G' with the admissible band -arg G' +- 90 degrees."""
    cfg = result.cfg
    defs = bank(cfg)
    fig, axes = _panels(len(defs), 4.0)
    ranges = {"omega_range_rad_s": result.omega_range_rad_s, "rotor_range_rad_s": result.rotor_range_rad_s}
    for ax, d in zip(axes.ravel(), defs):
        name = d.name
        lo, hi = frequency_range(cfg, name, **ranges)  # the design's envelope, which its tables cover
        rotor = d.external
        w = np.linspace(lo, hi, 300) if rotor else np.geomspace(lo, hi, 120)
        # arg G' as the design computed it, at its table's points (48 over the range: each point of a gimbal
        # resonator is a PI loop at its own gimbal speed, 1.3 s for 120 new ones)
        m = result.resonators[name]
        f_ph = np.asarray(m["frequency_rad_s"])
        ph_d, ph_c = np.asarray(m["plant_phase_discrete_deg"]), np.asarray(m["plant_phase_continuous_deg"])
        ax.fill_between(
            f_ph,
            -ph_d - 90,
            -ph_d + 90,
            color="tab:green",
            alpha=0.12,
            label="admissible: |arg G' + $\\theta$| < 90° (discrete)",
        )
        ax.fill_between(
            f_ph, -ph_d - 30, -ph_d + 30, color="tab:green", alpha=0.15, label="60° inside the bound"
        )
        ax.plot(f_ph, -ph_d, "k", lw=1.4, label="-arg G' discrete")
        ax.plot(f_ph, -ph_c, "k--", lw=1.0, label="-arg G' continuous")
        for label, sched in result.schedules.items():
            style = dict(_SCHEDULE_STYLE.get(label, {"label": label}))
            th = np.degrees(np.asarray(sched[name].theta(w)))
            if label == "auto":
                style.pop("marker"), style.pop("ms")
                ax.plot(w, th, **style)
                f = np.asarray(sched[name].frequency_rad_s)
                keep = (f >= lo) & (f <= hi)
                ax.plot(
                    f[keep],
                    np.degrees(np.asarray(sched[name].theta_rad))[keep],
                    ".",
                    color=style["color"],
                    ms=4,
                )
            else:
                ax.plot(w, th, drawstyle="steps-post", **style)
        ax.set_xscale("linear" if rotor else "log")
        ax.set_xlim(lo, hi)
        ax.set_ylim(-200, 200) if not rotor else ax.set_ylim(-240, 240)
        ax.set_yticks(np.arange(-180, 181, 90))
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(_title(d, cfg["motor.pole_pairs"]), fontsize=10)
        ax.set_xlabel("resonant frequency $\\omega_0$ [rad/s]")
        ax.set_ylabel("$\\theta$ [deg]")
        if not rotor:
            k = d.multiple(cfg["motor.pole_pairs"])
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xticks([x for x in (5, 10, 20, 50, 100, 200) if lo <= x <= hi])
            top = ax.secondary_xaxis("top", functions=(lambda x, k=k: x / k, lambda x, k=k: x * k))
            top.xaxis.set_major_formatter(ScalarFormatter())
            top.xaxis.set_minor_formatter(NullFormatter())
            top.set_xticks([0.1, 0.2, 0.5, 1.0, 2.0])
            top.set_xlabel("gimbal speed $\\omega$ [rad/s]", fontsize=8)
        ax.text(
            0.02,
            0.03,
            f"min margin: paper {m['margin_paper_min_deg']['value']:.0f}°, "
            f"auto {m['margin_auto_min_deg']['value']:.0f}° ({result.model})",
            transform=ax.transAxes,
            fontsize=8,
            bbox=dict(fc="white", ec="0.7", alpha=0.9),
        )
    axes[0, 0].legend(fontsize=7, loc="upper right", ncol=2)
    fig.suptitle(
        f"Phase schedules against the plant phase ({result.cfg['sensors.speed_chain']} speed chain, "
        f"{1e-3 / result.cfg.T_speed_s:g} kHz speed loop)"
    )
    fig.tight_layout()
    return fig


def stability_map_figure(result):
    """Slowest closed-loop mode of the complete frozen loop over (omega, Omega), paper vs automatic schedules."""
    cfg = result.cfg
    labels = [label for label in ("paper", "auto", "piecewise") if label in result.scans]
    fig, axes = subplots(
        1,
        len(labels),
        figsize=(5.0 * len(labels) + 1.5, 5.4),
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    T = cfg.T_speed_s
    norm = LogNorm(vmin=1e-2, vmax=30.0)
    lines = _coincidence_lines(cfg)
    verdicts = result.verdicts()
    for ax, label in zip(axes[0], labels):
        scan = result.scans[label]
        rho = scan.spectral_radius
        with np.errstate(divide="ignore"):
            tau = np.where(rho < 1, -T / np.log(np.minimum(rho, 1 - 1e-15)), np.nan)
        W, w = scan.rotor_speeds_rad_s, scan.omegas_rad_s
        mesh = ax.pcolormesh(W, w, tau, norm=norm, cmap="viridis", shading="nearest")
        bad = np.where(rho >= 1, 1.0, np.nan)
        ax.pcolormesh(W, w, bad, cmap="Reds", vmin=0, vmax=1.2, shading="nearest")
        ax.contour(W, w, rho, levels=[1.0], colors="red", linewidths=1.2)
        for (ratio, text), style in zip(lines, ("--", ":", "-.") * len(lines)):
            ax.plot(ratio * w, w, color="w", ls=style, lw=1.0, label=text)
        ax.set_yscale("log")
        ax.set_xlim(W[0], W[-1])
        ax.set_ylim(w[0], w[-1])
        ax.set_xlabel("rotor speed $\\Omega$ [rad/s]")
        worst, apart = scan.worst, scan.worst_apart
        ax.plot(worst["Omega_rad_s"], worst["omega_rad_s"], "wx", ms=10, mew=2, clip_on=False)
        if (
            label == "auto" and result.limits.saturates.any()
        ):  # the saturation prediction is the auto design's
            lim = result.limits
            i, j = np.nonzero(lim.saturates)
            ax.plot(
                lim.rotor_speeds_rad_s[j],
                lim.omegas_rad_s[i],
                "o",
                mfc="none",
                mec="magenta",
                ms=7,
                mew=1.5,
                label="predicted to saturate",
                clip_on=False,
            )
        verdict = (
            verdicts[label].verdict.upper()
            if scan.stable
            else f"UNSTABLE at {np.count_nonzero(rho >= 1)} of {rho.size} points"
        )
        ax.set_title(
            f"{label} schedules: {verdict}\nworst (x): $\\rho$ = {worst['spectral_radius']:.5f} at "
            f"$\\omega$ = {worst['omega_rad_s']:.2f}, $\\Omega$ = {worst['Omega_rad_s']:.0f} ({worst['mode']})"
            + (
                f"\naway from {', '.join(text for _, text in lines)}:{' ' if len(lines) == 1 else chr(10)}"
                f"$\\rho$ = {apart['spectral_radius']:.5f} at "
                f"$\\omega$ = {apart['omega_rad_s']:.2f}, $\\Omega$ = {apart['Omega_rad_s']:.0f} "
                f"({apart['mode']})"
                if apart and lines
                else ""
            ),
            fontsize=8.5,
        )
        ax.legend(fontsize=8, loc="lower right")
    axes[0, 0].set_ylabel("gimbal speed $\\omega$ [rad/s]")
    axes[0, 0].yaxis.set_major_formatter(ScalarFormatter())
    axes[0, 0].yaxis.set_minor_formatter(NullFormatter())
    axes[0, 0].set_yticks([0.1, 0.2, 0.5, 1.0, 2.0])
    cb = fig.colorbar(mesh, ax=axes[0].tolist(), shrink=0.9)
    cb.set_label("slowest mode's time constant $-T/\\ln\\rho$ [s] (red: $\\rho \\geq 1$, unstable)")
    fig.suptitle(
        f"Complete discrete loop (PI + all resonators, frozen; eps_i {cfg['mprc.eps_i']:g}, "
        f"eps_v {cfg['mprc.eps_v']:g}, eps_Omega {cfg['mprc.eps_Omega']:g}; {cfg['sensors.speed_chain']})",
        fontsize=10,
    )
    return fig


def _coincidence_lines(cfg) -> list[tuple[float, str]]:
    """Where the speed loop's external-angle rows meet its gimbal-angle rows (`speed_coincidences`):
    Omega = (k / m) omega for m Omega = k omega, with its label, one per ratio, in the bank's order."""
    p = cfg["motor.pole_pairs"]
    out = {}
    for g, e in speed_coincidences(cfg):
        k, m = g.multiple(p), e.multiple(p)
        out.setdefault(k / m, f"{'' if m == 1 else m}$\\Omega$ = {k}$\\omega$")
    return list(out.items())


def _branch(loop: ResonatorLoop, gains, theta, w0, T):
    """The root locus branch that starts at exp(j w0 T), followed by continuity, in the s-plane [rad/s]."""
    eig = loop.eigenvalues(gains, theta)
    z = np.exp(1j * w0 * T)
    out = []
    for row in eig:
        k = int(np.argmin(np.abs(row - z)))
        z = row[k]
        out.append(np.log(z) / T)
    return np.array(out)


def root_locus_figure(result):
    """Discrete root loci in eps of each resonator alone beside PI (eqs. 20/30), at one frequency each."""
    cfg = result.cfg
    T = cfg.T_speed_s
    p = cfg["motor.pole_pairs"]
    defs = bank(cfg)
    fig, axes = _panels(len(defs), 4.25)
    for ax, d in zip(axes.ravel(), defs):
        name = d.name
        w0 = d.frequency_rad_s(p, 1.0, 1047.2)  # omega = 1 rad/s, Omega = 10000 rpm
        loop = resonator_loop(cfg, name, w0)  # memoized
        g_cfg = resonator_gain(cfg, name)
        scale = gain_per_field(cfg, name)
        for label in ("paper", "auto"):
            th = float(result.schedules[label][name].theta(w0))
            limit = loop.largest_stable_gain(th, g_cfg or 1.0)
            top = 3 * g_cfg if not math.isfinite(limit) else max(1.5 * limit, 1.2 * g_cfg)
            gains = np.concatenate([[0.0], np.geomspace(top * 1e-4, top, 300)])
            s = _branch(loop, gains, th, w0, T)
            color = _SCHEDULE_STYLE[label]["color"]
            where = ""
            if math.isfinite(limit) and limit > 0:  # where the loop goes unstable (maybe another branch)
                z = loop.eigenvalues(limit * 1.002, th)
                z = z[np.abs(z) >= 1.0]
                s_bad = np.log(z[np.argmax(np.abs(z))]) / T
                where = f", crossing at {abs(s_bad.imag):.0f} rad/s"
                if abs(abs(s_bad.imag) - w0) < 0.2 * w0 + 20:
                    ax.plot(s_bad.real, abs(s_bad.imag), "X", color=color, ms=9, mec="k", mew=0.6)
            ax.plot(
                s.real,
                s.imag,
                color=color,
                lw=1.6,
                label=f"{label}: $\\theta$ = {math.degrees(th):.0f}°; limit "
                f"{gain_field(cfg, name).split('.')[-1]} = {limit / scale:.3g}{where}",
            )
            sc = _branch(loop, np.array([0.0, g_cfg]), th, w0, T)[-1]
            ax.plot(sc.real, sc.imag, "o", color=color, ms=6)
            ds = -0.5 * np.exp(1j * th) * g_prime(cfg, d.loop, 1.0, w0)  # eqs. (22), (32): ds/deps at eps = 0
            L = 0.25 * max(abs(s - 1j * w0).max(), 1.0)
            ax.annotate(
                "",
                xy=(L * ds.real / abs(ds), w0 + L * ds.imag / abs(ds)),
                xytext=(0, w0),
                arrowprops=dict(arrowstyle="->", color=color, lw=1.2),
            )
        ax.axvline(0, color="k", lw=0.8)
        ax.plot([0], [w0], "kx", ms=8)
        ax.set_title(
            f"{name} at $\\omega_0$ = {w0:g} rad/s (dot: configured eps {g_cfg / scale:g})", fontsize=9
        )
        ax.set_xlabel("Re s [1/s]")
        ax.set_ylabel("Im s [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(
        "Root loci in eps of one resonator beside PI, discrete (s = ln z / T), up to 1.5 x the stability "
        "limit\narrows: emergence direction $-\\frac{1}{2} e^{j\\theta} G'$ (eqs. 22, 32); dots: configured "
        "eps; X: the root that crosses at the limit, when on this branch",
        fontsize=10,
    )
    fig.tight_layout()
    return fig
