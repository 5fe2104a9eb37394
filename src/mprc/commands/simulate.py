"""``mprc simulate``: one closed-loop run; writes the time series, a figure and a JSON summary."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
from pathlib import Path

from mprc.commands._common import add_config_args, add_schedule_arg, config_from_args, parse_floats, schedules_from_args
from mprc.errors import InputError
from mprc.scenario import RPM, Profile, Scenario


def register(sub) -> None:
    p = sub.add_parser(
        "simulate", help="simulate the servo at constant speed and write time series, figure, summary",
        description="Simulate the gimbal servo in closed loop (C kernel). Writes timeseries.csv "
                    "(or .npz), speed_currents.png and summary.json to --out.")
    add_config_args(p)
    p.add_argument("--speed", default="1", metavar="RAD_S|PROFILE",
                   help="gimbal speed reference [rad/s] (default 1), or a profile: sine:AMP,HZ[,OFFSET] "
                        "(case 4: sine:1,3), steps:T=V,T=V,... or ramps:T=V,T=V,... (T in s)")
    p.add_argument("--rotor-rpm", default="0", metavar="RPM|PROFILE",
                   help="high-speed rotor speed [rpm] (default 0), or a profile as for --speed")
    p.add_argument("--duration", type=float, default=1.0, metavar="S", help="simulated time [s] (default 1)")
    p.add_argument("--controller", choices=("pi", "mprc"), default="pi",
                   help="pi: PI cascade only; mprc: resonators in both loops beside PI (default pi)")
    p.add_argument("--mprc-on", type=float, default=0.0, metavar="SECONDS",
                   help="with --controller mprc: time the resonators switch on [s] (default 0)")
    add_schedule_arg(p)
    p.add_argument("--harmonics", metavar="F1,F2,...", help="frequencies to analyse [rad/s] "
                   "(default at constant speeds: 6p omega and its multiples up to 24p omega, and Omega; "
                   "with a profile: none, the summary's speed_orders track the ripple by angle)")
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
    for name in ("duration", "mprc_on"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value >= 0):
            raise InputError(f"--{name.replace('_', '-')} = {value!r} is invalid: expected a finite number >= 0")
    speed = Profile.parse(args.speed, "--speed")
    rotor = Profile.parse(args.rotor_rpm, "--rotor-rpm", RPM)
    grid = np.linspace(0.0, args.duration, 10001)
    for option, profile, lo, hi, unit in (("--speed", speed, -100.0, 100.0, 1.0), ("--rotor-rpm", rotor, 0.0, 1e5, RPM)):
        values = profile(grid) / unit
        if values.min() < lo or values.max() > hi:
            raise InputError(f"{option} {getattr(args, option[2:].replace('-', '_'))!r} is invalid: it reaches "
                             f"{values.min() if values.min() < lo else values.max():g}, expected values in [{lo:g}, {hi:g}]")
    on = args.mprc_on if args.controller == "mprc" else math.inf
    scenario = Scenario(duration_s=args.duration, speed_ref=speed, rotor_speed=rotor, current_mprc_on_s=on,
                        speed_mprc_on_s=on, record_every=args.record_every, steady_from_s=args.steady_from)
    schedules, _ = schedules_from_args(args, cfg)
    t0, t1 = scenario.steady_window_s
    if args.harmonics:
        freqs = parse_floats(args.harmonics, "--harmonics", positive=True)
        short = [f for f in freqs if 2 * math.pi / f > t1 - t0]
        if short:
            raise InputError(f"--harmonics {short[0]:g} rad/s has a period longer than the {t1 - t0:g} s "
                             f"steady window: lengthen --duration or move --steady-from")
    elif not (speed.is_constant and rotor.is_constant):
        freqs = []  # the frequencies move: the summary's speed_orders track them instead
    else:
        candidates = default_harmonics(cfg["motor.pole_pairs"], speed.points[0][1], rotor.points[0][1])
        freqs = [f for f in candidates if 2 * math.pi / f <= t1 - t0]
        if len(freqs) < len(candidates):
            print(f"note: {', '.join(f'{f:g}' for f in candidates if f not in freqs)} rad/s left out of the "
                  f"summary: longer in period than the {t1 - t0:g} s steady window", file=sys.stderr)
    result = simulate(cfg, scenario, schedules, precision=args.precision)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    series = result.to_csv(out / "timeseries.csv") if args.format == "csv" else result.to_npz(out / "timeseries.npz")
    figure = out / "speed_currents.png"
    result.plot(figure, title=f"{args.controller.upper()}: omega_ref {args.speed} rad/s, rotor {args.rotor_rpm} rpm")
    summary = {"controller": args.controller, "speed_ref": args.speed, "rotor_rpm": args.rotor_rpm,
               **result.summary(freqs), "files": {"timeseries": str(series), "figure": str(figure)}}
    if result.completed:
        summary["speed_orders"] = result.orders()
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
    print(f"{args.controller.upper()}: omega_ref {args.speed} rad/s, rotor {args.rotor_rpm} rpm, {args.duration:g} s")
    print(f"  mean speed {summary['mean_speed_rad_s']:.6f} rad/s, range [{lo:.6f}, {hi:.6f}] over "
          f"{summary['window_s'][0]:g}-{summary['window_s'][1]:g} s")
    for h in summary["speed_harmonics"]:
        print(f"  speed harmonic {h['frequency_rad_s']:9.2f} rad/s: {h['amplitude_rad_s']:.3e} rad/s")
    for o in summary["speed_orders"]:
        print(f"  speed ripple in {o['order']:11s} (mean {o['mean_frequency_rad_s']:8.2f} rad/s): "
              f"{o['amplitude_rad_s']:.3e} rad/s")
    if result.faults:
        print(f"  controller faults: {', '.join(result.faults)}")
    print(f"wrote {series}, {figure}, {out / 'summary.json'}")
    return 0
