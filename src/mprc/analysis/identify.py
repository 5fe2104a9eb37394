"""The plant identified from a log of an excitation run, and its output files.

The excitation r [A] is added to the speed PI's output, so ``i_q_ref = PI + r``. Measured:

- ``speed_plant``: G'cv0 = S_r,omega / S_r,r, the design's G' (`DiscreteLoop.speed_prime`:
  current added to iq_ref -> measured speed, the speed loop closed);
- ``current_closed``: iq / iq_ref = S_r,iq / S_r,iqref;
- the mechanics omega / iq = S_r,omega / S_r,iq, to which `plant_fit.fit_mechanics` fits J, B
  and the delay.

The points are the resonators' frequencies at the run's operating point (the bank's, at the mean
speed reference and rotor speed) and a logarithmic grid over the band the excitation covers
(where the excitation's power is within 40 dB of its peak).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mprc.analysis.continuous import current_loop
from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.frf_estimate import Frf, cross_spectra, estimate_frf
from mprc.analysis.plant_fit import coulomb_from_balance, fit_current_loop, fit_mechanics
from mprc.config import Config, save_config
from mprc.config.bank import by_name
from mprc.errors import InputError
from mprc.harmonics import fit_angle_harmonics
from mprc.plotting import save_png, subplots

__all__ = ["IDENTIFY_FILES", "FRF_COLUMNS", "Identified", "identify", "write_outputs"]

IDENTIFY_FILES = ("identified.toml", "frf.csv", "identify.json", "identify.md", "identify.png")
#: frf.csv's columns, in this order
FRF_COLUMNS = (
    "loop",
    "frequency_rad_s",
    "gain",
    "phase_rad",
    "coherence",
    "gain_ci_low",
    "gain_ci_high",
    "phase_ci_rad",
)
#: the grid's points over the band
_GRID_POINTS = 80


@dataclass
class Identified:
    """What `identify` found (see the module docstring)."""

    resonator_rad_s: dict[str, float]
    speed_plant: Frf
    current_closed: Frf
    mechanics: dict
    current_fit: dict
    coulomb: object
    ripple: list[dict]
    operating_point: dict
    model_speed_plant: np.ndarray
    model_current_closed: np.ndarray
    notes: list[str] = field(default_factory=list)

    def wide_intervals(self, margin_rad: float) -> list[tuple[float, float]]:
        """(frequency, phase interval) of the resonator points whose G' phase interval exceeds ``margin_rad``."""
        f = self.speed_plant
        return [
            (float(w), float(c))
            for w, c in zip(f.frequency_rad_s, f.phase_ci_rad)
            if w in self.resonator_rad_s.values() and c > margin_rad
        ]


