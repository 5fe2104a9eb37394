"""``mprc target-check DIR``: build a firmware folder of ``mprc export-c --target``, run it under QEMU and
compare it with the host build (`mprc.deploy.target_check`)."""

from __future__ import annotations

import json
import sys


def register(sub) -> None:
    p = sub.add_parser(
        "target-check",
        help="build and run a firmware folder under QEMU, compare it with the host build, count it",
        description="Build DIR (a folder of mprc export-c --target) with its Makefile (arm-none-eabi-gcc), "
        "run it under qemu-system-arm on its MPS2 board with a time limit, and compare every output of "
        "every tick with the same driver and controller built by the host cc at the same precision and "
        "-ffp-contract=off. Reports whether they are bit identical (else the first differing tick and "
        "output), the instructions executed by the controller per tick (mean, worst tick, current step, "
        "speed task: exact counts by a QEMU TCG plugin, not cycles), the controller's flash and RAM bytes, "
        "the worst stack path, the toolchain, flags and QEMU machine. Exit 1 when the build, the run or "
        "the comparison fails.",
    )
    p.add_argument("dir", metavar="DIR", help="the firmware folder")
    p.add_argument("--json", action="store_true", help="print the report as JSON instead of a table")
    p.set_defaults(func=run)


def run(args) -> int:
    from mprc.deploy.target_check import CheckFailed, check, markdown

    try:
        report = check(args.dir)
    except CheckFailed as exc:
        print(f"mprc target-check: check failed: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(report, indent=2) if args.json else markdown(report))
    return 0 if report["bit_identical"] else 1
