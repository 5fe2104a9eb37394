"""The plant identified from a log of an excitation run, and its output files.

The excitation r [A] is added to the speed PI's output, so ``i_q_ref = PI + r``. Measured:

- ``speed_plant``: G'cv0 = S_r,omega / S_r,r, the design's G' (`DiscreteLoop.speed_prime`:
  current added to iq_ref -> measured speed, the speed loop closed);
- ``current_closed``: iq / iq_ref = S_r,iq / S_r,iqref;
- the mechanics omega / iq = S_r,omega / S_r,iq, to which `plant_fit.fit_mechanics` fits J and
  the delay (B from `plant_fit.static_friction`, else the configuration's).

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
from mprc.analysis.excitation_log import excitation_window, speed_samples
from mprc.analysis.order_tracking import configured_orders
from mprc.analysis.feedforward_calibration import flux_torque_per_A
from mprc.analysis.frf_estimate import Frf, cross_spectra, estimate_frf
from mprc.analysis.plant_fit import Estimate, fit_current_loop, fit_mechanics, static_friction
from mprc.config import Config, save_config
from mprc.config.bank import by_name
from mprc.config.frf_file import FRF_COLUMNS
from mprc.errors import InputError
from mprc.excitation import Excitation
from mprc.plotting import save_png, subplots

__all__ = ["IDENTIFY_FILES", "Identified", "identify", "write_outputs"]

IDENTIFY_FILES = ("identified.toml", "frf.csv", "identify.json", "identify.md", "identify.png")
#: the grid's points over the band
_GRID_POINTS = 80
#: the rotor-angle orders tracked besides the configured ones: the unbalance (1) and a misalignment (2)
CANDIDATE_ROTOR_ORDERS = (1, 2)


@dataclass
class Identified:
    """What `identify` found (see the module docstring)."""

    resonator_rad_s: dict[str, float]
    speed_plant: Frf
    current_closed: Frf
    mechanics: dict
    current_fit: dict
    friction: dict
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
    rotor_angle: str | None = None,
    excitation_def: Excitation | None = None,
    excitation_every_tick: bool = True,
    min_coherence: float,
    max_saturated: float,
    segment_s: float,
) -> Identified:
    """Estimate, fit and check; InputError for the bad inputs of the module's command.

    ``excitation_every_tick``: the excitation was generated every current tick (else held from each
    logged sample to the next), `excitation_log.speed_samples`.
    """
    t = log.t_s
    ch = log.channels
    if excitation_def is not None:
        if excitation_def.at != "current_ref":
            raise InputError(
                f"{log.path}: the run's excitation is added at {excitation_def.at}: mprc identify measures "
                f"G' from one added at current_ref (mprc simulate --excite KIND:at=current_ref,...)"
            )
    window = excitation_window(t, ch[excitation], excitation_def)
    if not np.any(ch[excitation][window] != 0):
        raise InputError(f"{log.path}: the excitation channel {excitation!r} is zero throughout")
    limit = cfg["speed.i_q_max_A"]
    saturated = float(np.mean(np.abs(ch[current_ref][window]) >= limit * (1 - 1e-6)))
    if saturated > max_saturated:
        raise InputError(
            f"{log.path}: {current_ref} is at the current limit speed.i_q_max_A = {limit:g} A for "
            f"{100 * saturated:.1f} % of the run, more than --max-saturated {100 * max_saturated:g} %: "
            f"lower the excitation's amplitude"
        )
    if "u_q_V" in ch:
        u = np.hypot(ch["u_q_V"], ch.get("u_d_V", 0.0))[window]
        v_limit = cfg["inverter.V_dc_V"] / math.sqrt(3)
        share = float(np.mean(u >= v_limit * (1 - 1e-3)))
        if cfg["inverter.limit"] and share > max_saturated:
            raise InputError(
                f"{log.path}: the voltage |u_dq| is at its limit {v_limit:.4g} V for {100 * share:.1f} % "
                f"of the run, more than --max-saturated {100 * max_saturated:g} %: lower the excitation's amplitude"
            )
    names = {"excitation": excitation, "speed": speed, "current": current, "current_ref": current_ref}
    orders = {
        "theta": configured_orders(cfg, "mechanical"),
        "rotor": sorted(set(configured_orders(cfg, "external")) | set(CANDIDATE_ROTOR_ORDERS)),
    }
    samples = speed_samples(
        log, cfg, excitation_def, names, angle, rotor_angle, orders, excitation_every_tick
    )
    rate_hz = samples.rate_hz
    r, w_m, iq, iq_ref = (samples.signals[n] for n in (excitation, speed, current, current_ref))
    omega0 = float(np.mean(ch["omega_ref_rad_s"][window])) if "omega_ref_rad_s" in ch else float(np.mean(w_m))
    rotor0 = float(np.mean(ch["rotor_speed_rad_s"][window])) if "rotor_speed_rad_s" in ch else 0.0
    nperseg = int(round(segment_s * rate_hz))
    nyquist = math.pi * rate_hz
    p = cfg["motor.pole_pairs"]
    resonators = {name: float(d.frequency_rad_s(p, omega0, rotor0)) for name, d in by_name(cfg).items()}
    resonators = {n: w for n, w in resonators.items() if 0 < w < nyquist}
    lo, hi = _band(r, rate_hz, nperseg) if excitation_def is None else _defined_band(excitation_def, cfg)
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
    friction = _friction(cfg, t, ch, window, speed, current, angle)
    B = friction["gimbal.B_Nms_per_rad"].value
    mechanics = fit_mechanics(mech, K_T, cfg["gimbal.J_kgm2"], B, 1 / rate_hz, good)
    wb0 = float(current_loop_bandwidth(cfg))
    current_fit = fit_current_loop(closed, wb0, closed.coherence >= min_coherence)
    loop = DiscreteLoop(cfg, omega0, rotor0)
    ripple = _ripple_rows(cfg, samples, (r, iq_ref, iq, w_m), rate_hz, nperseg, (lo, hi), loop)
    speed_nyquist = math.pi / loop.T_speed_s
    model_g = np.where(
        grid < speed_nyquist, loop.speed_prime(np.minimum(grid, 0.999 * speed_nyquist)), np.nan
    )
    model_i = np.asarray([complex(current_loop(cfg).Gi(1j * w)) for w in grid])
    notes = samples.notes + ([] if angle else ["no angle channel: the ripple is not identified"])
    return Identified(
        resonators, g_prime, closed, mechanics, current_fit, friction, ripple,
        {"omega_rad_s": omega0, "rotor_speed_rad_s": rotor0, "rate_hz": rate_hz, "duration_s": float(t[-1] - t[0])},
        model_g, model_i, notes,
    )  # fmt: skip


#: why the friction is the configuration's when the log has no speed plateaus
FRICTION_NOT_IDENTIFIED = (
    "from the configuration: B and the Coulomb friction are not identified from a dynamic excitation "
    "(B / J lies far below its band); a log with two speed plateaus or more (mprc simulate --speed "
    "steps:...) identifies them by the static balance"
)


def _friction(cfg: Config, t, ch: dict, excited, speed: str, current: str, angle: str | None) -> dict:
    """B and T_c by `static_friction` over the log's speed plateaus outside the excitation's window
    ``excited``, the ripple at the configured orders of the gimbal angle out; else the configuration's.
    With the angle logged, the torque per ampere is ``K_T + sum F cos(m theta)`` (`flux_torque_per_A`):
    the flux harmonics' torque on the current's ripple (the cancelling of the cogging) has a mean that
    grows with the speed, which K_T i_q alone would put into B."""
    fit = None
    if "omega_ref_rad_s" in ch:
        K_T = cfg["motor.K_T_Nm_per_A"]
        if angle:
            K_T = K_T + sum(F * np.cos(m * ch[angle]) for m, F in flux_torque_per_A(cfg))
        fit = static_friction(
            np.where(excited, np.nan, ch["omega_ref_rad_s"]),  # the window breaks the plateaus
            ch[speed],
            ch[current],
            K_T,
            t_s=t,
            angle_rad=ch[angle] if angle else None,
            orders=configured_orders(cfg, "mechanical"),
        )
    if fit is None:
        return {
            "gimbal.B_Nms_per_rad": Estimate(cfg["gimbal.B_Nms_per_rad"], math.nan),
            "gimbal.T_coulomb_Nm": Estimate(cfg["gimbal.T_coulomb_Nm"], math.nan),
            "source": FRICTION_NOT_IDENTIFIED,
        }
    return {
        "gimbal.B_Nms_per_rad": fit["B_Nms_per_rad"],
        "gimbal.T_coulomb_Nm": fit["T_coulomb_Nm"],
        "source": f"static balance over {fit['plateaus']} speed plateaus",
    }


def current_loop_bandwidth(cfg: Config) -> float:
    """The configured closed current loop's -3 dB bandwidth [rad/s]."""
    import control as ct

    return float(ct.bandwidth(current_loop(cfg).Gi))


