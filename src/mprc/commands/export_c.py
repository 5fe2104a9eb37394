"""``mprc export-c``: the controller design as C const data for the embeddable library, and an example main.c."""

from __future__ import annotations

from pathlib import Path

from mprc.commands._common import add_config_args, config_from_args
from mprc.errors import InputError
from mprc.schedules import PAPER_SCHEDULE_NAMES, load_schedules


def register(sub) -> None:
    p = sub.add_parser(
        "export-c", help="write the controller design as a C header and an example main.c",
        description="Write the design of the chosen configuration as constant data for the embeddable "
                    "C library mprc_control (core/): NAME.h holds mprc_servo_params (gains, sampling "
                    "periods, limits, MPRC gains, phase-schedule tables), each value commented with its "
                    "source; main.c shows the 20 kHz interrupt and 1 kHz speed task around it.")
    add_config_args(p)
    p.add_argument("--schedule", default=None, metavar="paper|auto|FILE",
                   help="phase schedules: paper (eqs. 34-36), auto (computed by mprc.analysis.auto_schedules(cfg), "
                        "where the analysis provides it) or a TOML file with [schedules.<name>] tables "
                        "(default: the --config file's, else paper)")
    p.add_argument("--name", default="mprc_design", help="file and symbol prefix: NAME.h, NAME_params "
                   "(default mprc_design)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    p.set_defaults(func=run)


def auto_schedules_function():
    """``mprc.analysis.auto_schedules`` when the analysis provides it, else None."""
    import mprc.analysis

    return getattr(mprc.analysis, "auto_schedules", None)


def choose_schedules(args, cfg):
    """(schedules or None for the paper's, {name: source text}, origin text) for --schedule."""
    choice = args.schedule
    if choice == "paper" or (choice is None and not args.config):
        return None, {}, "the paper's schedules (34)-(36)"
    if choice == "auto":
        auto = auto_schedules_function()
        if auto is None:
            raise InputError("--schedule auto is not available yet: mprc.analysis has no auto_schedules(cfg); "
                             "use --schedule paper or a schedule FILE")
        schedules = auto(cfg)
        return schedules, {name: "computed by mprc.analysis.auto_schedules(cfg) from this configuration"
                           for name in schedules}, "automatic schedules (mprc.analysis.auto_schedules)"
    path = Path(choice if choice is not None else args.config)
    schedules = load_schedules(path, cfg["motor.pole_pairs"])
    import tomllib

    in_file = set(tomllib.loads(path.read_text()).get("schedules", {}))
    sources = {name: f"schedule file {path.name}, [schedules.{name}]" for name in PAPER_SCHEDULE_NAMES
               if name in in_file}
    return schedules, sources, f"schedules of {path.name}"


def run(args) -> int:
    from mprc.export_c import export_c

    cfg = config_from_args(args)
    schedules, sources, schedule_text = choose_schedules(args, cfg)
    origin = f"preset {args.preset}" if not args.config else f"config file {Path(args.config).name}"
    if args.set:
        origin += " with " + ", ".join(f"--set {item}" for item in args.set)
    origin += f", {schedule_text}"
    paths = export_c(cfg, args.out, schedules, name=args.name, origin=origin, schedule_sources=sources)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
