"""The controller on Cortex-M targets under QEMU: exact instructions per tick, flash, RAM, stack, and
bit-identity with the host build, against the goals for the Cortex-M4F.

    python benchmarks/target_cost.py [--preset corrected]

Each firmware folder is what ``mprc export-c --target T --out DIR`` writes (`mprc.deploy.export_c.export_c`,
`mprc.deploy.target.write_firmware` and `copy_headers`, the preset's schedules as the command chooses
them), checked as ``mprc target-check DIR`` checks it (`mprc.deploy.target_check.check`: built with
arm-none-eabi-gcc at ``-O2 -ffp-contract=off``, so no fused multiply-add, run under qemu-system-arm on the
target's MPS2 board, 20000 ticks of case 2's recorded inputs, compared bit for bit with the host's build).

Runs: the preset's bank in float on the Cortex-M4F (the goals), the 12-resonator bank of
``controller_cost.py`` in float on the Cortex-M4F (its mean tick has a goal; the envelope scan finds this
bank unstable with the preset's schedules, so it is exported as ``--allow-unstable`` does: the count is of
the instructions, not of the design), and the preset's bank on the Cortex-M7 and the Cortex-M33 in
their default precisions (double and float; no goals). Then the preset's bank in double on the two
single-precision FPUs, whose mean tick over float's is printed beside `mprc.deploy.target.DOUBLE_COST_FACTORS`
(the factor export-c's warning states), and both banks with ``--fma`` on the Cortex-M4F, whose largest
difference from the host build is printed beside `mprc.deploy.target_check.FMA_TOLERANCE`. Needs
arm-none-eabi-gcc, libnewlib-arm-none-eabi, qemu-system-arm and a host C compiler; takes about 25 s.
Exit 1 when a goal is not met.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from controller_cost import BANK_12
from run_stamp import stamp

from mprc.analysis.schedule_resolution import choose_schedules
from mprc.config import preset
from mprc.deploy.export_c import export_c
from mprc.deploy.target import DOUBLE_COST_FACTORS, TARGETS, copy_headers, write_firmware
from mprc.deploy.target_check import FMA_TOLERANCE, check

ROOT = Path(__file__).resolve().parents[1]
#: (what, the report's key, the bound, the run it applies to)
GOALS = (
    ("mean tick [instructions]", "instructions_per_tick_mean", 200, "preset"),
    ("worst tick [instructions]", "instructions_worst_tick", 840, "preset"),
    ("mean tick, 12 resonators [instructions]", "instructions_per_tick_mean", 350, "12"),
    ("controller RAM [bytes]", "ram_bytes", 2048, "preset"),
    ("flash [bytes]", "flash_bytes", 16384, "preset"),
    ("stack [bytes]", "stack_bytes", 512, "preset"),
)


def firmware_report(
    cfg,
    target: str,
    work: Path,
    *,
    allow_unstable: bool = False,
    precision: str | None = None,
    fma: bool = False,
) -> dict:
    """Export ``cfg``'s firmware for ``target`` in ``precision`` (default: the target's) into ``work``,
    with -ffp-contract=fast for ``fma``, and check it."""
    schedules = choose_schedules(cfg)
    export_c(cfg, work, schedules, origin="benchmarks/target_cost.py", allow_unstable=allow_unstable)
    t = TARGETS[target]
    write_firmware(
        work,
        cfg,
        target=t.name,
        precision=precision or t.default_precision,
        method="mprc",
        name="mprc_design",
        schedules=schedules,
        fma=fma,
    )
    copy_headers(work)
    return check(work)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="corrected")
    args = ap.parse_args(argv)
    cfg = preset(args.preset)
    n = len(cfg["resonator"])
    bank12 = cfg.replace({"resonator": BANK_12})
    preset_bank = f"{args.preset} ({n} resonators)"
    #: key: (bank, config, target, --allow-unstable, precision (None: the target's), --fma)
    runs = {
        "preset": (preset_bank, cfg, "cortex-m4f", False, None, False),
        "12": ("12 resonators", bank12, "cortex-m4f", True, None, False),
        "m7": (preset_bank, cfg, "cortex-m7", False, None, False),
        "m33": (preset_bank, cfg, "cortex-m33", False, None, False),
        "m4f double": (preset_bank, cfg, "cortex-m4f", False, "double", False),
        "m33 double": (preset_bank, cfg, "cortex-m33", False, "double", False),
        "fma": (preset_bank, cfg, "cortex-m4f", False, None, True),
        "12 fma": ("12 resonators", bank12, "cortex-m4f", True, None, True),
    }
    reports = {}
    for key, (_, c, target, unstable, precision, fma) in runs.items():
        with tempfile.TemporaryDirectory(prefix="mprc-target-cost-") as tmp:
            reports[key] = firmware_report(
                c, target, Path(tmp), allow_unstable=unstable, precision=precision, fma=fma
            )
    print(f"mprc on Cortex-M under QEMU ({stamp()})")
    print(f"{reports['preset']['toolchain']}; {' '.join(reports['preset']['cflags'])}")
    print()
    print(
        "| bank | target | real, FMA | mean tick | worst tick | current step | speed task | flash [B] | RAM [B] "
        "| stack [B] | vs host |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|")
    for key, (label, _, target, *_) in runs.items():
        r = reports[key]
        diff = r["first_difference"]
        same = (
            "bit identical" if r["bit_identical"] else f"differs from tick {diff['tick']} ({diff['output']})"
        )
        real = f"{r['precision']}{', fma' if r['fma'] else ''}"
        print(
            f"| {label} | {target} | {real} | {r['instructions_per_tick_mean']:.1f} "
            f"| {r['instructions_worst_tick']} | {r['instructions_current_step']} | {r['instructions_speed_task']} "
            f"| {r['flash_bytes']} | {r['ram_bytes']} | {r['stack_bytes']} | {same} |"
        )
    print()
    print(f"Goals: Cortex-M4F, float, no FMA, the {args.preset} bank unless it says")
    print()
    print("| goal | measured | bound | result |")
    print("|---|---:|---:|---|")
    ok = True
    for what, field, bound, run in GOALS:
        value = reports[run][field]
        met = value <= bound
        ok &= met
        shown = f"{value:.1f}" if isinstance(value, float) else str(value)
        print(f"| {what} | {shown} | <= {bound} | {'pass' if met else 'FAIL'} |")
    same = reports["preset"]["bit_identical"]
    ok &= same
    print(f"| bit-identical to the host's float build | {same} | True | {'pass' if same else 'FAIL'} |")
    print()
    print("Double on a single-precision FPU: the mean tick over float's (the preset's bank)")
    print()
    print("| target | double | float | factor | DOUBLE_COST_FACTORS |")
    print("|---|---:|---:|---:|---:|")
    for target, double, single in (
        ("cortex-m4f", "m4f double", "preset"),
        ("cortex-m33", "m33 double", "m33"),
    ):
        d, f = (reports[k]["instructions_per_tick_mean"] for k in (double, single))
        print(f"| {target} | {d:.1f} | {f:.1f} | {d / f:.1f} | {DOUBLE_COST_FACTORS[target]:.1f} |")
    print()
    print("--fma on the Cortex-M4F: the largest difference from the host build, relative to the output's RMS")
    print()
    print("| bank | output | absolute | relative | FMA_TOLERANCE | check |")
    print("|---|---|---:|---:|---:|---|")
    for key in ("fma", "12 fma"):
        r = reports[key]
        name, worst = max(r["max_difference"].items(), key=lambda kv: kv[1]["relative_to_rms"])
        print(
            f"| {runs[key][0]} | {name} | {worst['absolute']:.3g} | {worst['relative_to_rms']:.3g} "
            f"| {FMA_TOLERANCE['float']:g} | {'pass' if r['passed'] else 'FAIL'} |"
        )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