def _defined_band(excitation: Excitation, cfg: Config) -> tuple[float, float]:
    """The band [rad/s] the run's excitation covers (its metadata's definition)."""
    lines = excitation.lines_rad_s(cfg.T_current_s)
    return (min(lines), max(lines)) if lines else excitation.band_rad_s


def _band(r, rate_hz: float, nperseg: int) -> tuple[float, float]:
    """The band [rad/s] where the excitation's power is within 40 dB of its peak."""
    w = np.geomspace(2 * math.pi * rate_hz / nperseg, 0.95 * math.pi * rate_hz, 400)
    S, _ = cross_spectra([r], rate_hz, w, nperseg)
    power = S[0, 0].real
    inside = w[power >= power.max() * 1e-4]
    return float(inside.min()), float(inside.max())


def _ripple_rows(cfg: Config, samples, signals, rate_hz: float, nperseg: int, band, loop) -> list[dict]:
    """The speed's ripple rows (`excitation_log.SpeedSamples.ripple`), each with its table row (a
    cogging ``n`` with n Nco the order, a flux ``order`` with k p the order) and, inside the band,
    the disturbance torque that gives it, ``T_d = -omega_ripple K_T Gi / G'`` (T_d enters against the
    motor's torque), from the measured G' and iq / iq_ref at its frequency, and its std."""
    r, iq_ref, iq, w_m = signals
    nco, p, K_T = cfg.n_cogging, cfg["motor.pole_pairs"], cfg["motor.K_T_Nm_per_A"]
    rows = []
    for row in samples.ripple:
        out = dict(row)
        k, w = row["order"], row["frequency_rad_s"]
        if row["angle"] == "theta":
            cogging = [c["n"] for c in cfg["cogging"] if c["n"] * nco == k]
            flux = [f["order"] for f in cfg["flux"] if f["order"] * p == k]
            out["table"] = f"cogging n = {cogging[0]}" if cogging else f"flux order {flux[0]}" if flux else ""
        else:
            out["table"] = ""
        if band[0] <= w <= band[1] and w < math.pi * rate_hz:
            g = estimate_frf(r, r, w_m, rate_hz, [w], nperseg)
            gi = estimate_frf(r, iq_ref, iq, rate_hz, [w], nperseg)
            T = -row["amplitude_rad_s"] * np.exp(1j * row["phase_rad"]) * K_T * gi.response[0] / g.response[0]
            rel = math.hypot(
                row["amplitude_std_rad_s"] / max(row["amplitude_rad_s"], 1e-300),
                float(g.relative_error[0]),
                float(gi.relative_error[0]),
            )
            model = complex(loop.speed_prime(w)) if w < math.pi / loop.T_speed_s else math.nan
            out |= {
                "torque_Nm": float(abs(T)),
                "torque_std_Nm": float(abs(T)) * rel,
                "torque_phase_rad": float(np.angle(T)),
                "torque_phase_std_rad": rel,
                "speed_plant_gain": float(g.gain[0]),
                "speed_plant_phase_rad": float(np.angle(g.response[0])),
                "speed_plant_coherence": float(g.coherence[0]),
                "speed_plant_phase_ci_rad": float(g.phase_ci_rad[0]),
                "model_gain": abs(model),
                "model_phase_rad": float(np.angle(model)),
            }
        rows.append(out)
    return rows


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
    fr = result.friction
    friction = {k: fr[k] for k in ("gimbal.B_Nms_per_rad", "gimbal.T_coulomb_Nm")}
    identified = {"gimbal.J_kgm2": m["J_kgm2"]} | (
        friction if math.isfinite(fr["gimbal.B_Nms_per_rad"].std) else {}
    )
    values = {k: max(v.value, 0.0) if k != "gimbal.J_kgm2" else v.value for k, v in identified.items()}
    cogging = {
        row["table"]: row
        for row in result.ripple
        if row["table"].startswith("cogging") and "torque_Nm" in row
    }
    if cogging:
        values["cogging"] = [_cogging_row(c, cogging.get(f"cogging n = {c['n']}")) for c in cfg["cogging"]]
    save_config(cfg.replace(values), folder / "identified.toml")
    comments = {k: f"identified, +- {v.std:.3g} (1 sigma)" for k, v in identified.items()}
    comments |= {k: "not identified: " + fr["source"] for k in friction if k not in identified}
    _comment(folder / "identified.toml", comments)
    _comment_ripple(folder / "identified.toml", result.ripple)
    at = {
        n: int(np.flatnonzero(result.speed_plant.frequency_rad_s == w)[0])
        for n, w in result.resonator_rad_s.items()
    }
    sp, cc = result.speed_plant, result.current_closed
    summary = {
        "operating_point": result.operating_point,
        "parameters": {k: v.as_dict() for k, v in identified.items()}
        | {k: v.as_dict() | {"note": fr["source"]} for k, v in friction.items() if k not in identified}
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
        "notes": result.notes,
    }
    (folder / "identify.json").write_text(json.dumps(summary, indent=2) + "\n")
    _report(result, folder)


