"""``mprc simulate``: one closed-loop run; writes the time series, a figure and a JSON summary."""

from __future__ import annotations

import json
import math
import sys

from mprc.cli._common import (
    add_config_args,
    add_controller_arg,
    add_schedule_arg,
    config_from_args,
    design_record,
    parse_floats,
    schedules_with_sources,
)
from mprc.config import parse_overrides
from mprc.errors import InputError
from mprc.harmonics import left_out_note, summary_harmonics
from mprc.interrupts import deferred_interrupt
from mprc.outputs import Staging
from mprc.excitation import Excitation
from mprc.sim.recording import FORMATS, Recorder, SeriesWriter, recorded_channels
from mprc.sim.result import Result
from mprc.controllers.methods import REGISTRY
from mprc.controllers.schedule_choice import method_schedules
from mprc.sim.scenario import scenario_from_options

#: runs longer than this [s] record every speed period by default instead of every tick
LONG_RUN_S = 5.0
#: about the most points per line of the figure
PLOT_POINTS = 100_000
#: the channels the summary reads (`Result.summary`, `Result.orders`)
SUMMARY_CHANNELS = ("t_s", "omega_rad_s", "omega_ref_rad_s", "theta_rad", "i_d_A", "i_q_A", "rotor_angle_rad")


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the servo at constant speed and write time series, figure, summary",
        description="Simulate the gimbal servo in closed loop (C kernel). Writes timeseries.csv "
        "(or .npz, .parquet), speed_currents.png and summary.json to --out, each complete: they "
        "appear together when the run ends (Ctrl-C keeps what ran, exit code 130). The summary's "
        "verdict (settled, limit_cycle, diverging, diverged) decides the exit code: 0 settled, "
        "1 otherwise (unless --allow-unsettled), 2 bad input.",
    )
    add_config_args(p)
    p.add_argument(
        "--plant-set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="a plant mismatch: override one field of the simulated plant only (motor, gimbal, "
        "disturbances, sensors, delays), e.g. --plant-set gimbal.J_kgm2=0.0264; the controller, "
        "its gains and schedules (--schedule auto too) stay designed on the configuration "
        "without it (repeatable; as a sweep's mismatch = true)",
    )
    p.add_argument(
        "--speed",
        default="1",
        metavar="RAD_S|PROFILE",
        help="gimbal speed reference [rad/s] (default 1), or a profile: sine:AMP,HZ[,OFFSET] "
        "(case 4: sine:1,3), steps:T=V,T=V,... or ramps:T=V,T=V,... (T in s)",
    )
    p.add_argument(
        "--rotor-rpm",
        default="0",
        metavar="RPM|PROFILE",
        help="high-speed rotor speed [rpm] (default 0), or a profile as for --speed",
    )
    p.add_argument("--duration", type=float, default=1.0, metavar="S", help="simulated time [s] (default 1)")
    add_controller_arg(
        p,
        "simulate",
        "pi",
        "the method",
        " (ff needs ff.table_A: mprc calibrate --save FILE, then --config FILE)",
    )
    p.add_argument(
        "--on",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="time the controller's compensation switches on [s] (default 0; pi switches nothing on)",
    )
    add_schedule_arg(p)
    p.add_argument(
        "--harmonics",
        metavar="F1,F2,...",
        help="frequencies to analyse [rad/s] "
        "(default at constant speeds: 6p omega and its multiples up to 24p omega, and Omega; "
        "with a profile: none, the summary's speed_orders track the ripple by angle)",
    )
    p.add_argument(
        "--steady-from",
        type=float,
        metavar="S",
        help="start of the steady-state window [s] (default: half the duration)",
    )
    p.add_argument(
        "--record-every",
        type=int,
        default=None,
        metavar="N",
        help=f"keep every N-th 20 kHz tick in the time-series file (default: every tick for runs up "
        f"to {LONG_RUN_S:g} s, every speed period (1 kHz) beyond; the summary and the verdict "
        f"use every tick whatever N is)",
    )
    p.add_argument(
        "--precision",
        choices=("double", "float"),
        default="double",
        help="scalar type of the controllers (default double)",
    )
    p.add_argument(
        "--format",
        choices=FORMATS,
        default="csv",
        help="time-series file format (default csv; parquet and npz keep the metadata too)",
    )
    p.add_argument(
        "--allow-unsettled",
        action="store_true",
        help="exit 0 even when the run does not settle (a limit cycle or a growing error)",
    )
    p.add_argument(
        "--out", default="mprc-out/simulate", metavar="DIR", help="output folder (default mprc-out/simulate)"
    )
    p.add_argument(
        "--excite",
        metavar="SPEC",
        help="inject an excitation to measure a frequency response, recorded as the time series' "
        "excitation column: KIND:at=AT,amplitude=A,band=LO-HI,duration=S[,start=S,...] with KIND stepped-sine, "
        "chirp, prbs or multisine, AT speed_ref [rad/s], current_ref [A] or torque [N m], the band in rad/s; "
        "per kind ppd=, settle=, dwell= (stepped sine), order=, divider= (prbs), lines= (multisine)",
    )
    p.add_argument("--json", action="store_true", help="print the JSON summary to stdout")
    p.set_defaults(func=run)


def plant_from_args(args, cfg):
    """The simulated plant: ``cfg`` with the ``--plant-set`` fields (``cfg`` itself without them).
    InputError for a key of the controller or the drive (`mprc.studies.sweeps.spec.is_controller_key`),
    which the plant does not read: it belongs in --set."""
    from mprc.studies.sweeps.spec import is_controller_key

    overrides = parse_overrides(args.plant_set, "--plant-set")
    for key in overrides:
        if is_controller_key(key):
            raise InputError(
                f"--plant-set {key} is a field of the controller or the drive, not of the plant: "
                f"expected --set {key}=..."
            )
    return cfg.replace(overrides) if overrides else cfg


def run(args) -> int:
    from mprc.analysis.scenario_checks import (
        check_before_run,
        scenario_warnings,
    )  # the analysis: only when a command runs

    cfg = config_from_args(args)  # the controller's design (and the plant's, but for --plant-set)
    plant = plant_from_args(args, cfg)
    if args.record_every is not None and args.record_every < 1:
        raise InputError(f"--record-every = {args.record_every} is invalid: expected an integer >= 1")
    every = args.record_every or (
        1 if args.duration > 0 and args.duration <= LONG_RUN_S else cfg.speed_divider
    )
    scenario = scenario_from_options(
        args.duration,
        args.speed,
        args.rotor_rpm,
        args.controller,
        args.on,
        every,
        args.steady_from,
        excitation=Excitation.parse(args.excite) if args.excite else None,
    )
    speed, rotor = scenario.speed_ref, scenario.rotor_speed
    schedules, sources, missing = schedules_with_sources(args, cfg)
    t0, t1 = scenario.steady_window_s
    if args.harmonics:
        freqs = parse_floats(args.harmonics, "--harmonics", positive=True)
        short = [f for f in freqs if 2 * math.pi / f > t1 - t0]
        if short:
            raise InputError(
                f"--harmonics {short[0]:g} rad/s has a period longer than the {t1 - t0:g} s "
                f"steady window: lengthen --duration or move --steady-from"
            )
    check_before_run(cfg, scenario)  # the method's checks that refuse a run (mprc.controllers.methods)
    _check_run(plant, cfg, scenario, schedules, args.precision)
    # every refusal is out: the analysis and its notes and warnings follow
    if not args.harmonics and not (speed.is_constant and rotor.is_constant):
        freqs = []  # the frequencies move: the summary's speed_orders track them instead
    elif not args.harmonics:
        freqs, left_out = summary_harmonics(plant, speed.points[0][1], rotor.points[0][1], t1 - t0)
        if left_out:
            print(left_out_note(left_out, t1 - t0, "the summary", "steady window"), file=sys.stderr)
    method = REGISTRY[scenario.method]
    bank = method.uses_bank
    if method.phase == "zero":  # its bank runs theta = 0, whatever the schedules given
        sources, missing = dict.fromkeys(sources, f"theta = 0 at every speed ({method.name})"), []
    warnings = scenario_warnings(
        cfg, scenario, method_schedules(cfg, method, schedules), bank, design_record(args)
    )
    if bank and missing:
        whose = "it runs its row's" if len(missing) == 1 else "they run their rows'"
        kinds = sorted({sources[name].split()[0] for name in missing})
        warnings.append(
            f"the schedule file {args.schedule or args.config} has no [schedules.<name>] table for "
            f"{', '.join(missing)}: {whose} own ({', '.join(kinds)})"
        )
    for w in warnings:
        print(f"mprc simulate: warning: {w}", file=sys.stderr)
    # Ctrl-C stops the simulation after the kernel call under way (at most WINDOWS_PER_CALL windows), and the
    # files of what ran are finished
    with (
        deferred_interrupt() as interrupted,
        Staging(
            args.out, [f"timeseries.{f}" for f in FORMATS] + ["speed_currents.png", "summary.json"]
        ) as stage,
    ):
        result, trace, series = _run(plant, cfg, scenario, schedules, args, stage, every)
        figure = stage.path / "speed_currents.png"
        trace.plot(
            figure,
            title=f"{args.controller.upper()}: omega_ref {args.speed} rad/s, rotor {args.rotor_rpm} rpm",
        )
        out = stage.out_dir
        if not result.completed:  # the frequencies that the part of the window that ran resolves
            span = result.t_s[-1] - t0 if result.t_s.size else 0.0
            freqs = [f for f in freqs if 2 * math.pi / f <= span]
        summary = {
            "controller": args.controller,
            "speed_ref": args.speed,
            "rotor_rpm": args.rotor_rpm,
            **({"plant_set": parse_overrides(args.plant_set, "--plant-set")} if args.plant_set else {}),
            **result.summary(freqs),
            "warnings": warnings,
            **({"schedule_sources": sources} if bank else {}),
            "record_every": every,
            "files": {"timeseries": str(out / series.name), "figure": str(out / figure.name)},
        }
        if result.t_s.size > 1:
            summary["speed_orders"] = result.orders()
        (stage.path / "summary.json").write_text(json.dumps(summary, indent=1))
        stage.commit()
    if args.json:
        print(json.dumps(summary, indent=1))
    if interrupted:
        stop_s = result.stopped_at_s
        ran = "what ran" if result.interrupted else "the whole run (Ctrl-C came as its files were written)"
        print(
            f"mprc simulate: interrupted at t = {stop_s:.4g} s; {ran} is in {out} "
            f"(completed: {str(result.completed).lower()})",
            file=sys.stderr,
        )
        return 130
    if summary["verdict"] == "diverged":
        print(
            f"mprc simulate: the run {summary['verdict_message']}; the records up to there are in {out}",
            file=sys.stderr,
        )
        return 1
    if not args.json:
        _print_summary(args, summary, result)
        print(f"wrote {', '.join(summary['files'].values())}, {out / 'summary.json'}")
    if summary["verdict"] != "settled" and not args.allow_unsettled:
        print(
            f"mprc simulate: the run did not settle: {summary['verdict_message']} (--allow-unsettled to accept)",
            file=sys.stderr,
        )
        return 1
    return 0


def _run(cfg, controller, scenario, schedules, args, stage, every):
    """Simulate the plant ``cfg`` under the controller designed on ``controller`` (the same
    Config without --plant-set), streaming every ``every``-th tick to the time-series file;
    returns the Result of the steady window (every tick) for the summary, one of the whole run
    with at most about ``PLOT_POINTS`` samples for the figure, and the file's path."""
    from mprc.sim.kernel import run_kernel
    from mprc.sim.run import run_metadata

    ticks, t_from, window_ticks = _window_ticks(cfg, scenario)
    channels = recorded_channels(scenario.excitation is not None)
    writer = SeriesWriter(stage.path / f"timeseries.{args.format}", every, channels=channels)
    window = Recorder(window_ticks, 1, t_from, SUMMARY_CHANNELS)
    plot_every = max(every, ticks // PLOT_POINTS)
    trace = Recorder(ticks // plot_every + 1, plot_every, channels=channels)
    try:
        mismatch = controller if controller is not cfg else None
        run = run_kernel(
            cfg,
            scenario,
            schedules,
            args.precision,
            sinks=(writer, window, trace),
            keep=False,
            controller=mismatch,
        )
        metadata = run_metadata(cfg, scenario, schedules, args.precision, run, mismatch)
        series = writer.close(metadata)
    except BaseException:
        writer.discard()
        raise
    return (
        Result(window.signals(), metadata, scenario.steady_window_s, run.windows),
        Result(trace.signals(), metadata),
        series,
    )


def _check_run(cfg, controller, scenario, schedules, precision: str) -> None:
    """Refuse (InputError) before any analysis what the run of the plant ``cfg`` under the controller
    designed on ``controller`` would refuse as it starts: its initial state (`mprc.sim.kernel.start_state`),
    the controller's parameters (`mprc.sim.kernel.sim_config`: an empty ff table, say) and the steady
    window's memory (`_window_ticks`)."""
    from mprc.sim.kernel import sim_config, start_state

    start_state(cfg, scenario)
    sim_config(cfg, scenario, schedules, precision, controller if controller is not cfg else None)
    _window_ticks(cfg, scenario)


def _window_ticks(cfg, scenario) -> tuple[int, float, int]:
    """The ticks of the run, the time [s] the summary's record starts from (half a tick before the
    steady window) and the ticks it holds; InputError when it would take more than
    `mprc.sim.kernel.MAX_RECORD_BYTES`."""
    from mprc.sim.kernel import MAX_RECORD_BYTES

    ticks = int(round(scenario.duration_s / cfg.T_current_s))
    t_from = scenario.steady_window_s[0] - 0.5 * cfg.T_current_s
    window_ticks = ticks - int(t_from / cfg.T_current_s)
    if len(SUMMARY_CHANNELS) * window_ticks * 8 > MAX_RECORD_BYTES:
        raise InputError(
            f"the {scenario.duration_s - scenario.steady_window_s[0]:g} s steady window, which the "
            f"summary reads at every tick, would take {len(SUMMARY_CHANNELS) * window_ticks * 8 / 2**30:.1f}"
            f" GiB: expected at most {MAX_RECORD_BYTES / 2**30:g} GiB (shorten it with --steady-from)"
        )
    return ticks, t_from, window_ticks


def _print_summary(args, summary: dict, result) -> None:
    print(
        f"{args.controller.upper()}: omega_ref {args.speed} rad/s, rotor {args.rotor_rpm} rpm, {args.duration:g} s: "
        f"{summary['verdict_message']}"
    )
    sat = summary["saturated_fraction"]
    if sat["voltage"] or sat["current"]:
        print(
            f"  limits acting: voltage {100 * sat['voltage']:.2g}% of the ticks, current {100 * sat['current']:.2g}% "
            f"of the speed samples"
        )
    lo, hi = summary["speed_range_rad_s"]
    print(
        f"  mean speed {summary['mean_speed_rad_s']:.6f} rad/s, range [{lo:.6f}, {hi:.6f}] over "
        f"{summary['window_s'][0]:g}-{summary['window_s'][1]:g} s"
    )
    for h in summary["speed_harmonics"]:
        print(f"  speed harmonic {h['frequency_rad_s']:9.2f} rad/s: {h['amplitude_rad_s']:.3e} rad/s")
    for o in summary["speed_orders"]:
        print(
            f"  speed ripple in {o['order']:11s} (mean {o['mean_frequency_rad_s']:8.2f} rad/s): "
            f"{o['amplitude_rad_s']:.3e} rad/s"
        )
    if result.faults:
        print(f"  controller faults: {', '.join(result.faults)}")
