"""`mprc reproduce` and `mprc compare` on all cores against one process: wall time, alternating.

    python benchmarks/bench_workers.py [--rounds 2] [--quick] [--workers N] [--commands reproduce compare]

Runs each command in a fresh process with ``--workers 1`` (everything in one process, the
reference) and with ``--workers N`` (default: all cores; `mprc.workers.default_workers`), in
``--rounds`` alternating rounds, and prints the best wall time of each (the start-up included, as a
user waits for it), their ratio, and whether the two runs' JSON outputs are equal apart from their
timings and paths. ``--quick`` passes ``--quick`` to both commands. Wall-clock time: on a shared
machine report the load average with the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from mprc.workers import default_workers

#: the output whose equality is checked, per command
OUTPUT = {"reproduce": "summary.json", "compare": "comparison.json"}
#: fields that differ between runs whatever the workers: timings and the files' own paths
VOLATILE = {"seconds", "path", "report", "timing_s"}


def _stable(x):
    if isinstance(x, dict):
        return {k: _stable(v) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [_stable(v) for v in x]
    return x


def run(command: str, workers: int, quick: bool, out: str) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "mprc.cli",
            command,
            "--workers",
            str(workers),
            "--out",
            out,
            *(["--quick"] if quick else []),
        ],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds (default 2)")
    ap.add_argument("--quick", action="store_true", help="pass --quick to the commands")
    ap.add_argument(
        "--workers",
        type=int,
        default=default_workers(),
        help="the parallel runs' --workers (default: all cores)",
    )
    ap.add_argument("--commands", nargs="+", default=list(OUTPUT), choices=list(OUTPUT))
    args = ap.parse_args()
    if args.rounds < 1 or args.workers < 2:
        ap.error("expected --rounds >= 1 and --workers >= 2")
    print(
        f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; --workers 1 against --workers {args.workers}"
        + (", --quick" if args.quick else "")
    )
    for command in args.commands:
        best = {1: float("inf"), args.workers: float("inf")}
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(args.rounds):
                for w in best:
                    best[w] = min(best[w], run(command, w, args.quick, os.path.join(tmp, str(w))))
            same = [_stable(json.load(open(os.path.join(tmp, str(w), OUTPUT[command])))) for w in best]
        one, many = best[1], best[args.workers]
        print(
            f"mprc {command:9s}  --workers 1: {one:6.2f} s   --workers {args.workers}: {many:6.2f} s   "
            f"ratio {many / one:.2f}   {OUTPUT[command]} {'equal' if same[0] == same[1] else 'DIFFERS'}"
        )


if __name__ == "__main__":
    main()