def _cogging_row(row: dict, ripple: dict | None) -> dict:
    """A [[cogging]] row with the torque identified from its ripple, where there is one."""
    if ripple is None:
        return row
    phase = math.remainder(ripple["torque_phase_rad"], 2 * math.pi)
    return {**row, "T_Nm": ripple["torque_Nm"], "phase_rad": phase}


def _comment_ripple(path: Path, ripple: list[dict]) -> None:
    """Comment each [[cogging]] row's identified torque with its std, and list every ripple row
    tracked, as comments at the end of ``path``."""
    lines, row = path.read_text().splitlines(), None
    by_n = {r["table"]: r for r in ripple if r["table"].startswith("cogging") and "torque_Nm" in r}
    for i, line in enumerate(lines):
        if line.startswith("["):
            row = "cogging" if line.strip() == "[[cogging]]" else None
        elif row == "cogging" and line.startswith("n = "):
            row = by_n.get(f"cogging n = {line.split('=')[1].strip()}") or "cogging"
        elif isinstance(row, dict) and line.startswith(("T_Nm", "phase_rad")):
            std = row["torque_std_Nm"] if line.startswith("T_Nm") else row["torque_phase_std_rad"]
            lines[i] = f"{line}  # identified from the speed's ripple, +- {std:.3g} (1 sigma)"
    if ripple:
        lines += ["", "# the speed's ripple by order tracking (disturbance torque T_d = -omega K_T Gi / G'):"]
    for r in ripple:
        torque = (
            f"; T_d {r['torque_Nm']:.4g} +- {r['torque_std_Nm']:.2g} N m at {r['torque_phase_rad']:.4g} "
            f"+- {r['torque_phase_std_rad']:.2g} rad"
            if "torque_Nm" in r
            else "; outside the excitation's band: no torque"
        )
        lines.append(
            f"# order {r['order']:g} of the {'gimbal' if r['angle'] == 'theta' else 'rotor'} angle "
            f"({r['frequency_rad_s']:.5g} rad/s{', ' + r['table'] if r['table'] else ''}): speed "
            f"{r['amplitude_rad_s']:.4g} +- {r['amplitude_std_rad_s']:.2g} rad/s at {r['phase_rad']:.4g} rad{torque}"
        )
    path.write_text("\n".join(lines) + "\n")


