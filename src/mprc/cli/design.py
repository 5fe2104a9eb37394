"""``mprc design``: the paper's section 3 for a configuration: loop phases, schedules, margins, envelope, figures."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from mprc.cli._common import add_config_args, add_controller_arg, check_new_file, config_from_args
from mprc.errors import InputError
from mprc.outputs import Staging
from mprc.units import RPM
from mprc.config.schedules import GIMBAL_RANGE_RAD_S, ROTOR_RANGE_RAD_S
from mprc.controllers.methods import REGISTRY, names

#: the methods `mprc design` designs phase schedules for (`Method.designs_schedules`)
SCHEDULED = tuple(n for n in names("design") if REGISTRY[n].designs_schedules)


def register(sub) -> None:
    p = sub.add_parser(
        "design",
        help="phase schedules, stability margins and envelope verdict of the MPRC design, with figures",
        description="Compute arg G' of each resonator's loop (continuous or discrete), the paper's and the "
        "automatic phase schedules and their margins to +-90 degrees (eqs. 23, 33), the largest "
        "stable gains, the stability of the complete discrete loop over the envelope (default "
        "omega in [0.1, 2] and Omega in [0, 1100] rad/s), the predicted harmonics, and where "
        "the design needs more voltage or current than the inverter and speed.i_q_max_A give "
        "(saturates). Writes fig8_bode.png, schedules.png, stability_map.png, root_locus.png "
        "and summary.json to --out. The envelope verdict (of the automatic schedules, of the "
        "paper's when a resonator row runs them, and of the piecewise ones with --segments) is "
        "stable, marginal (every point stable, but the slowest mode's time constant above "
        "mprc.marginal_time_constant_s) or unstable, and decides the exit code: 0 stable or "
        "marginal, 1 unstable (unless --allow-unstable), 2 bad input.",
    )
    add_config_args(p)
    add_controller_arg(
        p,
        "design",
        "mprc",
        "the method whose design is analysed",
        ". mprc: "
        "the resonator bank's design; a bank without phase shift (theta = 0 at every speed): its "
        "envelope scan (summary.json only; exit code 1 where it is unstable, unless "
        "--allow-unstable); eso: the disturbance observer's loop (stability and phase margin) "
        "and rc: the repetitive controller's per-harmonic condition, over the envelope's grid on "
        "the discrete loop (summary.json only; an unstable eso or rc design is bad input, exit "
        "code 2)",
    )
    p.add_argument(
        "--model",
        choices=("discrete", "continuous"),
        default=None,
        help="loop model of arg G' for the automatic schedules and the margins (default discrete: "
        "the simulator's sampling, holds and delays; the envelope scan is always discrete); with a "
        "method whose bank runs designed phase schedules (" + ", ".join(SCHEDULED) + ")",
    )
    p.add_argument(
        "--segments",
        type=int,
        default=None,
        metavar="N",
        help="also design the best piecewise-constant schedules with N segments (the paper's style; "
        "with " + ", ".join(SCHEDULED) + ")",
    )
    p.add_argument(
        "--omega-max",
        type=float,
        default=GIMBAL_RANGE_RAD_S[1],
        metavar="RAD_S",
        help=f"largest gimbal speed |omega| of the envelope [rad/s] (default {GIMBAL_RANGE_RAD_S[1]:g}; "
        f"it starts at {GIMBAL_RANGE_RAD_S[0]:g}, where the gimbal resonators fade out)",
    )
    p.add_argument(
        "--rotor-rpm-max",
        type=float,
        default=ROTOR_RANGE_RAD_S[1] / RPM,
        metavar="RPM",
        help=f"largest rotor speed Omega of the envelope [rpm] (default {ROTOR_RANGE_RAD_S[1] / RPM:.0f}, "
        f"{ROTOR_RANGE_RAD_S[1]:g} rad/s; it starts at 0)",
    )
    p.add_argument(
        "--save-schedules",
        metavar="FILE",
        default=None,
        help="write the automatic schedules as TOML ([schedules.<name>] tables) for "
        "`mprc simulate --schedule FILE`, with the [design] table: the envelope, the "
        "stability verdict, the worst spectral radius and saturates (with " + ", ".join(SCHEDULED) + ")",
    )
    p.add_argument(
        "--frf",
        metavar="FILE",
        default=None,
        help="design the automatic schedules from measured frequency responses (frf.csv of `mprc identify`: "
        "columns loop,frequency_rad_s,gain,phase_rad,coherence,gain_ci_low,gain_ci_high,phase_ci_rad; loops "
        "speed_plant, current injected at the current reference -> speed with the speed loop closed, and "
        "current_closed, the closed current loop): arg G' of "
        "each resonator's loop at each table point is computed from them and the configured PIs, "
        "interpolated in log frequency, and theta = -arg G' plus the model's large-gain correction, whose "
        "bound shrinks by the phase's 95 %% half-width. summary.json gets the key frf: per resonator "
        "plant_phase_measured_deg, phase_ci_deg and margin_auto_measured_deg (90 - |arg G' + theta| less "
        "the half-width), disagreements (each resonator and frequency where the modelled arg G' lies outside "
        "the measured one's interval, with exceeds_margin: the difference is larger than that margin) and "
        "verdict (agrees, disagrees, or disagrees beyond the margin). A file with a missing "
        "column or loop, a frequency that does not increase, or a band that misses a resonator frequency "
        "is bad input (with " + ", ".join(SCHEDULED) + ")",
    )
    p.add_argument(
        "--frf-min-coherence",
        type=float,
        default=0.9,
        metavar="G2",
        help="with --frf: the points of FILE whose coherence is below G2 are left out and the phase is "
        "interpolated across them (default 0.9; a ripple at a measured frequency swamps the excitation there)",
    )
    p.add_argument("--force", action="store_true", help="with --save-schedules: replace an existing FILE")
    p.add_argument(
        "--out", default="mprc-out/design", metavar="DIR", help="output folder (default mprc-out/design)"
    )
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--json", action="store_true", help="print the JSON summary to stdout")
    p.add_argument(
        "--allow-unstable", action="store_true", help="exit 0 even when the envelope verdict is unstable"
    )
    p.set_defaults(func=run)


#: the options that design a bank's phase schedules (`Method.designs_schedules`): argument name -> option
SCHEDULE_OPTIONS = {
    "model": "--model",
    "segments": "--segments",
    "save_schedules": "--save-schedules",
    "frf": "--frf",
}


def _check_schedule_options(args) -> None:
    """InputError naming the first of `SCHEDULE_OPTIONS` given with a method whose bank runs no designed
    phase schedules (`Method.designs_schedules`), which would ignore it."""
    if REGISTRY[args.controller].designs_schedules:
        return
    for dest, option in SCHEDULE_OPTIONS.items():
        value = getattr(args, dest)
        if value is not None:
            raise InputError(
                f"{option} = {value!r} is invalid with --controller {args.controller}: it applies to a bank's "
                f"designed phase schedules, expected only with --controller {' or '.join(SCHEDULED)}"
            )


#: the files `mprc design` writes into --out (a run replaces all of them: figures it skips are removed)
FILES = ("fig8_bode.png", "schedules.png", "stability_map.png", "root_locus.png", "summary.json")


def run(args) -> int:
    from mprc.config.capacities import SCHEDULE_MAX
    from mprc.analysis.design import design
    from mprc.config.schedules import save_schedules

    _check_schedule_options(args)
    cfg = config_from_args(args)
    if args.segments is not None and not 1 <= args.segments <= SCHEDULE_MAX:
        raise InputError(
            f"--segments = {args.segments} is invalid: expected an integer in [1, {SCHEDULE_MAX}]"
        )
    ranges = _envelope(cfg, args)
    method = REGISTRY[args.controller]
    if method.phase == "zero":
        return _zero_phase(cfg, args, ranges)
    if "envelope" not in method.checks:
        return _alternative(cfg, args, ranges)
    measured = _measured(cfg, args.frf, args.frf_min_coherence, ranges) if args.frf else None
    saved = (
        check_new_file("--save-schedules", args.save_schedules, args.force) if args.save_schedules else None
    )
    with Staging(args.out, FILES) as stage:  # the folder is checked (and made) before the work
        bar = _progress_bar(args)
        try:
            result = design(
                cfg,
                args.model or "discrete",
                args.segments,
                progress=bar and (lambda stage: bar.update()),
                measured=measured,
                **ranges,
            )
        finally:
            if bar is not None:
                bar.close()
        out = stage.out_dir
        summary = result.summary()
        files = (
            {}
            if args.no_figures
            else {k: str(out / Path(v).name) for k, v in result.figures(stage.path).items()}
        )
        if saved:
            files["saved_schedules"] = str(saved)
        summary["files"] = {**files, "summary": str(out / "summary.json")}
        summary.update(result.verdict_summary())  # appended: the keys before are as they were
        if measured is not None:
            summary["frf"] = {"file": str(args.frf), **result.frf_summary()}
        (stage.path / "summary.json").write_text(json.dumps(summary, indent=1))
        stage.commit()
    if saved:  # after the folder's files: a run stopped before this leaves no schedules behind
        try:
            save_schedules(result.schedules["auto"], saved, result.record())
        except OSError as exc:
            raise InputError(f"--save-schedules {str(saved)!r} cannot be written: {exc.strerror}") from None
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        _print_table(summary)
        if measured is not None:
            _print_frf(summary["frf"])
        print(f"wrote {', '.join(summary['files'].values())}")
    return _exit_code(summary, args.allow_unstable)


def _measured(cfg, path: str, min_coherence: float, ranges: dict) -> dict:
    """The responses of ``--frf`` (`read_frf`), checked to cover every automatic table's frequencies."""
    from mprc.analysis.auto_schedule import check_measured_band
    from mprc.config.frf_file import read_frf

    if not (math.isfinite(min_coherence) and 0 <= min_coherence <= 1):
        raise InputError(f"--frf-min-coherence = {min_coherence:g} is invalid: expected a number in [0, 1]")
    measured = read_frf(path, min_coherence)
    check_measured_band(cfg, measured, ranges)
    return measured


