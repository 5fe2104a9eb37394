"""Instructions per 20 kHz controller tick, counted by callgrind, for float and double.

    python benchmarks/controller_cost.py [--preset corrected] [--n1 20000] [--n2 220000] [--cc cc]

For the preset's bank (the paper's four resonators by default) and for a 12-resonator bank (the
current loop at electrical orders 6, 12, 18, 24, the speed loop at 30, 60, 90, 120, 180 omega and at
1, 2, 3 Omega): the mean instructions per tick, and a tick with the whole speed-period work in it: the
speed task and the retune it leaves to the current steps (measured by running the speed task twice as
often: the difference over the extra calls). The servo spreads that retune over the speed period, so no
tick carries all of it: ``mprc target-check`` counts the worst tick itself, on the target.

The mean tick is ``mprc compare``'s instructions_per_tick column's count,
`mprc.deploy.cost.instructions_per_tick`: it exports the design (``mprc export-c``'s header), compiles
the tick driver (``src/mprc/deploy/templates/ticks.c.in``) with the repository's controller sources
(core/control/src) at ``-O2 -ffp-contract=off`` (the library's flags), once with ``mprc_real = double``
and once with ``-DMPRC_USE_FLOAT``, runs each under ``valgrind --tool=callgrind`` for N1 and N2 ticks
and gives ``(Ir(N2) - Ir(N1)) / (N2 - N1)``: the instructions of one tick, the setup cancelled. The
other columns read the same two callgrind outputs (the controller alone) and run the driver once more
(the speed-period work). With ``--annotate`` it also prints callgrind_annotate's per-function split of the
N2 run.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from run_stamp import stamp

from mprc.deploy.cost import callgrind_ir, callgrind_total, instructions_per_tick

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
#: instructions per mean tick, every resonator active
TARGET = {"double": 250.0, "float": 230.0}  # the preset's bank
TARGET_12 = 450.0  # the 12-resonator bank, either precision
#: the 12-resonator bank, each row at 0.3 of the preset's gain for its loop (eps_i, eps_v, eps_v eps_Omega
#: of the corrected preset): case 2 settles with it, no limit reached (at full gain it runs into a limit
#: cycle, every limit active, and a count is of the saturated controller); the envelope scan still finds
#: 13 unstable points of 450 near omega 2 rad/s, Omega 225 rad/s: exported as --allow-unstable
BANK_12 = (
    [{"loop": "current", "angle": "electrical", "order": k, "gain": 3000.0} for k in (6, 12, 18, 24)]
    + [{"loop": "speed", "angle": "mechanical", "order": k, "gain": 2400.0} for k in (30, 60, 90, 120, 180)]
    + [{"loop": "speed", "angle": "external", "order": k, "gain": 480.0} for k in (1, 2, 3)]
)


def main_instructions(path: Path) -> int:
    """Ir of the benchmark's own loop: the exclusive cost of ``main`` (the rest of a tick is the
    controller's calls, libm included; code inlined from the headers is listed per header, so
    summing the controller's entries would be fragile)."""
    text = subprocess.run(
        ["callgrind_annotate", "--inclusive=no", "--auto=no", "--threshold=100", str(path)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    total = 0
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+\S*?:(\w+)(?:\s|$)", line)
        if m and m.group(2) == "main":
            total += int(m.group(1).replace(",", ""))
    return total


def cost(
    use_float: bool,
    n1: int,
    n2: int,
    cc: str,
    cfg,
    label: str,
    work: Path,
    divider: int,
    annotate: bool = False,
) -> tuple[float, float, float]:
    """(instructions per tick of the whole program, of the controller's calls alone, of a current tick
    plus the speed period's work: the speed task and the retune it spreads), of ``cfg``'s design with every resonator on, compiled against
    core/control/src."""
    precision = "float" if use_float else "double"
    whole = instructions_per_tick(
        cfg, "mprc", precision, n1=n1, n2=n2, cc=cc, core=CORE, work=work, origin=label
    )
    exe = work / f"ticks_{precision}"  # and its callgrind outputs, which instructions_per_tick keeps in work
    f1, f2 = (work / f"cg.{exe.name}.{n}" for n in (n1, n2))
    if annotate:
        text = subprocess.run(
            ["callgrind_annotate", "--inclusive=no", "--auto=no", str(f2)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        print(f"--- {exe.name}, {n2} ticks: instructions by function (exclusive) ---")
        print("\n".join(line for line in text.splitlines() if re.search(r"\d", line))[:4000])
    loop = (main_instructions(f2) - main_instructions(f1)) / (n2 - n1)
    # the speed task's own cost: twice as many of them over n2 ticks, the difference per extra task
    extra_tasks = n2 // (divider // 2) - n2 // divider
    speed_task = (callgrind_ir(exe, n2, divider // 2) - callgrind_total(f2)) / extra_tasks
    current_tick = whole - speed_task / divider
    return whole, whole - loop, current_tick + speed_task


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="corrected")
    ap.add_argument("--n1", type=int, default=20000)
    ap.add_argument("--n2", type=int, default=220000)
    ap.add_argument("--cc", default="cc")
    ap.add_argument("--annotate", action="store_true")
    ap.add_argument("--preset-only", action="store_true", help="leave out the 12-resonator bank")
    args = ap.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("valgrind is needed (apt-get install valgrind)", file=sys.stderr)
        return 2
    from mprc.config import preset

    cfg = preset(args.preset)
    banks = {f"{args.preset} ({len(cfg['resonator'])} resonators)": cfg}
    if not args.preset_only:
        banks["12 resonators"] = cfg.replace({"resonator": BANK_12})
    cc = subprocess.run([args.cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    print(stamp())
    print(
        f"instructions per 20 kHz tick (callgrind, {cc}, -O2, N = {args.n1} and {args.n2}; targets <= "
        f"{TARGET['double']:g} double / {TARGET['float']:g} float for the preset, <= {TARGET_12:g} for 12 resonators):"
    )
    print(
        f"  {'bank':26s} {'real':6s} {'mean tick':>10s} {'controller alone':>17s} {'tick + speed-period work':>24s}"
    )
    ok = True
    for label, c in banks.items():
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            for use_float in (False, True):  # the design's header is the data only: no envelope scan
                name = "float" if use_float else "double"
                whole, api, period = cost(
                    use_float, args.n1, args.n2, args.cc, c, label, work, c.speed_divider, args.annotate
                )
                print(f"  {label:26s} {name:6s} {whole:10.1f} {api:17.1f} {period:24.1f}")
                ok &= whole <= (TARGET_12 if label == "12 resonators" else TARGET[name])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
