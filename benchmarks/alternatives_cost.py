"""Instructions per speed sample of the alternatives' steps, counted by callgrind.

    python benchmarks/alternatives_cost.py [--cc cc]

Compiles ``benchmarks/alternatives_ticks.c`` with the controller's sources (core/control/src/*.c) at
``-O2 -ffp-contract=off`` (the library's flags), in double and float, runs each step N1 and N2 times under
``valgrind --tool=callgrind`` and prints ``(Ir(N2) - Ir(N1)) / (N2 - N1)`` of the inclusive Ir of
``mprc_rc_step`` (the standalone step: read, its own angle memory and wrap, update), of the RC's read and
table update apart (``bench_rc_read``, ``bench_rc_update``: the header's inline parts, out of line in the
driver; the read computes x = phi N / 2 pi, the update takes it and the bins moved, as inside the servo),
of ``mprc_eso_step`` (and, with the bank's two resonant terms retuned at every sample, ``eso_res``, of
``mprc_eso_step`` and ``mprc_eso_tune`` apart) and of ``mprc_servo_speed_step`` without and with the two tables of
``--controller rc`` (their difference: the tables' whole cost in the servo, the angle's reduction and
increments included) (callgrind_annotate): one call's instructions, the call included and the driver's
loop (the angle's advance, a sin for the error) left out. The RC runs 64 bins, learning, the angle moving
0.6 bins per sample.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import tempfile

from run_stamp import stamp
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"


def function_ir(path: Path, name: str) -> int:
    """Inclusive Ir of ``name`` in a callgrind output (callgrind_annotate --inclusive=yes)."""
    text = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--auto=no", "--threshold=100", str(path)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+)\s+\([^)]*\)\s+\S*?:(\w+)(?:\s|$)", line)
        if m and m.group(2) == name:
            return int(m.group(1).replace(",", ""))
    raise RuntimeError(f"{name} not in {path}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cc", default="cc")
    ap.add_argument("--n1", type=int, default=20000)
    ap.add_argument("--n2", type=int, default=120000)
    ap.add_argument(
        "--parts",
        default="rc,rc_read,rc_update,eso,eso_res,servo_pi,servo_rc",
        help="comma-separated parts to count (default: all)",
    )
    args = ap.parse_args(argv)
    print(stamp())
    wanted = args.parts.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for precision, flags in (("double", []), ("float", ["-DMPRC_USE_FLOAT"])):
            exe = work / f"alt_{precision}"
            cmd = [
                args.cc,
                "-std=c99",
                "-O2",
                "-ffp-contract=off",
                "-g",
                *flags,
                "-I",
                str(CORE / "control" / "include"),
                str(ROOT / "benchmarks" / "alternatives_ticks.c"),
                *sorted(str(p) for p in (CORE / "control" / "src").glob("*.c")),
                "-lm",
                "-o",
                str(exe),
            ]
            # linked -static where the C library allows (as mprc.deploy.cost's driver: callgrind starts it
            # 6 times faster; the same counts, measured for rc, rc_update and eso in double and float)
            if subprocess.run([*cmd, "-static"], capture_output=True).returncode != 0:
                subprocess.run(cmd, check=True)
            suffix = "f32" if precision == "float" else "f64"
            per_part = {}
            for part, fn in (
                ("rc", f"mprc_rc_step_{suffix}"),
                ("rc_read", "bench_rc_read"),
                ("rc_update", "bench_rc_update"),
                ("eso", f"mprc_eso_step_{suffix}"),
                ("eso_res", f"mprc_eso_step_{suffix}"),
                ("eso_res", f"mprc_eso_tune_{suffix}"),
                ("servo_pi", f"mprc_servo_speed_step_{suffix}"),
                ("servo_rc", f"mprc_servo_speed_step_{suffix}"),
            ):
                if part not in wanted:
                    continue
                irs = []
                for n in (args.n1, args.n2):
                    out = work / f"cg.{precision}.{part}.{n}"
                    if not out.exists():
                        subprocess.run(
                            [
                                "valgrind",
                                "--tool=callgrind",
                                f"--callgrind-out-file={out}",
                                str(exe),
                                part,
                                str(n),
                            ],
                            check=True,
                            capture_output=True,
                        )
                    irs.append(function_ir(out, fn))
                per = (irs[1] - irs[0]) / (args.n2 - args.n1)
                per_part[part] = per
                print(
                    f"{part:9s} {precision:6s} {fn}: {per:.1f} instructions per speed sample (call included)"
                )
            if "servo_rc" in per_part and "servo_pi" in per_part:
                print(
                    f"{'tables':9s} {precision:6s} servo_rc - servo_pi (two tables in the servo, angle work included): "
                    f"{per_part['servo_rc'] - per_part['servo_pi']:.1f} instructions per speed sample"
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