def identify(
    log,
    cfg: Config,
    *,
    excitation: str,
    speed: str,
    current: str,
    current_ref: str,
    angle: str | None,
    min_coherence: float,
    max_saturated: float,
    segment_s: float,
) -> Identified:
    """Estimate, fit and check; InputError for the bad inputs of the module's command."""
    t = log.t_s
    rate_hz = (t.size - 1) / (t[-1] - t[0])
    ch = log.channels
    r, w_m, iq, iq_ref = (ch[n] for n in (excitation, speed, current, current_ref))
    if not np.any(r != 0):
        raise InputError(f"{log.path}: the excitation channel {excitation!r} is zero throughout")
    limit = cfg["speed.i_q_max_A"]
    saturated = float(np.mean(np.abs(iq_ref) >= limit * (1 - 1e-6)))
    if saturated > max_saturated:
        raise InputError(
            f"{log.path}: {current_ref} is at the current limit speed.i_q_max_A = {limit:g} A for "
            f"{100 * saturated:.1f} % of the run, more than --max-saturated {100 * max_saturated:g} %: "
            f"lower the excitation's amplitude"
        )
    if "u_q_V" in ch:
        u = np.hypot(ch["u_q_V"], ch.get("u_d_V", 0.0))
        v_limit = cfg["inverter.V_dc_V"] / math.sqrt(3)
        share = float(np.mean(u >= v_limit * (1 - 1e-3)))
        if cfg["inverter.limit"] and share > max_saturated:
            raise InputError(
                f"{log.path}: the voltage |u_dq| is at its limit {v_limit:.4g} V for {100 * share:.1f} % "
                f"of the run, more than --max-saturated {100 * max_saturated:g} %: lower the excitation's amplitude"
            )
    omega0 = float(np.mean(ch["omega_ref_rad_s"])) if "omega_ref_rad_s" in ch else float(np.mean(w_m))
    rotor0 = float(np.mean(ch["rotor_speed_rad_s"])) if "rotor_speed_rad_s" in ch else 0.0
    nperseg = int(round(segment_s * rate_hz))
    nyquist = math.pi * rate_hz
    p = cfg["motor.pole_pairs"]
    resonators = {name: float(d.frequency_rad_s(p, omega0, rotor0)) for name, d in by_name(cfg).items()}
    resonators = {n: w for n, w in resonators.items() if 0 < w < nyquist}
    lo, hi = _band(r, rate_hz, nperseg)
    outside = {n: w for n, w in resonators.items() if not lo <= w <= hi}
    if outside:
        raise InputError(
            f"{log.path}: the excitation's band {lo:.4g} to {hi:.4g} rad/s misses the resonator "
            + ", ".join(f"{n} at {w:.4g} rad/s" for n, w in outside.items())
        )
    grid = np.unique(np.concatenate([np.geomspace(lo, hi, _GRID_POINTS), list(resonators.values())]))
    g_prime = estimate_frf(r, r, w_m, rate_hz, grid, nperseg)
    closed = estimate_frf(r, iq_ref, iq, rate_hz, grid, nperseg)
    mech = estimate_frf(r, iq, w_m, rate_hz, grid, nperseg)
    low = [
        f"{n} {w:.4g} rad/s (gamma^2 {g:.3f})"
        for n, w in resonators.items()
        for g in [float(g_prime.coherence[grid == w][0])]
        if g < min_coherence
    ]
    if low:
        raise InputError(
            f"{log.path}: the coherence of G' is below --min-coherence {min_coherence:g} at " + ", ".join(low)
        )
    good = g_prime.coherence >= min_coherence
    K_T = cfg["motor.K_T_Nm_per_A"]
    mechanics = fit_mechanics(mech, K_T, cfg["gimbal.J_kgm2"], cfg["gimbal.B_Nms_per_rad"], 1 / rate_hz, good)
    wb0 = float(current_loop_bandwidth(cfg))
    current_fit = fit_current_loop(closed, wb0, closed.coherence >= min_coherence)
    coulomb = coulomb_from_balance(w_m, iq, K_T, mechanics["B_Nms_per_rad"])
    ripple = _ripple(cfg, t, w_m, ch[angle], omega0) if angle else []
    loop = DiscreteLoop(cfg, omega0, rotor0)
    speed_nyquist = math.pi / loop.T_speed_s
    model_g = np.where(
        grid < speed_nyquist, loop.speed_prime(np.minimum(grid, 0.999 * speed_nyquist)), np.nan
    )
    model_i = np.asarray([complex(current_loop(cfg).Gi(1j * w)) for w in grid])
    notes = [] if angle else ["no angle channel: the ripple is not identified"]
    return Identified(
        resonators, g_prime, closed, mechanics, current_fit, coulomb, ripple,
        {"omega_rad_s": omega0, "rotor_speed_rad_s": rotor0, "rate_hz": rate_hz, "duration_s": float(t[-1] - t[0])},
        model_g, model_i, notes,
    )  # fmt: skip


def current_loop_bandwidth(cfg: Config) -> float:
    """The configured closed current loop's -3 dB bandwidth [rad/s]."""
    import control as ct

    return float(ct.bandwidth(current_loop(cfg).Gi))


