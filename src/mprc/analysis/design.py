"""The paper's section 3 as one design report: phases, schedules, margins, gain limits, envelope, harmonics.

``design(cfg)`` computes, for the configuration's loop:

- per resonator over its range: arg G' (the chosen model, and both), the paper's and the
  automatic phase (and a piecewise one with ``segments``), their margins to +-90 degrees
  (eqs. 23, 33), the largest stable eps with each, and where the paper's schedule holds;
- per speed-measurement chain: the speed PI's margins at 1 kHz, the paper's schedule's margins,
  the largest stable eps with the paper's and with the small-gain phases, and the envelope verdict;
- the envelope scan of the complete loop with the paper's and the automatic schedules;
- the voltage and current the automatic design needs over the envelope against the drive's
  limits, and where it saturates (`mprc.analysis.saturation`);
- the predicted harmonics under PI and MPRC+PI and the resonant modes' time constants.

``DesignResult.summary()`` is the JSON of ``mprc design``; ``DesignResult.figures(dir)`` writes
the PNGs (`mprc.analysis.design_figures`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import control as ct
import numpy as np

from mprc.analysis.continuous import speed_loop
from mprc.analysis.discrete import DiscreteLoop
from mprc.analysis.envelope import StabilityScan, default_grid, stability_scan
from mprc.analysis.envelope_verdict import VERDICTS, EnvelopeVerdict, envelope_verdict
from mprc.analysis.saturation import LimitScan, limit_scan
from mprc.analysis.prediction import HarmonicPrediction, predict_harmonics, time_constants
from mprc.analysis.auto_schedule import auto_schedules, measured_table_phases, one_blas_thread
from mprc.analysis.gain_limits import largest_stable_eps
from mprc.analysis.phases import MODELS, admissible_intervals, phase_margin_deg, resonator_phases, wrap_angle
from mprc.analysis.piecewise_schedule import piecewise_schedules
from mprc.analysis.resonator_loop import resonator_loop
from mprc.analysis.resonators import (
    frequency_range,
    gain_field,
    operating_speed,
    resonator_gain,
    table_frequencies,
)
from mprc.config import Config
from mprc.config.capacities import SPEED_CHAINS
from mprc.errors import InputError, optional_import
from mprc.controllers.schedule_choice import paper_schedules
from mprc.units import RPM
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S, DesignRecord, Schedule
from mprc.analysis.pi_forms import rotor_resonator
from mprc.config.bank import bank, by_name

__all__ = ["DesignResult", "design", "bank_warnings", "OPERATING_POINTS", "STAGES", "LIMIT_ROTOR_POINTS"]

#: (omega, Omega) of the harmonic predictions: case 1 (rotor at rest) and case 2 (6000, 10000 rpm)
OPERATING_POINTS = ((1.0, 0.0), (1.0, 6000 * RPM), (1.0, 10000 * RPM))
#: points per resonator for the gain limits and the stability at the configured eps
_EPS_POINTS = 16
#: the saturation prediction takes every gimbal speed of the envelope scan's grid and this many of
#: its rotor speeds, evenly spread, ends included (every 4th of the default 45): 0.03 s a point
LIMIT_ROTOR_POINTS = 12
#: the stages of `design`, in order, each reported to ``progress`` when done
STAGES = (
    "schedules",
    "resonators",
    "envelope_scans",
    "chains",
    "harmonics_and_time_constants",
    "switching_points",
    "saturation",
)


def _deg(x):
    return np.degrees(np.asarray(x, dtype=float))


def _finite(x):
    """JSON-safe: inf and nan as None."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, np.ndarray):
        return _finite(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _min_at(values, freqs) -> dict:
    v = np.asarray(values, dtype=float)
    k = int(np.argmin(v))
    return {"value": float(v[k]), "at_rad_s": float(np.asarray(freqs)[k])}


@dataclass
class DesignResult:
    """Everything `design` computed; see `summary` for the JSON and `figures` for the PNGs.

    Attributes
    ----------
    cfg : Config
    model : str
        ``discrete`` or ``continuous``: the model of arg G', of the automatic schedule and of
        the per-resonator margins (the envelope scan and the gain limits are always discrete).
    schedules : dict of str -> dict of str -> Schedule
        ``paper``, ``auto`` and, with ``segments``, ``piecewise``.
    resonators : dict of str -> dict
        Per resonator: arrays over its `table_frequencies` (see `summary`).
    chains : dict of str -> dict
        Per speed-measurement chain (the paper's gains at the configured rates).
    scans : dict of str -> StabilityScan
        ``paper`` and ``auto`` (and ``piecewise``).
    harmonics : list of HarmonicPrediction
        At `OPERATING_POINTS`, with the automatic schedules.
    time_constants : dict
        ``"<omega>,<Omega>"`` -> schedule -> resonator -> time constants.
    switching_points : dict
        See `_switching_points`.
    limits : LimitScan
        The voltage and current the automatic schedules' MPRC+PI needs over the envelope.
    omega_range_rad_s, rotor_range_rad_s : (float, float)
        The envelope the design was computed for [rad/s].
    timing_s : dict of str -> float
    """

    cfg: Config
    model: str
    segments: int | None
    schedules: dict[str, dict[str, Schedule]]
    resonators: dict[str, dict]
    chains: dict[str, dict]
    scans: dict[str, StabilityScan]
    harmonics: list[HarmonicPrediction]
    time_constants: dict
    switching_points: dict
    limits: LimitScan
    omega_range_rad_s: tuple[float, float] = GIMBAL_RANGE_RAD_S
    rotor_range_rad_s: tuple[float, float] = ROTOR_RANGE_RAD_S
    timing_s: dict = field(default_factory=dict)
    measured: dict | None = None

    @property
    def stable(self) -> bool:
        """The complete loop with the automatic schedules is stable over the whole envelope grid."""
        return self.scans["auto"].stable

    def verdicts(self) -> dict[str, EnvelopeVerdict]:
        """Each scan's verdict (`envelope_verdict`: stable, marginal or unstable), by schedule label."""
        return {label: envelope_verdict(self.cfg, scan) for label, scan in self.scans.items()}

    def judged(self) -> list[str]:
        """The schedules whose envelope verdicts are the design's: the automatic ones (the design's own),
        the paper's when a row of the bank runs them, and the piecewise ones when asked for."""
        paper = any(d.schedule == "paper" for d in bank(self.cfg))
        return [label for label in self.scans if label != "paper" or paper]

    def verdict(self) -> str:
        """The worst of the `judged` schedules' verdicts: ``unstable`` fails `mprc design` (exit code 1)."""
        verdicts = self.verdicts()
        return max((verdicts[label].verdict for label in self.judged()), key=VERDICTS.index)

    def record(self) -> DesignRecord:
        """The envelope, the verdict and the saturation of the automatic schedules (a schedule file's ``[design]``)."""
        scan = self.scans["auto"]
        return DesignRecord(
            tuple(map(float, self.omega_range_rad_s)),
            tuple(map(float, self.rotor_range_rad_s)),
            scan.stable,
            float(scan.worst["spectral_radius"]),
            bool(self.limits.saturates.any()),
        )

    def summary(self) -> dict:
        """The JSON summary of ``mprc design``.

        ``resonators``: for each resonator of the bank, by its name (``current_elec_6``, ...):
        ``loop``, ``angle``, ``order``, ``gain``, ``gain_field`` (the configuration field that sets it),
        ``frequency_rad_s`` (list), ``omega_rad_s`` (the gimbal speed of each point),
        ``plant_phase_deg`` (arg G' in the chosen model), ``plant_phase_discrete_deg``,
        ``plant_phase_continuous_deg``, ``theta_paper_deg``, ``theta_auto_deg``,
        ``margin_paper_deg``, ``margin_auto_deg`` (90 - |arg G' + theta|, the chosen model),
        their minima, ``correction_deg`` (theta_auto + arg G'), ``largest_stable_eps`` (the
        resonator alone beside PI with the automatic phase: the least over the range of the
        largest stable value of its configuration field, eps_i, eps_v or eps_Omega),
        ``largest_stable_eps_paper`` (the same with the paper's phase), ``stable_eps`` (both
        over the range, with where the least is), ``paper_admissible_rad_s`` (where the paper's
        phase meets eq. 23/33) and ``paper_stable_at_eps_rad_s`` (where that resonator alone at
        the configured eps is stable with it). Top level: ``stable`` and ``worst`` (the automatic schedules' envelope
        scan), ``warnings`` (`bank_warnings`: resonators of one loop that meet at one frequency, and
        frequencies that pass their loop's Nyquist frequency, inside the envelope), ``scan``, ``chains``, ``harmonics``, ``time_constants``, ``switching_points_rad_s``
        and ``timing_s``; ``envelope`` (`record`: the envelope, the verdict, the worst spectral
        radius and ``saturates``), ``saturates`` (some envelope point is predicted to saturate)
        and ``saturation`` (`LimitScan.as_dict`: the needed peak voltage and current per point).
        ``mprc design`` adds `verdict_summary`'s keys.
        """
        cfg = self.cfg
        out = {
            "model": self.model,
            "config": {
                k: cfg[k]
                for k in (
                    "sensors.speed_chain",
                    "sampling.f_current_Hz",
                    "sampling.f_speed_Hz",
                    "sampling.speed_delay_ticks",
                    "mprc.eps_i",
                    "mprc.eps_v",
                    "mprc.eps_Omega",
                )
            },
            "stable": self.stable,
            "worst": self.scans["auto"].worst,
        }
        out["warnings"] = bank_warnings(cfg, self.omega_range_rad_s, self.rotor_range_rad_s)
        out["resonators"] = self.resonators
        out["scan"] = {
            "omega_rad_s": self.scans["auto"].omegas_rad_s.tolist(),
            "Omega_rad_s": self.scans["auto"].rotor_speeds_rad_s.tolist(),
            **{
                label: {
                    "stable": s.stable,
                    "worst": s.worst,
                    "worst_apart": s.worst_apart,
                    "spectral_radius": s.spectral_radius.tolist(),
                }
                for label, s in self.scans.items()
            },
        }
        out["chains"] = self.chains
        out["switching_points_rad_s"] = self.switching_points
        out["harmonics"] = [h.as_dict() for h in self.harmonics]
        out["time_constants"] = self.time_constants
        out["envelope"] = self.record().as_dict()
        out["saturates"] = out["envelope"]["saturates"]
        out["saturation"] = self.limits.as_dict()
        out["timing_s"] = self.timing_s
        return _finite(out)

    def verdict_summary(self) -> dict:
        """The verdict keys that ``mprc design`` adds to `summary` in its JSON: ``verdict`` (`verdict`:
        stable, marginal or unstable) and ``verdicts`` (per schedule label, `EnvelopeVerdict.as_dict`
        and ``judged``: whether it counts in ``verdict``)."""
        judged = self.judged()
        return _finite(
            {
                "verdict": self.verdict(),
                "verdicts": {
                    label: {**v.as_dict(), "judged": label in judged} for label, v in self.verdicts().items()
                },
            }
        )

    def frf_summary(self) -> dict:
        """With measured responses: ``frf``, the key ``mprc design --frf`` adds to its JSON. Per resonator
        over its report frequencies: ``plant_phase_measured_deg``, ``phase_ci_deg`` (the 95 % half-width),
        ``margin_auto_measured_deg`` (90 - |measured arg G' + theta_auto| less the half-width) and its
        minimum; ``disagreements``: every resonator and frequency where the modelled arg G' lies outside
        the measured one's interval, with the difference, the half-width, the margin and
        ``exceeds_margin`` (the difference is larger than that margin: the model's phase there would
        leave the +-90 degree condition with the design's theta); ``verdict``: ``agrees``, ``disagrees``
        or ``disagrees beyond the margin``."""
        out, bad = {}, []
        for name, r in self.resonators.items():
            freqs = np.asarray(r["frequency_rad_s"])
            model_phase = np.radians(r["plant_phase_deg"])
            phase, ci = measured_table_phases(
                self.cfg, freqs, (name,) * len(freqs), self.measured, model_phase
            )
            margin = phase_margin_deg(phase, np.radians(r["theta_auto_deg"])) - np.degrees(ci)
            diff = np.degrees(wrap_angle(phase - model_phase))
            out[name] = {
                "frequency_rad_s": freqs.tolist(),
                "plant_phase_measured_deg": _deg(phase).tolist(),
                "phase_ci_deg": _deg(ci).tolist(),
                "margin_auto_measured_deg": margin.tolist(),
                "margin_auto_measured_min_deg": _min_at(margin, freqs),
            }
            bad += [
                {
                    "resonator": name,
                    "frequency_rad_s": float(f),
                    "measured_deg": float(np.degrees(p)),
                    "modelled_deg": float(np.degrees(m)),
                    "difference_deg": float(d),
                    "phase_ci_deg": float(np.degrees(c)),
                    "margin_deg": float(g),
                    "exceeds_margin": bool(abs(d) > g),
                }
                for f, p, m, d, c, g in zip(freqs, phase, model_phase, diff, ci, margin)
                if abs(d) > np.degrees(c)
            ]
        verdict = "agrees" if not bad else "disagrees"
        if any(b["exceeds_margin"] for b in bad):
            verdict = "disagrees beyond the margin"
        return _finite({"resonators": out, "disagreements": bad, "verdict": verdict})

    def to_pandas(self):
        """One row per resonator of the bank (index: its name): loop, angle, order, gain, its frequency
        range, the least margins of the paper's and the automatic schedules and the largest stable gains
        (the resonator alone beside PI, in its configuration field), from `summary` (pandas: the
        ``notebook`` extra)."""
        pd = optional_import("pandas", "notebook", "DesignResult.to_pandas")
        rows = {}
        for name, r in self.resonators.items():
            rows[name] = {
                "loop": r["loop"],
                "angle": r["angle"],
                "order": r["order"],
                "gain": r["gain"],
                "gain_field": r["gain_field"],
                "frequency_min_rad_s": min(r["frequency_rad_s"]),
                "frequency_max_rad_s": max(r["frequency_rad_s"]),
                "margin_paper_min_deg": r["margin_paper_min_deg"]["value"],
                "margin_auto_min_deg": r["margin_auto_min_deg"]["value"],
                "largest_stable_gain_paper": r["largest_stable_eps_paper"],
                "largest_stable_gain_auto": r["largest_stable_eps"],
            }
        table = pd.DataFrame.from_dict(rows, orient="index")
        table.index.name = "resonator"
        table.attrs = {
            "stable": self.stable,
            "worst": self.scans["auto"].worst,
            "model": self.model,
            "envelope": self.record().as_dict(),
        }
        return table

    def _verdict_line(self) -> str:
        w = self.scans["auto"].worst
        verdict = self.verdicts()["auto"].verdict
        return (
            f"{verdict if verdict == 'stable' else verdict.upper()} over |omega| {self.omega_range_rad_s[0]:g}-"
            f"{self.omega_range_rad_s[1]:g} rad/s x Omega {self.rotor_range_rad_s[0]:g}-{self.rotor_range_rad_s[1]:g}"
            f" rad/s (worst spectral radius {w['spectral_radius']:.5f} at omega {w['omega_rad_s']:.3g}, "
            f"Omega {w['Omega_rad_s']:.4g} rad/s)" + ("; SATURATES" if self.limits.saturates.any() else "")
        )

    def __repr__(self) -> str:
        return (
            f"<DesignResult {self.model}, {len(self.resonators)} resonators "
            f"({', '.join(self.resonators)}): {self._verdict_line()}>"
        )

    def _repr_html_(self) -> str:
        import html

        lines = "".join(
            f"<li>{html.escape(w)}</li>"
            for w in bank_warnings(self.cfg, self.omega_range_rad_s, self.rotor_range_rad_s)
        )
        try:
            table = self.to_pandas().to_html(float_format=lambda x: f"{x:.4g}")
        except InputError:
            table = "<pre>" + html.escape(repr(self.summary()["resonators"]))[:4000] + "</pre>"
        return f"<p><b>mprc design</b>: {html.escape(self._verdict_line())}</p>{table}" + (
            f"<p>warnings:</p><ul>{lines}</ul>" if lines else ""
        )

    def figures(self, out_dir) -> dict[str, Path]:
        """Write ``fig8_bode.png``, ``schedules.png``, ``stability_map.png`` and ``root_locus.png``."""
        from mprc.analysis.design_figures import write_figures

        return write_figures(self, Path(out_dir))


# --- the parts -----------------------------------------------------------------------------------


def _resonator_report(
    cfg: Config, name: str, model: str, schedules: dict[str, dict[str, Schedule]], ranges: dict
) -> dict:
    d = by_name(cfg)[name]
    freqs = _below_nyquist(cfg, name, table_frequencies(cfg, name, **ranges))
    phase_d = np.atleast_1d(resonator_phases(cfg, name, freqs, "discrete"))
    phase_c = np.atleast_1d(resonator_phases(cfg, name, freqs, "continuous"))
    phase = phase_d if model == "discrete" else phase_c
    report = {
        "loop": d.loop,
        "angle": d.angle,
        "order": d.order,
        "gain": d.gain,
        "gain_field": gain_field(cfg, name),
        "frequency_rad_s": freqs.tolist(),
        "omega_rad_s": np.atleast_1d(operating_speed(cfg, name, freqs)).tolist(),
        "plant_phase_deg": _deg(phase).tolist(),
        "plant_phase_discrete_deg": _deg(phase_d).tolist(),
        "plant_phase_continuous_deg": _deg(phase_c).tolist(),
    }
    for label, sched in schedules.items():
        theta = np.asarray(sched[name].theta(freqs), dtype=float)
        margin = phase_margin_deg(phase, theta)
        report[f"theta_{label}_deg"] = _deg(theta).tolist()
        report[f"margin_{label}_deg"] = margin.tolist()
        report[f"margin_{label}_min_deg"] = _min_at(margin, freqs)
        if model != "discrete":
            report[f"margin_{label}_discrete_deg"] = phase_margin_deg(phase_d, theta).tolist()
            report[f"margin_{label}_discrete_min_deg"] = _min_at(
                report[f"margin_{label}_discrete_deg"], freqs
            )
    report["correction_deg"] = _deg(np.asarray(schedules["auto"][name].theta(freqs)) + phase).tolist()
    # where the paper's schedule holds (small gain, the model's phase) and at the configured eps (discrete)
    margin_paper = np.asarray(report["margin_paper_deg"])
    report["paper_admissible_rad_s"] = admissible_intervals(freqs, margin_paper > 0)
    eps_freqs = _eps_frequencies(cfg, name, ranges)
    report["paper_stable_at_eps_rad_s"] = _stable_at_eps(cfg, name, eps_freqs, schedules["paper"])
    limits = {label: largest_stable_eps(cfg, name, eps_freqs, sched) for label, sched in schedules.items()}
    for label, v in limits.items():
        report["largest_stable_eps" if label == "auto" else f"largest_stable_eps_{label}"] = float(np.min(v))
    report["stable_eps"] = {
        "field": gain_field(cfg, name),
        "configured": _field_value(cfg, gain_field(cfg, name)),
        "frequency_rad_s": eps_freqs.tolist(),
        **{label: v.tolist() for label, v in limits.items()},
        **{f"{label}_min": _min_at(v, eps_freqs) for label, v in limits.items()},
    }
    return report


def _eps_frequencies(cfg: Config, name: str, ranges: dict) -> np.ndarray:
    """The resonator's points of the gain limits and of the stability at the configured eps: `_EPS_POINTS`
    of its table below its loop's Nyquist frequency, 0 left out [rad/s]."""
    freqs = _below_nyquist(cfg, name, table_frequencies(cfg, name, _EPS_POINTS, **ranges))
    return freqs[freqs > 0]


def _stable_at_eps(cfg: Config, name: str, freqs: np.ndarray, schedules: dict[str, Schedule]) -> list:
    """Where the resonator alone beside PI at its configured gain, with ``schedules``' phase, is stable:
    the intervals of ``freqs`` (`admissible_intervals`) whose spectral radius is below 1."""
    gain = resonator_gain(cfg, name)
    rho = np.array(
        [
            float(resonator_loop(cfg, name, float(w)).spectral_radius(gain, schedules[name].theta(w)))
            for w in freqs
        ]
    )
    return admissible_intervals(freqs, rho < 1.0)


def _field_value(cfg: Config, key: str) -> float:
    """The value of a `gain_field`: a configuration key, or a row's ``resonator[i].gain``."""
    if key.startswith("resonator["):
        return cfg["resonator"][int(key[len("resonator[") : key.index("]")]) - 1]["gain"]
    return cfg[key]


def _below_nyquist(cfg: Config, name: str, freqs: np.ndarray) -> np.ndarray:
    """The frequencies below the resonator's loop's Nyquist frequency (where the servo switches it off),
    at least the first."""
    d = by_name(cfg)[name]
    T = cfg.T_current_s if d.loop == "current" else cfg.T_speed_s
    keep = freqs * T < math.pi
    return freqs[keep] if keep.any() else freqs[:1]


def bank_warnings(
    cfg: Config, omega_range_rad_s=GIMBAL_RANGE_RAD_S, rotor_range_rad_s=ROTOR_RANGE_RAD_S
) -> list[str]:
    """One line per hazard of the bank inside the envelope:

    - two resonators of one loop that reach the same frequency at one operating point (a gimbal-angle
      one at k omega and an external-angle one at m Omega, when their ranges overlap; or two of one
      angle source and one multiple): there the loop has a mode on the unit circle (spectral
      radius exactly 1, the mode undriven and unseen: their difference);
    - a resonator whose frequency passes its loop's Nyquist frequency pi/T: above it the servo switches
      it off (and clears it), so it cancels nothing there.
    """
    ranges = {"omega_range_rad_s": omega_range_rad_s, "rotor_range_rad_s": rotor_range_rad_s}
    defs = bank(cfg)
    p = cfg["motor.pole_pairs"]
    out = []
    for i, a in enumerate(defs):
        lo_a, hi_a = frequency_range(cfg, a.name, **ranges)
        for b in defs[:i]:
            if a.loop != b.loop:
                continue
            lo_b, hi_b = frequency_range(cfg, b.name, **ranges)
            if a.external != b.external and lo_a <= hi_b and lo_b <= hi_a:
                g, e = (b, a) if a.external else (a, b)
                out.append(
                    f"{b.name} and {a.name} meet at one frequency inside the envelope, where {e.multiple(p)} "
                    f"Omega = {g.multiple(p)} omega (from {max(lo_a, lo_b):.4g} to {min(hi_a, hi_b):.4g} "
                    f"rad/s): there the {a.loop} loop has a mode on the unit circle (spectral radius 1)"
                )
            elif a.external == b.external and a.multiple(p) == b.multiple(p):
                out.append(
                    f"{b.name} and {a.name} run at one frequency at every speed ({a.multiple(p)} times "
                    f"{'Omega' if a.external else 'omega'}): the {a.loop} loop has a mode on the unit circle"
                )
        T = cfg.T_current_s if a.loop == "current" else cfg.T_speed_s
        if hi_a * T >= math.pi:
            out.append(
                f"{a.name} passes the {a.loop} loop's Nyquist frequency pi/T = {math.pi / T:.4g} rad/s "
                f"inside the envelope (up to {hi_a:.4g} rad/s): above it the servo switches it off"
            )
    return out


def _speed_pi_margins(cfg: Config) -> dict:
    """Margins of the discrete speed loop broken at the PI's output (PI only, omega = 1 rad/s).

    The loop is type 2 (the PI's and the mechanics' integrators), so its phase starts at -180
    degrees and `control.margin`'s gain margin is the lower one, at w = 0; this reports the
    upper one: the smallest over the -180 degree crossings above 0 and at the Nyquist frequency.
    """
    loop = DiscreteLoop(cfg, 1.0)
    L = loop.speed_open_loop_ss()
    gms, pms, _, wpcs, wgcs, _ = ct.stability_margins(L, returnall=True)
    upper = [(float(g), float(w)) for g, w in zip(np.atleast_1d(gms), np.atleast_1d(wpcs)) if w > 1e-9]
    nyquist = complex(L(-1.0))
    if abs(nyquist.imag) < 1e-12 and nyquist.real < 0:
        upper.append((-1.0 / nyquist.real, math.pi / loop.T_speed_s))
    gm, w_gm = min(upper) if upper else (math.inf, math.nan)
    pm, w_pm = (
        (float(np.atleast_1d(pms)[0]), float(np.atleast_1d(wgcs)[0]))
        if np.size(pms)
        else (math.inf, math.nan)
    )
    return {
        "gain_margin": gm,
        "gain_margin_at_rad_s": w_gm,
        "phase_margin_deg": pm,
        "crossover_rad_s": w_pm,
        "stable": loop.is_stable(),
    }


def _chain_report(cfg: Config, chain: str, scan_grid, ranges: dict, configured=None) -> dict:
    """The paper's gains with one speed chain: PI margins, the paper's schedule, gain limits, envelope.

    ``configured``: for the configuration's own chain, ``(resonators, paper_scan)`` of `_design`: the
    paper's schedule's gain limits, stability at eps and envelope scan, which are those computed there
    (the same loops, points and phases), are taken from them."""
    c = cfg.replace({"sensors.speed_chain": chain})
    paper = paper_schedules(c)
    small_gain = auto_schedules(c, corrected=False, **ranges)
    out = {"speed_pi": _speed_pi_margins(c)}
    for name in (d.name for d in bank(c)):
        freqs = _below_nyquist(c, name, table_frequencies(c, name, **ranges))
        phase = np.atleast_1d(resonator_phases(c, name, freqs, "discrete"))
        margin = phase_margin_deg(phase, paper[name].theta(freqs))
        eps_freqs = _eps_frequencies(c, name, ranges)
        if configured is not None:
            known = configured[0][name]
            lim_paper = np.asarray(known["stable_eps"]["paper"])
            stable_at_eps = known["paper_stable_at_eps_rad_s"]
        else:
            lim_paper = largest_stable_eps(c, name, eps_freqs, paper)
            stable_at_eps = _stable_at_eps(c, name, eps_freqs, paper)
        lim_small = largest_stable_eps(c, name, eps_freqs, small_gain)
        out[name] = {
            "margin_paper_min_deg": _min_at(margin, freqs),
            "paper_admissible_rad_s": admissible_intervals(freqs, margin > 0),
            "paper_stable_at_eps_rad_s": stable_at_eps,
            "largest_stable_eps_paper_min": _min_at(lim_paper, eps_freqs),
            "largest_stable_eps_small_gain_min": _min_at(lim_small, eps_freqs),
            "field": gain_field(c, name),
        }
    for label, sched in (("paper", paper), ("small_gain", small_gain)):
        scan = (
            configured[1]
            if configured is not None and label == "paper"
            else stability_scan(c, sched, *scan_grid)
        )
        out[f"envelope_{label}"] = {"stable": scan.stable, "worst": scan.worst}
    return out


def _switching_points(cfg: Config) -> dict:
    """The breakpoints of theta_Omega restricted to the paper's levels {-pi/2, 0, pi/2}, in both models.

    With those levels the best choice switches where arg G'cv0 crosses +45 and -45 degrees; the
    paper's (36) switches at 382 and 910 rad/s.
    """
    out = {"paper": [382.0, 910.0]}
    try:
        rotor = rotor_resonator(cfg)
    except ValueError:
        return out  # no rotor-speed resonator: nothing to compare with eq. (36)
    levels = (-math.pi / 2, 0.0, math.pi / 2)
    for model in MODELS:
        s = piecewise_schedules(cfg, 3, model, levels=levels)[rotor]
        out[model] = list(s.frequency_rad_s[1:])
    G = speed_loop(cfg).Gcv0_prime
    out["continuous_phase_at_paper_deg"] = [
        float(np.degrees(np.angle(ct.evalfr(G, 1j * w)))) for w in (382.0, 910.0)
    ]
    return out


def design(
    cfg: Config,
    model: str = "discrete",
    segments: int | None = None,
    *,
    scan_grid=None,
    omega_range_rad_s=GIMBAL_RANGE_RAD_S,
    rotor_range_rad_s=ROTOR_RANGE_RAD_S,
    progress=None,
    measured=None,
) -> DesignResult:
    """Design report of the configuration's loop: see the module docstring.

    Parameters
    ----------
    cfg : Config
    model : {"discrete", "continuous"}
        Model of arg G' for the automatic (and piecewise) schedules and the per-resonator margins.
    segments : int, optional
        Also design the best piecewise-constant schedules with this many segments.
    scan_grid : (omegas, Omegas), optional
        Grid of the envelope scans (default `default_grid` over the envelope: 10 x 45).
    omega_range_rad_s : (float, float)
        Gimbal-speed envelope |omega| [rad/s] (default 0.1 to 2): the schedules' tables, the
        margins, the scans and the saturation prediction cover it.
    rotor_range_rad_s : (float, float)
        Rotor-speed envelope Omega [rad/s] (default 0 to 1100).
    progress : callable, optional
        Called with the name of each of `STAGES` when it is done (a progress bar).
    measured : dict of str -> MeasuredResponse, optional
        Measured responses (`mprc.config.frf_file.read_frf`): the automatic schedules follow the
        measured phase (`auto_schedules`), and `DesignResult.frf_summary` compares it with the model's.

    Returns
    -------
    DesignResult
    """
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is invalid: expected one of {', '.join(MODELS)}")
    ranges = {"omega_range_rad_s": tuple(omega_range_rad_s), "rotor_range_rad_s": tuple(rotor_range_rad_s)}
    with one_blas_thread():
        return _design(cfg, model, segments, scan_grid, ranges, progress or (lambda stage: None), measured)


def _design(
    cfg: Config, model: str, segments: int | None, scan_grid, ranges: dict, progress, measured=None
) -> DesignResult:
    timing = {}
    t0 = time.perf_counter()
    grid = scan_grid or default_grid(**ranges)

    def lap(key, t):
        timing[key] = round(time.perf_counter() - t, 3)
        progress(key)
        return time.perf_counter()

    t = time.perf_counter()
    schedules = {
        "paper": paper_schedules(cfg),
        "auto": auto_schedules(cfg, model, **ranges, measured=measured),
    }
    if segments is not None:
        schedules["piecewise"] = piecewise_schedules(cfg, segments, model, **ranges)
    t = lap("schedules", t)
    resonators = {d.name: _resonator_report(cfg, d.name, model, schedules, ranges) for d in bank(cfg)}
    t = lap("resonators", t)
    scans = {label: stability_scan(cfg, sched, *grid) for label, sched in schedules.items()}
    t = lap("envelope_scans", t)
    chains = {
        chain: _chain_report(
            cfg,
            chain,
            grid,
            ranges,
            (resonators, scans["paper"]) if chain == cfg["sensors.speed_chain"] else None,
        )
        for chain in SPEED_CHAINS
    }
    t = lap("chains", t)
    harmonics = [predict_harmonics(cfg, w, W, schedules["auto"]) for w, W in OPERATING_POINTS]
    taus = {
        f"{w:g},{W:.1f}": {label: time_constants(cfg, w, W, schedules[label]) for label in ("paper", "auto")}
        for w, W in OPERATING_POINTS[1:]
    }
    t = lap("harmonics_and_time_constants", t)
    switching = _switching_points(cfg)
    t = lap("switching_points", t)
    rotors = np.asarray(grid[1])
    pick = np.unique(
        np.round(np.linspace(0, rotors.size - 1, min(rotors.size, LIMIT_ROTOR_POINTS))).astype(int)
    )
    limits = limit_scan(cfg, schedules["auto"], grid[0], rotors[pick])
    lap("saturation", t)
    timing["total"] = round(time.perf_counter() - t0, 3)
    return DesignResult(
        cfg,
        model,
        segments,
        schedules,
        resonators,
        chains,
        scans,
        harmonics,
        taus,
        switching,
        limits,
        ranges["omega_range_rad_s"],
        ranges["rotor_range_rad_s"],
        timing,
        measured,
    )