def _print_frf(frf: dict) -> None:
    print(f"measured response {frf['file']}: {frf['verdict']} with the model")
    for name, r in frf["resonators"].items():
        m = r["margin_auto_measured_min_deg"]
        print(f"  {name:16s} margin with the measured phase {m['value']:5.1f}° at {m['at_rad_s']:.0f} rad/s")
    by_name: dict[str, list] = {}
    for d in frf["disagreements"]:
        by_name.setdefault(d["resonator"], []).append(d)
    for name, rows in by_name.items():
        worst = max(rows, key=lambda d: abs(d["difference_deg"]))
        print(
            f"  {name}: measured and modelled arg G' disagree at {len(rows)} points, "
            f"{rows[0]['frequency_rad_s']:.1f}-{rows[-1]['frequency_rad_s']:.1f} rad/s; the most at "
            f"{worst['frequency_rad_s']:.1f} rad/s: {worst['measured_deg']:+.1f}° vs {worst['modelled_deg']:+.1f}° "
            f"(interval +-{worst['phase_ci_deg']:.1f}°, margin {worst['margin_deg']:.1f}°"
            + (", EXCEEDS IT)" if any(d["exceeds_margin"] for d in rows) else ")")
        )


def _exit_code(summary: dict, allow_unstable: bool) -> int:
    """1 (with a line on stderr) when the envelope verdict is unstable, unless ``allow_unstable``."""
    if summary["verdict"] != "unstable" or allow_unstable:
        return 0
    bad = [label for label, v in summary["verdicts"].items() if v["judged"] and v["verdict"] == "unstable"]
    worst = [f"{label} (worst rho {summary['scan'][label]['worst']['spectral_radius']:.5f})" for label in bad]
    print(
        f"mprc design: the envelope is unstable with the {', '.join(worst)} schedules (--allow-unstable to "
        f"accept)",
        file=sys.stderr,
    )
    return 1


