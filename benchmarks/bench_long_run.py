"""A long `mprc simulate` with the default options: wall time and peak memory, against the kernel alone.

    python benchmarks/bench_long_run.py [--duration 100] [--rounds 3]

Runs `mprc simulate --duration D` (PI, 1 rad/s, every disturbance; the default recording, CSV,
figure and summary) in a fresh process R times, and the C kernel alone over the same scenario
(`run_kernel` with nothing recorded) in this process, alternating; prints the best of each, the
ratio, and the command's peak resident memory. Goal: 100 s under 5 s and 300 MB.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time

from mprc.config import preset
from mprc.sim.kernel import run_kernel
from mprc.sim.scenario import Scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=100.0, help="simulated time [s] (default 100)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    args = ap.parse_args()
    cfg, scenario = preset("corrected"), Scenario(duration_s=args.duration)
    command, kernel, peak_kB = [], [], 0
    for _ in range(args.rounds):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "mprc.cli",
                    "simulate",
                    "--duration",
                    str(args.duration),
                    "--out",
                    out,
                ],
                check=True,
                stdout=subprocess.DEVNULL,
            )
            command.append(time.perf_counter() - t0)
        peak_kB = max(peak_kB, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
        t0 = time.perf_counter()
        run_kernel(cfg, scenario, keep=False)
        kernel.append(time.perf_counter() - t0)
    print(
        f"mprc simulate --duration {args.duration:g} (best of {args.rounds}): {min(command):7.3f} s, "
        f"peak memory {peak_kB / 1024:.0f} MiB"
    )
    print(f"  the C kernel alone, nothing recorded:      {min(kernel):7.3f} s")
    print(
        f"  command / kernel = {min(command) / min(kernel):.1f} (the rest: start-up and imports, the "
        f"CSV, the figure, the summary's fits)"
    )


if __name__ == "__main__":
    main()
