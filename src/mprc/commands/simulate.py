"""``mprc simulate``: one closed-loop run; writes the time series, a figure and a JSON summary."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from mprc.commands._common import add_config_args, config_from_args, parse_floats, schedules_from_args
from mprc.errors import InputError
from mprc.scenario import RPM, Profile, Scenario


def register(sub) -> None:
    p = sub.add_parser(
        "simulate", help="simulate the servo at constant speed and write time series, figure, summary",
        description="Simulate the gimbal servo in closed loop (C kernel). Writes timeseries.csv "
                    "(or .npz), speed_currents.png and summary.json to --out.")
    add_config_args(p)
    p.add_argument("--speed", type=float, default=1.0, metavar="RAD_S", help="gimbal speed reference [rad/s] (default 1)")
    p.add_argument("--rotor-rpm", type=float, default=0.0, metavar="RPM", help="high-speed rotor speed [rpm] (default 0)")
    p.add_argument("--duration", type=float, default=1.0, metavar="S", help="simulated time [s] (default 1)")
    p.add_argument("--controller", choices=("pi", "mprc"), default="pi",
                   help="pi: PI cascade only; mprc: resonators in both loops beside PI (default pi)")
    p.add_argument("--mprc-on", type=float, default=0.0, metavar="SECONDS",
                   help="with --controller mprc: time the resonators switch on [s] (default 0)")
    p.add_argument("--schedule", default=None, metavar="paper|auto|FILE",
                   help="phase schedules: paper (eqs. 34-36), auto (computed on the discrete loop, as "
                        "`mprc design`) or a TOML file with [schedules.<name>] tables (default: the "
                        "--config file's, else paper)")
    p.add_argument("--harmonics", metavar="F1,F2,...", help="frequencies to analyse [rad/s] "
                   "(default: 6p omega, 12p omega and Omega)")
    p.add_argument("--steady-from", type=float, metavar="S", help="start of the steady-state window [s] "
                   "(default: half the duration)")
    p.add_argument("--record-every", type=int, default=1, metavar="N", help="keep every N-th 20 kHz tick (default 1)")
    p.add_argument("--precision", choices=("double", "float"), default="double",
                   help="scalar type of the controllers (default double)")
    p.add_argument("--format", choices=("csv", "npz"), default="csv", help="time-series file format (default csv)")
    p.add_argument("--out", default="mprc-out/simulate", metavar="DIR", help="output folder (default mprc-out/simulate)")
    p.add_argument("--json", action="store_true", help="print the JSON summary to stdout")
    p.set_defaults(func=run)


def default_harmonics(pole_pairs: int, omega_rad_s: float, rotor_speed_rad_s: float) -> list[float]:
    """The frequencies the resonators target, 6p|omega|, 12p|omega| and |Omega|, and 18p|omega|,
    24p|omega| (the cogging's further multiples: fitted too, so that they do not leak into the
    others), the non-zero ones."""
    freqs = [6 * n * pole_pairs * abs(omega_rad_s) for n in (1, 2, 3, 4)] + [abs(rotor_speed_rad_s)]
    return sorted({f for f in freqs if f > 0})


def run(args) -> int:
    from mprc.simulation import simulate

    cfg = config_from_args(args)
    for name, lo, hi in (("speed", -100.0, 100.0), ("rotor_rpm", 0.0, 1e5), ("duration", 0.0, math.inf),
                         ("mprc_on", 0.0, math.inf)):
        value = getattr(args, name)
        if not (math.isfinite(value) and lo <= value <= hi):
            raise InputError(f"--{name.replace('_', '-')} = {value!r} is invalid: expected a finite number "
                             f"in [{lo:g}, {hi:g}]")
    on = args.mprc_on if args.controller == "mprc" else math.inf
    scenario = Scenario(duration_s=args.duration, speed_ref=Profile.constant(args.speed),
                        rotor_speed=Profile.constant(args.rotor_rpm * RPM), current_mprc_on_s=on,
                        speed_mprc_on_s=on, record_every=args.record_every, steady_from_s=args.steady_from)
    schedules, _ = schedules_from_args(args, cfg)
    t0, t1 = scenario.steady_window_s
    if args.harmonics:
        freqs = parse_floats(args.harmonics, "--harmonics", positive=True)
        short = [f for f in freqs if 2 * math.pi / f > t1 - t0]
        if short:
            raise InputError(f"--harmonics {short[0]:g} rad/s has a period longer than the {t1 - t0:g} s "
                             f"steady window: lengthen --duration or move --steady-from")
    else:
        candidates = default_harmonics(cfg["motor.pole_pairs"], args.speed, args.rotor_rpm * RPM)
        freqs = [f for f in candidates if 2 * math.pi / f <= t1 - t0]
        if len(freqs) < len(candidates):
            print(f"note: {', '.join(f'{f:g}' for f in candidates if f not in freqs)} rad/s left out of the "
                  f"summary: longer in period than the {t1 - t0:g} s steady window", file=sys.stderr)
    result = simulate(cfg, scenario, schedules, precision=args.precision)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    series = result.to_csv(out / "timeseries.csv") if args.format == "csv" else result.to_npz(out / "timeseries.npz")
    figure = out / "speed_currents.png"
    result.plot(figure, title=f"{args.controller.upper()}: omega_ref = {args.speed:g} rad/s, "
                              f"rotor {args.rotor_rpm:g} rpm")
    summary = {"controller": args.controller, "speed_ref_rad_s": args.speed, "rotor_rpm": args.rotor_rpm,
               **result.summary(freqs), "files": {"timeseries": str(series), "figure": str(figure)}}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    if args.json:
        print(json.dumps(summary, indent=1))
    if not result.completed:
        print(f"mprc simulate: the run diverged (the plant state stopped being finite at "
              f"t = {result.t_s[-1]:.4g} s); the records up to there are in {out}", file=sys.stderr)
        return 1
    if args.json:
        return 0
    lo, hi = summary["speed_range_rad_s"]
    print(f"{args.controller.upper()} at {args.speed:g} rad/s, rotor {args.rotor_rpm:g} rpm, {args.duration:g} s")
    print(f"  mean speed {summary['mean_speed_rad_s']:.6f} rad/s, range [{lo:.6f}, {hi:.6f}] over "
          f"{summary['window_s'][0]:g}-{summary['window_s'][1]:g} s")
    for h in summary["speed_harmonics"]:
        print(f"  speed harmonic {h['frequency_rad_s']:9.2f} rad/s: {h['amplitude_rad_s']:.3e} rad/s")
    if result.faults:
        print(f"  controller faults: {', '.join(result.faults)}")
    print(f"wrote {series}, {figure}, {out / 'summary.json'}")
    return 0