def _alternative(cfg, args, ranges: dict) -> int:
    """``--controller eso`` or ``rc``: its analysis (`mprc.analysis.alternatives`) over a 5 x 5 grid of
    the envelope (omega; for rc Omega too), written to summary.json and printed."""
    import numpy as np

    from mprc.analysis.alternatives import eso_loop, rc_check, rc_unstable_message

    omegas = np.linspace(*ranges["omega_range_rad_s"], 5)
    rotors = np.linspace(max(ranges["rotor_range_rad_s"][1] / 5, 1.0), ranges["rotor_range_rad_s"][1], 5)
    points, bad = [], None
    if "eso_loop" in REGISTRY[args.controller].checks:
        from mprc.controllers.from_config import eso_harmonics

        # the observer's resonant terms at the frequencies of each point (the rotor's only with an external one)
        external = any(angle == "external" for angle, _ in eso_harmonics(cfg))
        for w in omegas:
            for W in rotors if external else (0.0,):
                e = eso_loop(cfg, float(w), rotor_speed_rad_s=float(W))
                points.append(
                    {
                        "omega_rad_s": float(w),
                        **({"rotor_speed_rad_s": float(W)} if external else {}),
                        "spectral_radius": e.spectral_radius,
                        "phase_margin_deg": e.phase_margin_deg,
                        "crossover_rad_s": e.crossover_rad_s,
                        "gain_margin_db": e.gain_margin_db if math.isfinite(e.gain_margin_db) else None,
                        "harmonics_rad_s": list(e.harmonics_rad_s),
                        "observer_radius": e.observer_radius,
                        "observer_placed_radius": e.observer_placed_radius,
                    }
                )
                at = f"omega {w:g} rad/s" + (f", Omega {W:.0f} rad/s" if external else "")
                if not e.stable and bad is None:
                    bad = (
                        f"eso.bandwidth_rad_s = {cfg['eso.bandwidth_rad_s']:g} with eso.harmonics = "
                        f"{cfg['eso.harmonics']!r} makes the loop unstable at {at} (spectral radius "
                        f"{e.spectral_radius:.4f}); expected below 1"
                    )
                elif not e.observer_well_placed and bad is None:
                    bad = (
                        f"eso.harmonics = {cfg['eso.harmonics']!r} crowds the observer's resonant terms at {at} "
                        f"({', '.join(f'{h:.0f}' for h in e.harmonics_rad_s)} rad/s): its largest pole is at "
                        f"{e.observer_radius:.4f} where the gains place {e.observer_placed_radius:.4f}; expected "
                        f"terms farther apart and from Nyquist (fewer orders or a larger eso.harmonic_min_rad_s)"
                    )
    else:
        for w in omegas:
            for W in rotors:
                c = rc_check(cfg, float(w), float(W))
                wh, f = c.worst
                points.append(
                    {
                        "omega_rad_s": float(w),
                        "rotor_speed_rad_s": float(W),
                        "tables": list(c.angles),
                        "worst_frequency_rad_s": wh,
                        "worst_factor": f,
                        "bins_per_sample": list(c.bins_per_sample),
                    }
                )
                if not c.stable and bad is None:
                    bad = rc_unstable_message(cfg, c, float(w), float(W))
    summary = {
        "controller": args.controller,
        "envelope": {k: list(v) for k, v in ranges.items()},
        "points": points,
        "stable": bad is None,
    }
    with Staging(args.out, FILES) as stage:
        (stage.path / "summary.json").write_text(json.dumps(summary, indent=1))
        stage.commit()
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        key = "phase_margin_deg" if "eso_loop" in REGISTRY[args.controller].checks else "worst_factor"
        vals = [p[key] for p in points]
        print(
            f"{args.controller} on the discrete loop over {len(points)} points: {key} from {min(vals):.4g} to "
            f"{max(vals):.4g}; {'stable' if bad is None else 'UNSTABLE'}"
        )
    if bad is not None:
        raise InputError(bad)
    return 0


