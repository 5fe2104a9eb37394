"""``mprc export-c``: the controller design as C const data for the embeddable library, and an example main.c."""

from __future__ import annotations

from pathlib import Path

from mprc.commands._common import add_config_args, add_schedule_arg, config_from_args, schedules_from_args


def register(sub) -> None:
    p = sub.add_parser(
        "export-c", help="write the controller design as a C header and an example main.c",
        description="Write the design of the chosen configuration as constant data for the embeddable "
                    "C library mprc_control (core/): NAME.h holds mprc_servo_params (gains, sampling "
                    "periods, limits, MPRC gains, phase-schedule tables), each value commented with its "
                    "source; main.c shows the 20 kHz interrupt and 1 kHz speed task around it. Refuses "
                    "(exit 2) a design that the envelope scan finds unstable anywhere in its envelope (the "
                    "[design] table of the schedule or config file, else omega 0.1-2 and Omega 0-1100 "
                    "rad/s); the header records the verdict, the envelope and the worst point.")
    add_config_args(p)
    add_schedule_arg(p)
    p.add_argument("--name", default="mprc_design", help="file and symbol prefix: NAME.h, NAME_params "
                   "(default mprc_design)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.add_argument("--allow-unstable", action="store_true",
                   help="export a design that is unstable somewhere in its envelope (the header says UNSTABLE)")
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.export_c import export_c
    from mprc.schedules import load_design_record

    cfg = config_from_args(args)
    schedules, schedule_text = schedules_from_args(args, cfg)
    sources = {name: schedule_text for name in schedules or {}}  # tables equal to the paper's say so
    origin = f"preset {args.preset}" if not args.config else f"config file {Path(args.config).name}"
    if args.set:
        origin += " with " + ", ".join(f"--set {item}" for item in args.set)
    origin += f", {schedule_text}"
    # the [design] table of the file the schedules came from (its envelope is the one to check)
    schedule_file = {"paper": None, "auto": None, None: args.config}.get(args.schedule, args.schedule)
    record = load_design_record(schedule_file) if schedule_file else None
    paths = export_c(cfg, args.out, schedules, name=args.name, origin=origin, schedule_sources=sources,
                     record=record, allow_unstable=args.allow_unstable)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
