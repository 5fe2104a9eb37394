"""Reading a ~100 MB MF4 log: `mprc.logs.read_log` of one channel against `numpy.load` of the same
samples, wall time and peak memory.

    python benchmarks/log_read.py [--duration 300] [--rounds 3]

Writes an MF4 file (asammdf) in a temporary folder, two float64 channels at 20 kHz and 1 kHz over
``--duration`` s (300 s: 100 MB), and the 20 kHz channel's times and samples as one .npy file. A
fresh process then reads the 20 kHz channel with `read_log` (its peak resident memory measured
after that first read), and times it against `numpy.load` of the .npy file, alternating, best of
R each; it prints the seconds, the ratio and the peak memory, stamped with the commit, the date
and the machine. Goal (issue "logs"): a 100 MB MF4 file analysed in <= 15 s and <= 2 GB of
memory; this measures the read. Needs asammdf (``pip install 'mprc[mdf]'``).
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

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


def stamp() -> str:
    """The commit, the date and the machine."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=Path(__file__).parent
        ).stdout.strip()
    except OSError:
        commit = "?"
    import asammdf

    return (
        f"commit {commit or '?'}, {dt.datetime.now(dt.timezone.utc):%Y-%m-%d %H:%M} UTC, "
        f"{platform.machine()} {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}, "
        f"Python {platform.python_version()}, numpy {np.__version__}, asammdf {asammdf.__version__}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0, help="logged time [s] (default 300: 100 MB)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds (default 3)")
    ap.add_argument("--measure", nargs=2, type=Path, metavar=("MF4", "NPY"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.measure:
        measure(*args.measure, args.rounds)
        return
    print(stamp())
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


if __name__ == "__main__":
    main()