def _comment(path: Path, comments: dict[str, str]) -> None:
    """Append ``  # COMMENT`` to the line of each field of ``comments`` in ``path``."""
    lines, section = path.read_text().splitlines(), ""
    for i, line in enumerate(lines):
        if line.startswith("[") and not line.startswith("[["):
            section = line.strip("[] ")
        key = f"{section}.{line.split('=')[0].strip()}" if "=" in line else ""
        if key in comments:
            lines[i] = f"{line}  # {comments[key]}"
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
    fr_b, fr_c = result.friction["gimbal.B_Nms_per_rad"], result.friction["gimbal.T_coulomb_Nm"]
    lines = [
        "# Identification",
        "",
        "![Bode plot: measured over model, and the coherence](identify.png)",
        "",
        "| parameter | value | std |",
        "|---|---|---|",
        f"| J [kg m^2] | {m['J_kgm2'].value:.6g} | {m['J_kgm2'].std:.3g} |",
        f"| B [N m s/rad] | {fr_b.value:.6g} | {fr_b.std:.3g} |",
        f"| T_coulomb [N m] | {fr_c.value:.6g} | {fr_c.std:.3g} |",
        f"| loop delay [s] | {m['delay_s'].value:.6g} | {m['delay_s'].std:.3g} |",
        f"| current bandwidth [rad/s] | {result.current_fit['bandwidth_rad_s'].value:.6g} | "
        f"{result.current_fit['bandwidth_rad_s'].std:.3g} |",
        "",
        f"B and T_coulomb: {result.friction['source']}.",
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
