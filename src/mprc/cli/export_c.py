"""``mprc export-c``: the controller design as C const data for the embeddable library, and an example main.c."""

from __future__ import annotations

import sys

from mprc.cli._common import add_config_args, add_controller_arg, add_schedule_arg, export_design
from mprc.deploy.target import DOUBLE_COST_FACTORS, TARGETS
from mprc.errors import InputError
from mprc.outputs import Staging


def register(sub) -> None:
    p = sub.add_parser(
        "export-c",
        help="write the controller design as a C header and an example main.c",
        description="Write the design of the chosen configuration as constant data for the embeddable "
        "C library mprc_control (core/): NAME.h holds mprc_servo_params (gains, sampling "
        "periods, limits, MPRC gains, phase-schedule tables), each value commented with its "
        "source; main.c shows the 20 kHz interrupt and 1 kHz speed task around it. Refuses "
        "(exit 2) a design that the envelope scan finds unstable anywhere in its envelope (the "
        "[design] table of the schedule or config file, else omega 0.1-2 and Omega 0-1100 "
        "rad/s); the header records the verdict, the envelope and the worst point. A marginal "
        "design (every point stable, the slowest mode's time constant above "
        "mprc.marginal_time_constant_s) is exported with a warning and MARGINAL in the header.",
    )
    add_config_args(p)
    add_schedule_arg(p)
    p.add_argument(
        "--name",
        default="mprc_design",
        help="file and symbol prefix: NAME.h, NAME_params (default mprc_design)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (created)")
    add_controller_arg(
        p,
        "export-c",
        "mprc",
        "the method exported",
        "; a method that reads the gimbal angle needs mprc_servo_set_angle before each speed step",
    )
    p.add_argument(
        "--allow-unstable",
        action="store_true",
        help="export a design that is unstable somewhere in its envelope (the header says UNSTABLE)",
    )
    p.add_argument(
        "--target",
        choices=("host", *TARGETS),
        default="host",
        help="host (default): NAME.h and main.c; cortex-m4f, cortex-m7, cortex-m33: also a bare-metal "
        "firmware folder for QEMU's MPS2 board of that core (mps2-an386, mps2-an500, mps2-an505): the "
        "controller's sources, startup.c, link.ld, the replay driver of case 2's recorded inputs, a "
        "Makefile for arm-none-eabi-gcc and the same build for CMake (CMakeLists.txt, "
        "toolchain-TARGET.cmake); check it with mprc target-check DIR",
    )
    p.add_argument(
        "--precision",
        choices=("float", "double"),
        default=None,
        help="mprc_real of a --target firmware (default float on a single-precision FPU: cortex-m4f, "
        "cortex-m33, where double warns with its measured cost; double on cortex-m7)",
    )
    p.add_argument(
        "--fma",
        action="store_true",
        help="compile a --target firmware with -ffp-contract=fast, so that multiply-adds become the "
        "FPU's fused VFMA (default -ffp-contract=off, each product rounded); mprc target-check DIR then "
        "compares with the host build within a tolerance, as the host's x86-64 build has no FMA",
    )
    p.add_argument(
        "--ram-bytes",
        type=int,
        default=None,
        metavar="N",
        help="the RAM the controller's state (mprc_servo, sized to the design) may take on your part [bytes]; "
        "a --target design that needs more is refused (default: the QEMU board's RAM)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.deploy.export_c import export_c
    from mprc.deploy.target import arm_toolchain_missing, copy_headers, write_firmware

    target = TARGETS.get(args.target)
    if args.ram_bytes is not None and args.ram_bytes <= 0:
        raise InputError(f"--ram-bytes {args.ram_bytes} is invalid: expected a positive number of bytes")
    for given, option in (
        (args.precision is not None, f"--precision {args.precision}"),
        (args.fma, "--fma"),
        (args.ram_bytes is not None, f"--ram-bytes {args.ram_bytes}"),
    ):
        if target is None and given:
            raise InputError(
                f"{option} is invalid with --target host: expected a Cortex-M --target ({', '.join(TARGETS)})"
            )
    if target is not None and arm_toolchain_missing():
        raise InputError(f"--target {args.target}: {arm_toolchain_missing()}")
    precision = args.precision or (target.default_precision if target else None)
    if target is not None and target.single_precision_fpu and precision == "double":
        print(
            f"mprc export-c: warning: --precision double on {target.name}: its FPU ({target.fpu}) computes "
            "in single precision only, every double operation is a call of libgcc's software routine: "
            f"the mean tick costs {DOUBLE_COST_FACTORS[target.name]:.1f} times the instructions of float "
            "(measured with mprc target-check for the corrected preset)",
            file=sys.stderr,
        )
    design = export_design(args)
    if target is not None:  # before anything is written
        _check_memory(args, target, precision, design)
    with Staging(args.out) as stage:  # both files appear together, or neither
        staged = export_c(
            out_dir=stage.path,
            name=args.name,
            allow_unstable=args.allow_unstable,
            warn=lambda line: print(f"mprc export-c: warning: {line}", file=sys.stderr),
            method=args.controller,
            **design,
        )
        if target is not None:
            staged += write_firmware(
                stage.path,
                design["cfg"],
                target=target.name,
                precision=precision,
                method=args.controller,
                name=args.name,
                schedules=design["schedules"],
                fma=args.fma,
            )
        stage.commit()
    if target is not None:
        staged += copy_headers(stage.out_dir)
    if target is None:
        print("wrote " + ", ".join(str(stage.out_dir / p.name) for p in staged))
    else:
        variant = f"{precision}, -ffp-contract=fast" if args.fma else precision
        print(f"wrote {len(staged)} files of the {target.name} firmware ({variant}) to {stage.out_dir}")
    return 0


def _check_memory(args, target, precision: str, design: dict) -> None:
    """Refuse a design whose controller state, sized to it and laid out by the target's compiler, exceeds
    --ram-bytes or the board's RAM."""
    from mprc.controllers.from_config import controller_params
    from mprc.deploy.firmware_memory import check_fits, controller_sizes
    from mprc.deploy.target import target_flags

    params = controller_params(design["cfg"], design["schedules"], args.controller)
    sizes = controller_sizes(target_flags(target, precision, args.fma, params))
    board = f"the {target.machine} board's {target.ram_name}"
    if args.ram_bytes is not None and args.ram_bytes > target.ram_bytes:
        raise InputError(
            f"--ram-bytes {args.ram_bytes} is invalid: expected at most the {target.ram_bytes} B of {board}, "
            "where the firmware runs"
        )
    check_fits(
        sizes["state_bytes"], args.ram_bytes or target.ram_bytes, "--ram-bytes" if args.ram_bytes else board
    )
