"""A ~100 MB MF4 log read and analysed: `mprc.logs.read_log` of one channel against `numpy.load` of the
same samples, and `mprc analyze` of it (order tracking, both spectra, their peaks, the report and the
figure), wall time and peak memory.

    python benchmarks/log_read.py [--duration 300] [--rounds 3]

Writes an MF4 file (asammdf) in a temporary folder, two float64 channels at 20 kHz and 1 kHz over
``--duration`` s (300 s: 100 MB), and the 20 kHz channel's times and samples as one .npy file. A
fresh process then reads the 20 kHz channel with `read_log` (its peak resident memory measured
after that first read), and times it against `numpy.load` of the .npy file, alternating, best of
R each; it prints the seconds, the ratio and the peak memory, stamped with the commit, the date
and the machine. Then ``mprc analyze run.mf4 --column speed --speed-column speed --orders 376.99
--out DIR`` runs in its own process, its wall time and peak memory printed against the goal: a 100 MB
MF4 file analysed in <= 15 s and <= 2 GB of memory. Needs asammdf (``pip install 'mprc[mdf]'``).
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from run_stamp import stamp

RATES_HZ = (20000.0, 1000.0)


def write(folder: Path, duration_s: float) -> tuple[Path, Path]:
    """The MF4 file (speed in rad/s at 20 kHz, current in A at 1 kHz) and the .npy reference."""
    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    t = np.arange(round(RATES_HZ[0] * duration_s)) / RATES_HZ[0]
    speed = 1.0 + 0.01 * np.sin(2 * np.pi * 60 * t + 0.3)
    np.save(folder / "speed.npy", np.vstack([t, speed]))
    mdf.append([Signal(speed, t, name="speed", unit="rad/s")])
    t = np.arange(round(RATES_HZ[1] * duration_s)) / RATES_HZ[1]
    mdf.append([Signal(0.5 + 0.02 * np.sin(2 * np.pi * 60 * t - 0.7), t, name="current", unit="A")])
    mdf.save(folder / "run.mf4", overwrite=True)
    mdf.close()
    return folder / "run.mf4", folder / "speed.npy"


def measure(mf4: Path, npy: Path, rounds: int) -> None:
    """In this (fresh) process: read_log of the 20 kHz channel against numpy.load, best of ``rounds``."""
    from mprc.logs import read_log

    reads, loads = [], []
    for k in range(rounds):
        t0 = time.perf_counter()
        log = read_log(mf4, "speed")
        reads.append(time.perf_counter() - t0)
        if k == 0:
            peak_kB = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
            samples = log.t_s.size
        del log
        t0 = time.perf_counter()
        np.load(npy)
        loads.append(time.perf_counter() - t0)
    print(
        f"read_log(run.mf4, 'speed'), {samples} samples (best of {rounds}): {min(reads):7.3f} s, "
        f"peak memory {peak_kB / 1024:.0f} MiB"
    )
    print(f"numpy.load of the same times and samples (.npy):   {min(loads):7.3f} s")
    print(f"read_log / numpy.load = {min(reads) / min(loads):.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="logged time [s] (default 300: 100 MB)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    ap.add_argument("--measure", nargs=2, type=Path, metavar=("MF4", "NPY"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure:
        measure(*args.measure, args.rounds)
        return
    import asammdf

    print(stamp(f"numpy {np.__version__}", f"asammdf {asammdf.__version__}"))
    with tempfile.TemporaryDirectory() as folder:
        t0 = time.perf_counter()
        mf4, npy = write(Path(folder), args.duration)
        print(
            f"wrote {mf4.stat().st_size / 1e6:.0f} MB MF4 ({args.duration:g} s at 20 kHz and 1 kHz) in "
            f"{time.perf_counter() - t0:.1f} s"
        )
        subprocess.run(
            [sys.executable, __file__, "--rounds", str(args.rounds), "--measure", str(mf4), str(npy)],
            check=True,
        )
        analyze(mf4, Path(folder) / "analysis")


#: the goal: a 100 MB MF4 file analysed within these [s] and [bytes]
GOAL_S, GOAL_BYTES = 15.0, 2 * 1024**3


def analyze(mf4: Path, out: Path) -> None:
    """``mprc analyze`` of the 20 kHz channel at its 60 Hz ripple's order (376.99 of the angle the
    speed integrates to at 1 rad/s) in a fresh process: wall time and peak memory against the goal."""
    command = [sys.executable, "-m", "mprc.cli", "analyze", str(mf4), "--column", "speed"]
    command += ["--speed-column", "speed", "--orders", "376.99112", "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    t0 = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
    shown = f"{peak / 2**20:.0f} MiB" if peak > before * 1024 else "at most the read's"
    print(f"mprc analyze (order tracking, spectra, peaks, report, figure): {wall:.2f} s, peak memory {shown}")
    ok = wall <= GOAL_S and peak <= GOAL_BYTES
    print(f"goal <= {GOAL_S:g} s and <= {GOAL_BYTES / 2**30:g} GiB: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
