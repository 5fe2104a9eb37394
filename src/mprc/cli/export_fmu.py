"""``mprc export-fmu``: the controller, the plant or the closed loop as an FMI 2 or 3 co-simulation FMU."""

from __future__ import annotations

import sys

from mprc.cli._common import add_config_args, add_schedule_arg, export_design


def register(sub) -> None:
    from mprc.deploy.fmu.export import FMI_VERSIONS, KINDS

    p = sub.add_parser(
        "export-fmu",
        help="write the controller, the plant or the closed loop as a co-simulation FMU",
        description="Write a co-simulation FMU (FMI 2.0 or 3.0) of the chosen configuration: its C sources, a "
        "binary for this platform built with the host C compiler (cc, or $CC) and its "
        "modelDescription.xml, with the configuration's gains, limits, eps values and disturbance "
        "amplitudes as tunable parameters. Refuses (exit 2), as export-c does, a design that the "
        "envelope scan finds unstable anywhere in its envelope, unless --allow-unstable. Needs FMPy "
        "for the FMI headers (pip install 'mprc[fmu]').",
    )
    p.add_argument(
        "--what",
        required=True,
        choices=KINDS,
        help="controller (speeds and currents in, voltages out; FMI 3: the 20 kHz and 1 kHz tasks as "
        "clocks), plant (voltages in, currents, speed and angles out) or closed-loop (the whole "
        "mprc simulate loop: speed and rotor references in)",
    )
    p.add_argument("--fmi", type=int, default=3, choices=FMI_VERSIONS, help="FMI version (default 3)")
    p.add_argument(
        "--out", required=True, metavar="FILE.fmu", help="the FMU to write (replaced when complete)"
    )
    add_config_args(p)
    add_schedule_arg(p)
    p.add_argument(
        "--precision",
        default="double",
        choices=("double", "float"),
        help="the controller's scalar, mprc_real (default double; the plant is double)",
    )
    p.add_argument("--name", default=None, help="model identifier, the binary's name (default mprc_<what>)")
    p.add_argument(
        "--initial-speed",
        type=float,
        default=1.0,
        metavar="RAD_S",
        help="start values of the initial.* parameters: the PI loop's steady state at this gimbal "
        "speed (default 1)",
    )
    p.add_argument(
        "--on",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="start value of current_compensation_on_s and speed_compensation_on_s, when the "
        "compensation switches on (default 0: from the start)",
    )
    p.add_argument(
        "--allow-unstable",
        action="store_true",
        help="export a design that is unstable somewhere in its envelope (the description says UNSTABLE)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.deploy.fmu.export import check_out_path, export_fmu

    check_out_path(args.out)  # before any work
    out = export_fmu(
        kind=args.what,
        fmi=args.fmi,
        out=args.out,
        precision=args.precision,
        name=args.name,
        allow_unstable=args.allow_unstable,
        initial_speed_rad_s=args.initial_speed,
        compensation_on_s=args.on,
        warn=lambda line: print(f"mprc export-fmu: warning: {line}", file=sys.stderr),
        **export_design(args),
    )
    print(f"wrote {out}")
    return 0