def _zero_phase(cfg, args, ranges: dict) -> int:
    """A method whose bank runs theta = 0 at every speed (`mprc.controllers.methods.Method.phase`): the
    stability scan of its loop over the envelope (`mprc.analysis.method_scan`), written to summary.json and
    printed with where it is unstable; exit code 1 when it is, unless --allow-unstable."""
    from mprc.analysis.method_scan import method_scan, scan_line

    summary = {**method_scan(cfg, args.controller, **ranges), "theta_rad": 0.0}
    with Staging(args.out, FILES) as stage:
        (stage.path / "summary.json").write_text(json.dumps(summary, indent=1))
        stage.commit()
    line = f"{scan_line(summary)} (theta = 0 at every speed)"
    print(json.dumps(summary, indent=1) if args.json else line)
    if not summary["stable"] and not args.allow_unstable:
        print(
            f"mprc design: the {args.controller} loop is unstable in the envelope (--allow-unstable to accept)",
            file=sys.stderr,
        )
        return 1
    return 0


def _envelope(cfg, args) -> dict:
    """The envelope of --omega-max and --rotor-rpm-max, each checked against its loop's Nyquist frequency."""
    lo = GIMBAL_RANGE_RAD_S[0]
    nyquist = math.pi / cfg.T_speed_s  # the speed loop's; the 60 omega resonator runs at 6 p omega
    omega_top = nyquist / (6 * cfg["motor.pole_pairs"])
    if not (math.isfinite(args.omega_max) and lo < args.omega_max < omega_top):
        raise InputError(
            f"--omega-max {args.omega_max:g} is invalid: expected a gimbal speed above {lo:g} and "
            f"below {omega_top:.3g} rad/s (where 6 p omega reaches the speed loop's Nyquist frequency)"
        )
    if not (math.isfinite(args.rotor_rpm_max) and 0 < args.rotor_rpm_max * RPM < nyquist):
        raise InputError(
            f"--rotor-rpm-max {args.rotor_rpm_max:g} is invalid: expected a rotor speed above 0 and "
            f"below {nyquist / RPM:.0f} rpm (the speed loop's Nyquist frequency)"
        )
    return {"omega_range_rad_s": (lo, args.omega_max), "rotor_range_rad_s": (0.0, args.rotor_rpm_max * RPM)}


