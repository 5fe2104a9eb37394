"""``mprc target-check DIR``: build a firmware folder of ``mprc export-c --target``, run it under QEMU and
compare it with the host build (`mprc.deploy.target_check`)."""

from __future__ import annotations

import json
import math
import sys


def register(sub) -> None:
    p = sub.add_parser(
        "target-check",
        help="build and run a firmware folder under QEMU, compare it with the host build, count it",
        description="Build DIR (a folder of mprc export-c --target) with its Makefile (arm-none-eabi-gcc), "
        "run it under qemu-system-arm on its MPS2 board with a time limit, and compare every output of "
        "every tick with the same driver and controller built by the host cc at the same precision and "
        "-ffp-contract=off. Reports whether they are bit identical (else the first differing tick and "
        "output), the largest difference of each output (absolute and relative to its RMS over the run), the instructions executed by the controller per tick (mean, worst tick, current step, "
        "speed task: exact counts by a QEMU TCG plugin, not cycles), the controller's flash and RAM bytes, "
        "the worst stack path, the toolchain, flags and QEMU machine. Passes when the outputs are bit identical, or, for a "
        "firmware exported with --fma (the target fuses multiply-adds; the host's x86-64 build has no FMA "
        "without -mfma), when every difference is within the tolerance mprc.deploy.target_check."
        "FMA_TOLERANCE of its output's RMS. Exit 1 when the build or the run fails or the comparison does "
        "not pass, with one line on stderr saying why.",
    )
    p.add_argument("dir", metavar="DIR", help="the firmware folder")
    p.add_argument("--json", action="store_true", help="print the report as JSON instead of a table")
    p.add_argument(
        "--time-limit-s",
        type=float,
        default=None,
        metavar="S",
        help="the longest run of the firmware under QEMU and of the host build [s] (default "
        "mprc.deploy.target_check.TIME_LIMIT_S, 120); a longer run is a hang and fails the check",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.deploy.target_check import TIME_LIMIT_MAX_S, TIME_LIMIT_S, CheckFailed, check, markdown, verdict
    from mprc.errors import InputError

    limit = TIME_LIMIT_S if args.time_limit_s is None else args.time_limit_s
    if not (math.isfinite(limit) and 0 < limit <= TIME_LIMIT_MAX_S):
        raise InputError(
            f"--time-limit-s {args.time_limit_s:g} is invalid: expected a time above 0 s, at most "
            f"{TIME_LIMIT_MAX_S:g} s"
        )
    try:
        report = check(args.dir, time_limit_s=limit)
    except CheckFailed as exc:
        print(f"mprc target-check: check failed: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(report, indent=2) if args.json else markdown(report))
    if not report["passed"]:
        print(f"mprc target-check: check failed: {verdict(report)}", file=sys.stderr)
        return 1
    return 0