def _band(r, rate_hz: float, nperseg: int) -> tuple[float, float]:
    """The band [rad/s] where the excitation's power is within 40 dB of its peak."""
    w = np.geomspace(2 * math.pi * rate_hz / nperseg, 0.95 * math.pi * rate_hz, 400)
    S, _ = cross_spectra([r], rate_hz, w, nperseg)
    power = S[0, 0].real
    inside = w[power >= power.max() * 1e-4]
    return float(inside.min()), float(inside.max())


def _ripple(cfg: Config, t, omega, theta, omega0: float) -> list[dict]:
    """The speed's ripple at the configured cogging orders (n Nco theta) and the electrical orders
    of the flux rows (k p theta), fitted jointly by order tracking; an order both give is fitted
    once, under the cogging row."""
    nco = cfg.n_cogging
    p = cfg["motor.pole_pairs"]
    orders = [("cogging", row["n"], row["n"] * nco) for row in cfg["cogging"]]
    orders += [("flux", row["order"], row["order"] * p) for row in cfg["flux"]]
    orders = list({k: (table, n, k) for table, n, k in reversed(orders)}.values())[::-1]  # one per order
    if not orders:
        return []
    fit = fit_angle_harmonics(t, omega, [k * theta for _, _, k in orders])
    return [
        {"table": table, "row": n, "order": k, "frequency_rad_s": h.frequency_rad_s,
         "amplitude_rad_s": h.amplitude, "phase_rad": h.phase_rad}
        for (table, n, k), h in zip(orders, fit)
    ]  # fmt: skip


def _frf_rows(loop: str, f: Frf):
    lo, hi = f.gain_ci
    for row in zip(f.frequency_rad_s, f.gain, f.phase_rad, f.coherence, lo, hi, f.phase_ci_rad):
        yield [loop] + [f"{v:.9g}" for v in row]