def _progress_bar(args):
    """A bar over the design's stages on stderr, when stderr is a terminal and the output is not --json."""
    if args.json or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    from mprc.analysis.design import STAGES

    return tqdm(total=len(STAGES), desc="designing", unit="stage", file=sys.stderr, leave=False)


def _fmt_interval(intervals) -> str:
    return ", ".join(f"{a:.0f}-{b:.0f}" for a, b in intervals) or "nowhere"


def _print_table(s: dict) -> None:
    c = s["config"]
    print(
        f"MPRC design, {s['model']} model: speed chain {c['sensors.speed_chain']}, {c['sampling.f_speed_Hz']:g} Hz "
        f"speed loop, eps_i {c['mprc.eps_i']:g}, eps_v {c['mprc.eps_v']:g}, eps_Omega {c['mprc.eps_Omega']:g}"
    )
    phase = "arg G' [deg]"
    print(
        f"{'resonator':16s} {'range [rad/s]':>14s} {phase:>16s} {'margin paper':>13s} {'margin auto':>12s} "
        f"{'largest stable eps (paper / auto)':>36s}"
    )
    for name, r in s["resonators"].items():
        f, ph = r["frequency_rad_s"], r["plant_phase_deg"]
        lim = r["stable_eps"]
        field = r["gain_field"].split(".")[-1]
        print(
            f"{name:16s} {f[0]:6.0f}-{f[-1]:<7.0f} {min(ph):+7.1f}..{max(ph):+6.1f} "
            f"{r['margin_paper_min_deg']['value']:12.1f}° {r['margin_auto_min_deg']['value']:11.1f}° "
            f"{field} {_num(lim['paper_min']['value'])} / {_num(lim['auto_min']['value'])} "
            f"(configured {lim['configured']:g})"
        )
        if "margin_auto_discrete_min_deg" in r:
            print(
                f"{'':16s} in the discrete loop: margin paper {r['margin_paper_discrete_min_deg']['value']:.1f}°, "
                f"auto {r['margin_auto_discrete_min_deg']['value']:.1f}°"
            )
        if r["paper_admissible_rad_s"] != [[f[0], f[-1]]]:
            print(
                f"{'':16s} paper schedule meets eq. 23/33 only at {_fmt_interval(r['paper_admissible_rad_s'])} rad/s"
            )
    for label in [k for k in ("paper", "auto", "piecewise") if k in s["scan"]]:
        scan = s["scan"][label]
        w = scan["worst"]
        a = scan["worst_apart"]
        print(
            f"envelope, {label} schedules: {s['verdicts'][label]['verdict'].upper()}; worst rho = "
            f"{w['spectral_radius']:.5f} at omega {w['omega_rad_s']:.2f}, Omega {w['Omega_rad_s']:.0f} rad/s "
            f"({w['mode']})"
            + (f"; away from the coincidences {a['spectral_radius']:.5f} ({a['mode']})" if a else "")
        )
    for line in s["warnings"] + [
        f"{label} schedules {v['message']}"
        for label, v in s["verdicts"].items()
        if v["verdict"] == "marginal"
    ]:
        print(f"warning: {line}")
    print("speed chains (paper's gains and schedules):")
    for chain, r in s["chains"].items():
        pi = r["speed_pi"]
        rot = r.get("speed_ext_1")
        if rot is None:
            print(
                f"  {chain:20s} PI: PM {pi['phase_margin_deg']:5.1f}°, GM {_num(pi['gain_margin'])}; envelope "
                f"{'stable' if r['envelope_paper']['stable'] else 'UNSTABLE'}"
            )
            continue
        print(
            f"  {chain:20s} PI: PM {pi['phase_margin_deg']:5.1f}°, GM {_num(pi['gain_margin'])}; rotor margin "
            f"{rot['margin_paper_min_deg']['value']:+6.1f}° (holds at {_fmt_interval(rot['paper_admissible_rad_s'])}"
            f"), eps_Omega limit {_num(rot['largest_stable_eps_paper_min']['value'])}; envelope "
            f"{'stable' if r['envelope_paper']['stable'] else 'UNSTABLE'}"
        )
    env, sat = s["envelope"], s["saturation"]
    big = sat["largest_voltage"]
    print(
        f"envelope omega {env['omega_range_rad_s'][0]:g}-{env['omega_range_rad_s'][1]:g} rad/s, Omega "
        f"{env['rotor_range_rad_s'][0]:g}-{env['rotor_range_rad_s'][1]:.0f} rad/s: "
        + (
            f"SATURATES at {sat['points_saturating']} of {sat['points']} points"
            if env["saturates"]
            else "within the limits"
        )
        + f" (needs up to {_num(big['voltage_V'])} V of {_num(sat['voltage_limit_V'])} V and "
        f"{_num(big['current_A'])} A of {sat['current_limit_A']:g} A, at omega {big['omega_rad_s']:.2f}, "
        f"Omega {big['Omega_rad_s']:.0f} rad/s)"
    )
    print("predicted harmonics (auto schedules), amplitude PI -> MPRC+PI:")
    for h in s["harmonics"]:
        rows = [
            r
            for r in h["harmonics"]
            if r["signal"] == "omega_rad_s" and any(src in ("cogging 1", "gyro") for src in r["sources"])
        ]
        parts = [
            f"{r['frequency_rad_s']:.0f} rad/s {r['pi']:.2e} -> {_num(r['mprc'])} "
            f"({_num(r['suppression_dB'], '.0f')} dB)"
            for r in rows
        ]
        print(f"  omega {h['omega_rad_s']:g}, Omega {h['Omega_rad_s']:.1f}: speed " + "; ".join(parts))
    print(f"time: {s['timing_s']['total']:.1f} s")


def _num(x, fmt: str = ".3g") -> str:
    return "inf" if x is None else format(x, fmt)
