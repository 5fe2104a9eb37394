"""Log files of one simulated run with known ripple, written in each format that `mprc.logs` reads
(a test helper): a speed 1 + 0.01 sin(2 pi 60 t + 0.3) + 0.004 sin(2 pi 180 t - 1.1) rad/s and a
current 0.5 + 0.02 sin(2 pi 60 t - 0.7) A, each writer in the units its format carries."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

#: (frequency [rad/s], amplitude, phase [rad]) of the speed's ripple [rad/s] and the current's [A]
SPEED_RIPPLE = ((2 * math.pi * 60, 0.01, 0.3), (2 * math.pi * 180, 0.004, -1.1))
CURRENT_RIPPLE = ((2 * math.pi * 60, 0.02, -0.7),)
SPEED_MEAN_RAD_S, CURRENT_MEAN_A = 1.0, 0.5

#: a Unix time of the first sample [s]
EPOCH_S = 1_700_000_000.0

REV = 2 * math.pi
RPM = 2 * math.pi / 60


def speed(t_s: np.ndarray) -> np.ndarray:
    """The run's speed [rad/s] at the times ``t_s`` (from the first sample)."""
    return SPEED_MEAN_RAD_S + sum(a * np.sin(w * t_s + p) for w, a, p in SPEED_RIPPLE)


def current(t_s: np.ndarray) -> np.ndarray:
    """The run's current [A] at the times ``t_s``."""
    return CURRENT_MEAN_A + sum(a * np.sin(w * t_s + p) for w, a, p in CURRENT_RIPPLE)


def uniform_times(rate_hz: float = 2000.0, duration_s: float = 1.0) -> np.ndarray:
    """Equally spaced times [s] from 0."""
    return np.arange(round(rate_hz * duration_s)) / rate_hz


def irregular_times(rate_hz: float = 2000.0, duration_s: float = 1.0, jitter: float = 0.01, seed: int = 1):
    """Times [s] from 0 with ``jitter`` (RMS of dt over dt) and one gap of 20 samples at 0.4 s."""
    rng = np.random.default_rng(seed)
    t = uniform_times(rate_hz, duration_s)
    t = t + rng.normal(0.0, jitter / rate_hz / math.sqrt(2), t.size)  # dt's RMS: jitter x dt
    t[0] = 0.0
    gap = (t > 0.4) & (t < 0.4 + 20 / rate_hz)
    return np.sort(t[~gap])


def write_csv(path: Path, header: list[str], columns: list[np.ndarray]) -> Path:
    """A CSV file with a header row."""
    rows = np.column_stack(columns)
    path.write_text(
        ",".join(header) + "\n" + "".join(",".join(f"{v:.17g}" for v in row) + "\n" for row in rows)
    )
    return path


def epoch_csv(path: Path) -> Path:
    """A hand-made log: epoch times with 1 % jitter and a gap, speed in rpm, current in mA."""
    t = irregular_times()
    return write_csv(
        path, ["time", "speed [rpm]", "current (mA)"], [EPOCH_S + t, speed(t) / RPM, 1e3 * current(t)]
    )


def tview_csv(path: Path) -> Path:
    """moteus tview's CSV: a Unix timestamp, the velocity in rev/s, the q current in A."""
    t = uniform_times()
    return write_csv(
        path,
        ["timestamp", "servo_stats.mode", "servo_stats.velocity", "servo_stats.q_A"],
        [EPOCH_S + t, np.full(t.size, 10.0), speed(t) / REV, current(t)],
    )


def tview_jsonl(path: Path) -> Path:
    """moteus tview's JSON lines: servo_stats at 2 kHz (velocity in rev/s, q current), servo_cmd at
    500 Hz between them (a constant target)."""
    t = uniform_times()
    records = [
        (EPOCH_S + tk, "servo_stats", {"mode": 10, "velocity": float(v) / REV, "q_A": float(i)})
        for tk, v, i in zip(t, speed(t), current(t))
    ]
    records += [(EPOCH_S + tk + 1e-4, "servo_cmd", {"velocity": 1.0 / REV}) for tk in t[::4]]
    records.sort(key=lambda r: r[0])
    lines = [json.dumps({"controller": 1, "timestamp": s, "channel": c, "data": d}) for s, c, d in records]
    path.write_text("\n".join(lines) + "\n")
    return path


def odrive_dump(path: Path, rate_hz: float = 2000.0) -> Path:
    """ODrive's oscilloscope dump: the speed [rad/s], one float per line, no header, no time."""
    path.write_text("".join(f"{v:.17g}\n" for v in speed(uniform_times(rate_hz))))
    return path


def mf4(path: Path, rates_hz=(10000.0, 2000.0), duration_s: float = 1.0) -> Path:
    """ASAM MDF 4: the speed in rpm at the first rate, the current in mA at the second (two groups)."""
    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    t = uniform_times(rates_hz[0], duration_s)
    mdf.append([Signal(speed(t) / RPM, t, name="speed", unit="rpm")])
    t = uniform_times(rates_hz[1], duration_s)
    mdf.append([Signal(1e3 * current(t), t, name="current", unit="mA")])
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def mprc_series(path: Path, metadata: dict | None = None) -> Path:
    """mprc's own time series (.npz or .parquet, from the suffix): t_s, omega_rad_s, i_q_A, metadata."""
    t = uniform_times()
    columns = {"t_s": t, "omega_rad_s": speed(t), "i_q_A": current(t)}
    text = json.dumps(metadata if metadata is not None else {"config": {}})
    if path.suffix == ".npz":
        np.savez(path, **columns, metadata=np.array(text))
    else:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table(columns).replace_schema_metadata({"metadata": text})
        pq.write_table(table, path)
    return path