def write_outputs(result: Identified, cfg: Config, folder: Path) -> None:
    """identified.toml, frf.csv, identify.json, identify.md and identify.png into ``folder``."""
    folder = Path(folder)
    with open(folder / "frf.csv", "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(FRF_COLUMNS)
        writer.writerows(_frf_rows("speed_plant", result.speed_plant))
        writer.writerows(_frf_rows("current_closed", result.current_closed))
    m = result.mechanics
    identified = {
        "gimbal.J_kgm2": m["J_kgm2"],
        "gimbal.B_Nms_per_rad": m["B_Nms_per_rad"],
        "gimbal.T_coulomb_Nm": result.coulomb,
    }
    new = cfg.replace(
        {k: max(v.value, 0.0) if k != "gimbal.J_kgm2" else v.value for k, v in identified.items()}
    )
    save_config(new, folder / "identified.toml")
    _comment_uncertainties(folder / "identified.toml", identified)
    at = {
        n: int(np.flatnonzero(result.speed_plant.frequency_rad_s == w)[0])
        for n, w in result.resonator_rad_s.items()
    }
    sp, cc = result.speed_plant, result.current_closed
    summary = {
        "operating_point": result.operating_point,
        "parameters": {k: v.as_dict() for k, v in identified.items()}
        | {
            "delay_s": m["delay_s"].as_dict(),
            "current_bandwidth_rad_s": result.current_fit["bandwidth_rad_s"].as_dict(),
            "current_delay_s": result.current_fit["delay_s"].as_dict(),
            "K_T_Nm_per_A": {
                "value": cfg["motor.K_T_Nm_per_A"],
                "note": "from the configuration: a speed log sets J/K_T",
            },
        },
        "resonators": {
            n: {
                "frequency_rad_s": result.resonator_rad_s[n],
                "gain": float(sp.gain[i]),
                "phase_rad": float(sp.phase_rad[i]),
                "coherence": float(sp.coherence[i]),
                "phase_ci_rad": float(sp.phase_ci_rad[i]),
                "model_gain": float(abs(result.model_speed_plant[i])),
                "model_phase_rad": float(np.angle(result.model_speed_plant[i])),
                "current_closed_gain": float(cc.gain[i]),
                "current_closed_phase_rad": float(cc.phase_rad[i]),
            }
            for n, i in at.items()
        },
        "ripple": result.ripple,
        "averages": sp.averages,
    }
    (folder / "identify.json").write_text(json.dumps(summary, indent=2) + "\n")
    _report(result, folder)


def _comment_uncertainties(path: Path, identified: dict) -> None:
    """Append ``# +- STD (1 sigma, identified)`` to each identified field's line of ``path``."""
    lines, section = path.read_text().splitlines(), ""
    for i, line in enumerate(lines):
        if line.startswith("[") and not line.startswith("[["):
            section = line.strip("[] ")
        key = f"{section}.{line.split('=')[0].strip()}" if "=" in line else ""
        if key in identified:
            lines[i] = f"{line}  # identified, +- {identified[key].std:.3g} (1 sigma)"
    path.write_text("\n".join(lines) + "\n")


def _report(result: Identified, folder: Path) -> None:
    fig, axes = subplots(3, 1, figsize=(7.0, 8.0), sharex=True)
    for f, model, label in (
        (result.speed_plant, result.model_speed_plant, "G' speed plant [(rad/s)/A]"),
        (result.current_closed, result.model_current_closed, "iq/iq_ref [A/A]"),
    ):
        w = f.frequency_rad_s
        axes[0].loglog(w, f.gain, label=f"{label} measured")
        axes[0].loglog(w, np.abs(model), "--", label=f"{label} model")
        axes[1].semilogx(w, np.degrees(f.phase_rad), label=f"{label} measured")
        axes[1].semilogx(w, np.degrees(np.unwrap(np.angle(model))), "--", label=f"{label} model")
        axes[2].semilogx(w, f.coherence, label=label)
    for w in result.resonator_rad_s.values():
        for ax in axes:
            ax.axvline(w, color="0.7", lw=0.5)
    axes[0].set_ylabel("gain")
    axes[1].set_ylabel("phase [deg]")
    axes[2].set_ylabel("coherence")
    axes[2].set_xlabel("frequency [rad/s]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    save_png(fig, folder / "identify.png", 100)
    m = result.mechanics
    lines = [
        "# Identification",
        "",
        "![Bode plot: measured over model, and the coherence](identify.png)",
        "",
        "| parameter | value | std |",
        "|---|---|---|",
        f"| J [kg m^2] | {m['J_kgm2'].value:.6g} | {m['J_kgm2'].std:.3g} |",
        f"| B [N m s/rad] | {m['B_Nms_per_rad'].value:.6g} | {m['B_Nms_per_rad'].std:.3g} |",
        f"| T_coulomb [N m] | {result.coulomb.value:.6g} | {result.coulomb.std:.3g} |",
        f"| loop delay [s] | {m['delay_s'].value:.6g} | {m['delay_s'].std:.3g} |",
        f"| current bandwidth [rad/s] | {result.current_fit['bandwidth_rad_s'].value:.6g} | "
        f"{result.current_fit['bandwidth_rad_s'].std:.3g} |",
        "",
        "| resonator | w [rad/s] | gain | phase [deg] | coherence | phase 95 % [deg] |",
        "|---|---|---|---|---|---|",
    ]
    f = result.speed_plant
    for n, w in result.resonator_rad_s.items():
        i = int(np.flatnonzero(f.frequency_rad_s == w)[0])
        lines.append(
            f"| {n} | {w:.5g} | {f.gain[i]:.5g} | {math.degrees(f.phase_rad[i]):.2f} | "
            f"{f.coherence[i]:.4f} | +-{math.degrees(f.phase_ci_rad[i]):.2f} |"
        )
    (folder / "identify.md").write_text("\n".join(lines) + "\n")
